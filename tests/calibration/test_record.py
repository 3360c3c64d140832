"""The shipped calibration record (bench/calibration/shipped.json) and what a run reports from it: on each
RMS bound of a calibrated procedure, what the bound is worth in this pool."""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from bench.calibration import paper, trust
from bench.cosim.runner import RunOptions, run_scenario
from bench.errors import BadInput
from bench.report.junit import build
from bench.scenario.loader import load
from bench.scenario.resolve import resolve_scenario
from support.pool import scenario


def test_the_shipped_record_is_of_the_shipped_procedures_as_they_are_now():
    record = trust.load_record()
    assert record is not None and sorted(record["objects"]) == sorted(paper.OBJECTS)
    for obj, entry in record["objects"].items():
        path = resolve_scenario(obj)
        assert entry["fingerprint"] == trust.fingerprint(load(path)), (
            f"{path} is not the procedure calibrated in {trust.RECORD}: run bench calibrate on it and record the "
            "result (bench calibrate --tables DIR... --record; docs/calibration.md)")
        assert entry["seeds"] >= 10 and sorted(entry["cells"]) == sorted(paper.AXES)
        for axis, cell in entry["cells"].items():
            assert cell["paper"] == paper.RMS[obj][axis].value
            assert cell["ratio"] == pytest.approx(cell["median"] / cell["paper"])
            assert cell["in_band"] == (paper.BAND[0] <= cell["ratio"] <= paper.BAND[1])
            assert cell["p10"] <= cell["median"] <= cell["p90"]


def test_the_shipped_controller_passed_every_pool_procedure_at_most_of_the_recorded_seeds():
    """The record is of the shipped procedures as they are (above), so its pass counts are the shipped
    controller's in the calibrated pool: a pool or a procedure that it fails at half the seeds or more cannot
    be recorded without this test failing.  (A point estimate: bench sweep sweeps/procedures.toml judges the
    pass rates with their confidence, on other seeds; docs/calibration.md.)"""
    objects = trust.load_record()["objects"]
    assert sorted(objects) == sorted(paper.OBJECTS)
    for obj, entry in objects.items():
        assert entry["passed"] > entry["seeds"] / 2, (obj, entry["passed"], entry["seeds"])


def test_the_fingerprint_is_the_procedure_and_its_pool_not_the_seed_the_wiring_or_the_texts():
    path = resolve_scenario("ball")
    base = trust.fingerprint(load(path))
    same = [load(path).with_seed(7),
            load(path, overrides={"run.controller": "udrobot-controller --config x.toml"}),
            load(path, overrides={"scenario.description": "another text", "pool.tether.source": "assumed: another"})]
    assert all(trust.fingerprint(s) == base for s in same)
    other = [load(path, overrides={"pool.tether.twist_std_Nm": 0.5}),
             load(path, overrides={"scenario.duration_s": 100.0}),
             load(path, overrides={"pilot.max_tilt_rad": 0.2}),
             load(path, overrides={"scenario.profile": "ideal"}),
             replace(load(path), bounds=load(path).bounds[1:])]
    assert len({trust.fingerprint(s) for s in other} | {base}) == len(other) + 1


def _record(s, cells: dict[str, tuple[float, float]]) -> dict:
    """A record of ``s`` whose cells have the given (median, ratio to the paper)."""
    return {"objects": {s.name: {"fingerprint": trust.fingerprint(s), "seeds": 20, "passed": 15, "cells": {
        axis: {"paper": median / ratio, "median": median, "p10": 0.9 * median, "p90": 1.1 * median, "ratio": ratio,
               "in_band": paper.BAND[0] <= ratio <= paper.BAND[1]} for axis, (median, ratio) in cells.items()}}}}


