"""``junit.xml`` of a run, for CI systems: one testsuite, one testcase per bound.

A failed bound is a ``<failure>`` with its value against its limit; a run
that aborted (verdict "error") adds an ``<error>`` testcase with the message;
a bound that was not evaluated is ``<skipped>``.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Mapping

COMPARATORS = {"le": "<=", "lt": "<", "ge": ">=", "gt": ">", "eq": "==", "ne": "!="}


def _number(value: object) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return f"{value:.6g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)


def describe(bound: Mapping) -> str:
    """``metric = value unit, limit <= x unit`` (or ``limit in [a, b]``), as a failure message."""
    unit = f" {bound['unit']}" if bound.get("unit") not in (None, "", "1") else ""
    limit = bound.get("limit")
    if isinstance(limit, (list, tuple)) and len(limit) == 2:
        expected = f"limit in [{_number(limit[0])}, {_number(limit[1])}]{unit}"
    else:
        comparator = COMPARATORS.get(str(bound.get("comparator")), str(bound.get("comparator")))
        expected = f"limit {comparator} {_number(limit)}{unit}"
    value = bound.get("value")
    return f"{bound.get('metric', '?')} = {'undefined' if value is None else _number(value)}{unit}, {expected}"


def build(summary: Mapping) -> ET.ElementTree:
    """The JUnit document of a summary.json: testsuites > testsuite(scenario) > testcase per bound."""
    scenario = str(summary.get("scenario", "scenario"))
    bounds = summary.get("bounds") or []
    failures = sum(1 for b in bounds if b.get("passed") is False)
    skipped = sum(1 for b in bounds if b.get("passed") is None)
    errored = summary.get("verdict") == "error"
    tests = len(bounds) + int(errored)
    wall = summary.get("wall_time_s")
    time_s = f"{wall:.3f}" if isinstance(wall, (int, float)) else "0"
    counts = {"tests": str(tests), "failures": str(failures), "errors": str(int(errored)),
              "skipped": str(skipped), "time": time_s}
    root = ET.Element("testsuites", {"name": "udrobot-bench", **counts})
    suite = ET.SubElement(root, "testsuite", {"name": scenario, **counts})
    properties = ET.SubElement(suite, "properties")
    for name, value in (("scenario_file", summary.get("scenario_file")), ("seed", summary.get("seed")),
                        ("verdict", summary.get("verdict")), ("sim_time_s", summary.get("sim_time_s")),
                        *((f"version.{k}", v) for k, v in (summary.get("versions") or {}).items())):
        ET.SubElement(properties, "property", {"name": name, "value": _number(value)})
    classname = f"udrobot.{scenario}"
    if errored:
        case = ET.SubElement(suite, "testcase", {"classname": classname, "name": "run", "time": time_s})
        message = str(summary.get("error") or "the run aborted")
        error = ET.SubElement(case, "error", {"message": message, "type": "RunError"})
        error.text = message
    for b in bounds:
        case = ET.SubElement(suite, "testcase", {"classname": classname, "name": str(b.get("name", "?")), "time": "0"})
        if b.get("passed") is False:
            failure = ET.SubElement(case, "failure", {"message": describe(b), "type": "BoundViolated"})
            failure.text = describe(b)
        elif b.get("passed") is None:
            ET.SubElement(case, "skipped", {"message": "not evaluated"})
    ET.indent(root)
    return ET.ElementTree(root)


def write_junit(path: str | Path, summary: Mapping) -> Path:
    """Write the JUnit XML of ``summary`` to ``path``."""
    path = Path(path)
    build(summary).write(path, encoding="utf-8", xml_declaration=True)
    return path
