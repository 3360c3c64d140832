"""Property: whatever document the scenario loader is given, the only exception that leaves
``bench.scenario.loader.load`` is the bench's own ScenarioError (naming the file).

Two sources of documents (hypothesis): random TOML documents of random keys and values
(every TOML type, nested), and mutations of the shipped ball.toml and fault scenarios
(a key deleted, a value replaced by a random one, a key added, a section replaced).
"""
from __future__ import annotations

import datetime
import json
import math
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bench.scenario import scenarios_dir
from bench.scenario.loader import SECTIONS, Scenario, load
from bench.scenario.schema import ScenarioError

ROOT = scenarios_dir()
SOURCES = [ROOT / "ball.toml", ROOT / "faults" / "combined.toml", ROOT / "faults" / "gripper_open.toml"]
KNOWN_KEYS = sorted({key for path in SOURCES for table in tomllib.loads(path.read_text()).values()
                     for item in (table if isinstance(table, list) else [table]) if isinstance(item, dict)
                     for key in item})


# ---------------------------------------------------------------------- a TOML writer for any value
def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return json.dumps(value)          # a TOML basic string (surrogates make it invalid TOML: fine too)
    if isinstance(value, (datetime.datetime, datetime.date, datetime.time)):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(type(value))


def toml_document(doc: dict) -> str:
    return "\n".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in doc.items()) + "\n"


keys = st.one_of(st.sampled_from(KNOWN_KEYS), st.sampled_from(SECTIONS), st.text(min_size=1, max_size=8))
scalars = st.one_of(
    st.booleans(), st.integers(min_value=-2**63, max_value=2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=20),
    st.sampled_from(["bus_drop", "sensor_dropout", "rmse_depth_m", "m", "rad", "1", "ahrs", "esc1", "default", "none"]),
    st.datetimes(), st.dates(), st.times())
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(keys, inner, max_size=4),
                      max_leaves=12)


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("loader") / "doc.toml"


def load_only_scenario_errors(path: Path, text: str) -> Scenario | None:
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        return load(path)
    except ScenarioError as exc:
        assert str(path) in str(exc) and exc.key and exc.expected
        return None


# ---------------------------------------------------------------------- properties
@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(doc=st.dictionaries(keys, values, max_size=6))
def test_random_documents_raise_only_scenario_errors(scratch, doc):
    load_only_scenario_errors(scratch, toml_document(doc))


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), source=st.sampled_from(SOURCES),
       operation=st.sampled_from(["delete", "replace", "add", "section"]))
def test_mutated_real_scenarios_raise_only_scenario_errors(scratch, data, source, operation):
    doc = tomllib.loads(source.read_text())
    section = data.draw(st.sampled_from(sorted(doc)))
    table = doc[section]
    if isinstance(table, list):                       # [[faults]] / [[bounds]]: one of its tables
        table = table[data.draw(st.integers(0, len(table) - 1))] if table else {}
    if operation == "section":
        doc[section] = data.draw(values)
    elif operation == "add" or not table:
        table[data.draw(keys)] = data.draw(values)
    else:
        key = data.draw(st.sampled_from(sorted(table)))
        if operation == "delete":
            del table[key]
        else:
            table[key] = data.draw(values)
    load_only_scenario_errors(scratch, toml_document(doc))


@settings(max_examples=100, deadline=None)
@given(raw=st.binary(max_size=200))
def test_random_bytes_raise_only_scenario_errors(scratch, raw):
    scratch.write_bytes(raw)
    try:
        load(scratch)
    except ScenarioError:
        pass


WRONG = [[], {}, [[1]], {"a": 1}, 0, -1, 2**63 - 1, -0.5, float("nan"), float("inf"), "", "x", True,
         datetime.date(2000, 1, 1), datetime.time(1, 2, 3)]


def test_every_key_of_a_real_scenario_with_a_value_of_every_type(scratch):
    """Deterministic sweep: each key of each table of combined.toml set to each kind of wrong value."""
    source = tomllib.loads((ROOT / "faults" / "combined.toml").read_text())
    tried = 0
    for section, table in source.items():
        for index, item in enumerate(table if isinstance(table, list) else [table]):
            for key in item:
                for value in WRONG:
                    doc = tomllib.loads((ROOT / "faults" / "combined.toml").read_text())
                    target = doc[section][index] if isinstance(doc[section], list) else doc[section]
                    target[key] = value
                    load_only_scenario_errors(scratch, toml_document(doc))
                    tried += 1
    assert tried > 500


def test_the_writer_round_trips_the_shipped_scenarios(scratch):
    """The property tests write what they mean: an unmutated document loads as the original does."""
    for source in SOURCES:
        doc = tomllib.loads(source.read_text())
        assert tomllib.loads(toml_document(doc)) == doc
        loaded = load_only_scenario_errors(scratch, toml_document(doc))
        assert loaded is not None and loaded.name == load(source).name