def test_a_run_of_the_calibrated_procedure_says_what_each_rms_bound_is_worth(tmp_path, monkeypatch, capsys):
    s = scenario("ball", **{"scenario.duration_s": 3.0})
    record = tmp_path / "record.json"
    record.write_text(json.dumps(_record(s, {"depth": (0.05, 1.0), "pitch": (0.005, 0.2)})))
    monkeypatch.setattr(trust, "RECORD", record)
    summary = run_scenario(s, RunOptions(out_dir=tmp_path / "run", progress=False, report=False)).summary
    bounds = {b["metric"]: b for b in summary["bounds"]}
    depth, pitch = bounds["rmse_depth_m"]["calibration"], bounds["rmse_pitch_rad"]["calibration"]
    assert depth["judges"] and depth["note"].startswith("calibrated:")
    assert not pitch["judges"]
    assert pitch["limit_over_median"] == pytest.approx(bounds["rmse_pitch_rad"]["limit"] / 0.005)
    assert f"up to {pitch['limit_over_median']:.1f} x worse than the shipped one" in pitch["note"]
    assert "calibration" not in bounds["rmse_roll_rad"] and "calibration" not in bounds["grasp_tries"]
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["bounds"] == summary["bounds"]
    out = capsys.readouterr().out
    assert "note: pitch RMS error: not calibrated" in out and "note: depth RMS error" not in out
    junit = build(summary).getroot()
    notes = [p.get("value") for p in junit.iter("property") if p.get("name") == "calibration"]
    assert notes == [depth["note"], pitch["note"]]


def test_a_broken_record_costs_the_notes_not_the_summary(tmp_path, monkeypatch, caplog):
    record = tmp_path / "record.json"
    record.write_text("{")
    monkeypatch.setattr(trust, "RECORD", record)
    with pytest.raises(BadInput, match=r"record.json: not a calibration record"):
        trust.load_record()
    s = scenario("ball", **{"scenario.duration_s": 1.0})
    summary = run_scenario(s, RunOptions(out_dir=tmp_path / "run", progress=False, report=False,
                                         table=False)).summary
    assert summary["verdict"] in ("pass", "fail") and summary["error"] is None
    assert not any("calibration" in b for b in summary["bounds"])
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["bounds"] == summary["bounds"]
    assert "not a calibration record" in caplog.text


def test_a_run_of_another_pool_or_without_a_record_is_not_annotated():
    s = load(resolve_scenario("ball"))
    dicts = [{"metric": "rmse_pitch_rad", "limit": 0.0173, "comparator": "le", "unit": "rad"}]
    changed = load(resolve_scenario("ball"), overrides={"pool.tether.twist_std_Nm": 0.5})
    trust.annotate(changed, dicts, _record(s, {"pitch": (0.005, 0.2)}))
    trust.annotate(s, dicts, None)
    assert "calibration" not in dicts[0]
    trust.annotate(s.with_seed(3), dicts, _record(s, {"pitch": (0.005, 0.2)}))
    assert dicts[0]["calibration"]["judges"] is False


def _calibration_folder(folder: Path, scenario_text: str, seeds: int = trust.MIN_SEEDS) -> Path:
    """A calibration folder of the ball at ``seeds`` seeds, every run of ``scenario_text``."""
    runs = []
    for seed in range(1, seeds + 1):
        run = folder / "runs" / f"ball-{seed:04d}"
        run.mkdir(parents=True)
        (run / "scenario.toml").write_text(scenario_text)
        runs.append({"scenario": "ball", "seed": seed, "verdict": "pass", "dir": f"runs/ball-{seed:04d}", "bounds": []})
    (folder / "sweep.json").write_text(json.dumps({"runs": runs}))
    return folder


