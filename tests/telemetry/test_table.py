"""Loading telemetry.csv and deriving stages and events."""
from __future__ import annotations

import numpy as np
import pytest

from bench.telemetry.table import COLUMNS, Telemetry, TelemetryError


def small() -> Telemetry:
    n = 10
    return Telemetry.from_arrays(
        time_s=np.arange(n) * 0.01,
        stage=np.array([0, 0, 1, 1, 2, 2, 2, 3, 4, 4]),
        **{"try": np.array([0, 0, 0, 0, 1, 2, 2, 2, 2, 2])},
        payload_attached=np.array([0, 0, 0, 0, 0, 1, 1, 1, 0, 0]),
        payload_kg=np.full(n, 0.25),
        contact=np.array([0, 0, 0, 1, 1, 0, 0, 0, 0, 0]),
    )


def test_columns_are_the_contract():
    assert len(COLUMNS) == len(set(COLUMNS)) == 75
    assert COLUMNS[:3] == ("time_s", "stage", "try")
    assert {"cmd4", "rpm4", "thrust4_N", "controller_mode", "sensor_depth_m"} <= set(COLUMNS)
    assert {"F_ext_z_N", "M_ext_z_Nm", "supply_voltage_V"} <= set(COLUMNS)          # what the pool applied


def test_save_and_load_round_trip(tmp_path):
    tel = small()
    loaded = Telemetry.load(tel.save(tmp_path / "telemetry.csv"))
    assert loaded.names == tel.names
    for name in tel:
        np.testing.assert_allclose(loaded[name], tel[name])
    assert loaded["try"][5] == 2 and loaded.payload_kg[0] == 0.25
    assert not loaded.truncated


def test_stages_touch_and_skip_the_pre_roll():
    stages = small().stages()
    assert [(s.stage, s.start_s, s.end_s) for s in stages] == [
        (1, 0.02, 0.04), (2, 0.04, 0.07), (3, 0.07, 0.08), (4, 0.08, 0.09)]


def test_events_are_derived_in_time_order():
    events = [(round(e.time_s, 2), e.kind) for e in small().events()]
    assert events == [
        (0.02, "stage"), (0.03, "contact"), (0.04, "stage"), (0.04, "try"), (0.05, "try"),
        (0.05, "grasp"), (0.07, "stage"), (0.08, "stage"), (0.08, "release")]
    grasp = next(e for e in small().events() if e.kind == "grasp")
    assert "0.250 kg" in grasp.detail


def test_truncated_last_row_of_an_aborted_run_is_dropped(tmp_path):
    path = small().save(tmp_path / "telemetry.csv")
    text = path.read_text()
    path.write_text(text + "0.1,4,2,")                 # the master died mid-row
    loaded = Telemetry.load(path)
    assert len(loaded) == 10 and loaded.truncated


def test_header_only_file_is_an_empty_recording(tmp_path):
    path = tmp_path / "telemetry.csv"
    path.write_text(",".join(COLUMNS) + "\n")
    tel = Telemetry.load(path)
    assert len(tel) == 0 and tel.stages() == [] and tel.events() == []


@pytest.mark.parametrize("text, message", [
    ("", "empty file"),
    ("time_s,stage\n0.0,1\n0.01,x\n", "expected 2 numbers per row"),
    ("time_s,stage\n0.0,1\n0.01,1,5\n", "expected 2 numbers per row"),
    ("time_s,time_s\n0,0\n", "duplicate column"),
    ("stage\n1\n", "no time_s column"),
    ("time_s,stage\n0.0,1\n0.0,1\n", "time_s must increase"),
])
def test_bad_files_name_the_file_and_the_problem(tmp_path, text, message):
    path = tmp_path / "telemetry.csv"
    path.write_text(text)
    with pytest.raises(TelemetryError, match=message) as info:
        Telemetry.load(path)
    assert str(path) in str(info.value)


def test_missing_file_and_missing_column_are_clear(tmp_path):
    with pytest.raises(TelemetryError, match="cannot read"):
        Telemetry.load(tmp_path / "nope.csv")
    with pytest.raises(TelemetryError, match="no column 'depth_m'"):
        small()["depth_m"]
    with pytest.raises(AttributeError, match="no column 'depth_m'"):
        small().depth_m
    assert not hasattr(small(), "depth_m") and hasattr(small(), "stage")


def test_columns_are_read_only_and_lengths_must_agree():
    tel = small()
    with pytest.raises(ValueError):
        tel.stage[0] = 3
    with pytest.raises(TelemetryError, match="has 3 rows, expected 2"):
        Telemetry.from_arrays(time_s=[0.0, 0.01], stage=[1, 1, 1])
