"""``junit.xml`` of a run, for CI systems: one testsuite, one testcase per bound.

Every case carries its value, limit, unit and metric as properties, and a time: the
run's wall time shared among its cases (the suite's time is the run's).  The classname
is ``udrobot.<scenario>.seed<N>``, so merged reports of several seeds do not collide.
A failed bound is a ``<failure>`` with its value against its limit; a run that aborted
(verdict "error") adds an ``<error>`` testcase with the message, and its bounds, computed
on the data recorded until then, are ``<skipped>``; so is a bound that was not evaluated,
and a failed bound of a scenario that expects to fail (``expect = "fail"``, as pytest
writes an xfail).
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
    note = f" ({bound['note']})" if bound.get("note") else ""
    return f"{bound.get('metric', '?')} = {'undefined' if value is None else _number(value)}{unit}, {expected}{note}"


def _outcome(bound: Mapping, errored: bool, expect: str, sim_time_s: object) -> tuple[str, str] | None:
    """(``"failure"`` or ``"skipped"``, message) of one bound's case, None when it passed."""
    if errored:
        return "skipped", f"the run aborted at t = {_number(sim_time_s)} s: not judged ({describe(bound)})"
    if bound.get("passed") is None:
        return "skipped", "not evaluated"
    if bound.get("passed") is False:
        if expect == "fail":
            return "skipped", f"expected failure: {describe(bound)}"
        return "failure", describe(bound)
    return None


def build(summary: Mapping) -> ET.ElementTree:
    """The JUnit document of a summary.json: testsuites > testsuite(scenario) > testcase per bound."""
    scenario = str(summary.get("scenario", "scenario"))
    bounds = summary.get("bounds") or []
    errored = summary.get("verdict") == "error"
    expect = str(summary.get("expect", "pass"))
    outcomes = [_outcome(b, errored, expect, summary.get("sim_time_s")) for b in bounds]
    failures = sum(1 for o in outcomes if o and o[0] == "failure")
    skipped = sum(1 for o in outcomes if o and o[0] == "skipped")
    tests = len(bounds) + int(errored)
    wall = summary.get("wall_time_s")
    time_s = f"{wall:.3f}" if isinstance(wall, (int, float)) else "0"
    case_time = f"{wall / tests:.3f}" if isinstance(wall, (int, float)) and tests else "0"
    counts = {"tests": str(tests), "failures": str(failures), "errors": str(int(errored)),
              "skipped": str(skipped), "time": time_s}
    root = ET.Element("testsuites", {"name": "udrobot-bench", **counts})
    suite = ET.SubElement(root, "testsuite", {"name": scenario, **counts})
    properties = ET.SubElement(suite, "properties")
    for name, value in (("scenario_file", summary.get("scenario_file")), ("seed", summary.get("seed")),
                        ("verdict", summary.get("verdict")), ("expect", expect),
                        ("sim_time_s", summary.get("sim_time_s")),
                        *((f"version.{k}", v) for k, v in (summary.get("versions") or {}).items())):
        ET.SubElement(properties, "property", {"name": name, "value": _number(value)})
    classname = f"udrobot.{scenario}.seed{summary.get('seed', 0)}"
    if errored:
        case = ET.SubElement(suite, "testcase", {"classname": classname, "name": "run", "time": case_time})
        message = str(summary.get("error") or "the run aborted")
        error = ET.SubElement(case, "error", {"message": message, "type": "RunError"})
        error.text = message
    for b, outcome in zip(bounds, outcomes):
        case = ET.SubElement(suite, "testcase", {"classname": classname, "name": str(b.get("name", "?")),
                                                 "time": case_time})
        props = ET.SubElement(case, "properties")
        for name in ("metric", "value", "limit", "comparator", "unit"):
            value = b.get(name)
            if isinstance(value, (list, tuple)):
                value = f"[{', '.join(_number(v) for v in value)}]"
            ET.SubElement(props, "property", {"name": name, "value": "undefined" if value is None else _number(value)})
        if (b.get("calibration") or {}).get("note"):      # what the bound is worth in this pool
            ET.SubElement(props, "property", {"name": "calibration", "value": b["calibration"]["note"]})
        if outcome is not None and outcome[0] == "failure":
            failure = ET.SubElement(case, "failure", {"message": outcome[1], "type": "BoundViolated"})
            failure.text = outcome[1]
        elif outcome is not None:
            ET.SubElement(case, "skipped", {"message": outcome[1]})
    ET.indent(root)
    return ET.ElementTree(root)


def write_junit(path: str | Path, summary: Mapping) -> Path:
    """Write the JUnit XML of ``summary`` to ``path``."""
    path = Path(path)
    build(summary).write(path, encoding="utf-8", xml_declaration=True)
    return path