def test_recording_refuses_runs_that_are_not_of_the_shipped_procedure(tmp_path):
    from bench.calibrate.run import join, tables

    path = resolve_scenario("ball")
    shipped = {"ball": load(path)}
    text = path.read_text()
    good = _calibration_folder(tmp_path / "good", text)
    doc = trust.make_record([good], tables(join([good])), shipped)
    assert doc["objects"]["ball"]["fingerprint"] == trust.fingerprint(shipped["ball"])
    assert doc["objects"]["ball"]["seeds"] == trust.MIN_SEEDS
    changed = text.replace("twist_std_Nm = 0.3 ", "twist_std_Nm = 0.5 ")
    assert changed != text
    bad = _calibration_folder(tmp_path / "bad", changed)
    with pytest.raises(BadInput, match=r"the ball runs are not of the shipped .*ball.toml"):
        trust.make_record([bad], tables(join([bad])), shipped)
    few = _calibration_folder(tmp_path / "few", text, seeds=trust.MIN_SEEDS - 1)
    with pytest.raises(BadInput, match=rf"{trust.MIN_SEEDS - 1} ball runs; expected at least {trust.MIN_SEEDS}"):
        trust.make_record([few], tables(join([few])), shipped)


def test_bench_calibrate_record_needs_the_tables_and_writes_where_it_is_told(tmp_path, capsys):
    from bench.cli import main

    assert main(["calibrate", "--record"]) == 2
    assert "--record: expected --tables" in capsys.readouterr().err
    folder = _calibration_folder(tmp_path / "cal", resolve_scenario("ball").read_text())
    out = tmp_path / "record.json"
    main(["calibrate", "--tables", str(folder), "--record", str(out)])
    assert f"recorded: {out}" in capsys.readouterr().out
    assert trust.load_record(out)["objects"]["ball"]["fingerprint"] == trust.fingerprint(load(resolve_scenario("ball")))


def test_recording_one_object_keeps_the_others_while_they_are_of_the_shipped_procedures(tmp_path, capsys):
    """bench calibrate --objects plant, then --record: the ball's and the bottle's entries stay, unless
    their scenario changed since (then they are dropped, and the command says so)."""
    from bench.cli import main

    shipped = trust.load_record()
    out = tmp_path / "record.json"
    stale = {**shipped["objects"]["plant"], "fingerprint": "0" * 16}
    out.write_text(json.dumps({"objects": {"bottle": shipped["objects"]["bottle"], "plant": stale,
                                           "ball": {**shipped["objects"]["ball"], "seeds": 99}}}))
    folder = _calibration_folder(tmp_path / "cal", resolve_scenario("ball").read_text())
    main(["calibrate", "--tables", str(folder), "--record", str(out)])
    printed = capsys.readouterr().out
    objects = trust.load_record(out)["objects"]
    assert sorted(objects) == ["ball", "bottle"]
    assert objects["ball"]["seeds"] == trust.MIN_SEEDS and objects["ball"]["folders"] == ["cal"]   # recorded anew
    assert objects["bottle"]["cells"] == shipped["objects"]["bottle"]["cells"]                      # kept
    assert "  ball: cal" in printed and "  plant: none (not calibrated as it is now)" in printed


def test_a_sweep_keeps_the_note_of_each_bound_that_does_not_judge():
    from types import SimpleNamespace

    from bench.sweep.html import _pass_rates
    from bench.sweep.results import not_judging, run_record

    def bound(name, metric, judges=None):
        b = {"name": name, "metric": metric, "value": 0.01, "limit": 0.0685, "comparator": "le", "unit": "rad",
             "passed": True}
        if judges is not None:
            b["calibration"] = {"judges": judges, "note": f"{'' if judges else 'not '}calibrated: {name}"}
        return b

    summary = {"verdict": "pass", "bounds": [bound("pitch RMS error", "rmse_pitch_rad", False),
                                             bound("depth RMS error", "rmse_depth_m", True),
                                             bound("grasp within the allowed tries", "grasp_tries")]}
    plan = SimpleNamespace(id="bottle-0000", scenario="bottle", base="scenarios/bottle.toml", varied={}, seed=1,
                           hash="0")
    record = run_record(plan, {"summary": summary, "wall_time_s": 1.0}, "runs/bottle-0000", 1)
    assert not_judging([record]) == {("bottle", "pitch RMS error"): "not calibrated: pitch RMS error"}
    table = _pass_rates([record])
    assert table.count('class="warn"') == 1 and "not calibrated: pitch RMS error" in table
