"""Logs that cannot be judged: a clear error naming what is missing, exit status 2, nothing written."""
from __future__ import annotations

import pytest
from support.recorded import QUICK, first_seconds, rewrite, set_options, without

from bench.canbus.ids import DataTypeId as D
from bench.cli import main
from bench.errors import BadInput


def _judge(log, out, capsys, *options) -> str:
    status = main(["judge", str(log), "--scenario", "ball", "--out", str(out), *options])
    err = capsys.readouterr().err
    assert status == 2, err
    assert not out.exists() and not any(p.name.startswith(f".{out.name}.") for p in out.parent.iterdir())
    return err


@pytest.fixture
def short_log(classic_run):
    return classic_run.out_dir / "bus.log"


def test_empty(tmp_path, capsys):
    (tmp_path / "empty.log").write_text("")
    assert "empty file" in _judge(tmp_path / "empty.log", tmp_path / "out", capsys)


def test_a_cut_last_line(short_log, tmp_path, capsys):
    data = short_log.read_bytes()
    cut = tmp_path / "cut.log"
    cut.write_bytes(data[: len(data) - 20])
    assert "truncated: its last line is cut" in _judge(cut, tmp_path / "out", capsys)


def test_a_partial_binary_file(short_log, tmp_path, capsys):
    blf = rewrite(short_log, tmp_path / "whole.blf")
    part = tmp_path / "part.blf"
    part.write_bytes(blf.read_bytes()[: blf.stat().st_size // 2 + 7])
    err = _judge(part, tmp_path / "out", capsys)
    assert "part.blf" in err and ("truncated" in err or "cannot be read" in err)


@pytest.mark.parametrize("name, text", [("bus.xyz", "(0.0) vcan0 123#00\n"), ("notes.log", "hello, world\n")])
def test_not_a_can_log(tmp_path, capsys, name, text):
    (tmp_path / name).write_text(text)
    err = _judge(tmp_path / name, tmp_path / "out", capsys)
    assert name in err and ("python-can" in err or "no CAN frames" in err)


@pytest.mark.parametrize("gone, says", [
    ((D.AHRS_SOLUTION, D.STATIC_PRESSURE), "no ahrs.Solution from the AHRS (node 40)"),
    ((D.STATIC_PRESSURE,), "no air_data.StaticPressure from the depth sensor (node 41)"),
    ((D.PILOT_SETPOINT,), "no udrobot.PilotSetpoint from the pilot station (node 50)"),
])
def test_missing_messages_are_named(short_log, tmp_path, capsys, gone, says):
    log = rewrite(short_log, tmp_path / "part.log", without(*gone))
    err = _judge(log, tmp_path / "out", capsys)
    assert says in err and "--nodes" in err


def test_a_log_of_another_procedure(quick_run, tmp_path, capsys):
    log = quick_run.out_dir / "bus.log"
    # the shipped ball holds four carry depths; this log's pilot held two (1.0 and 0.6 m): 0.5 m never comes
    err = _judge(log, tmp_path / "out", capsys)
    assert "carry depth 2 ([pilot].carry_depths_m)" in err and "0.5 m" in err
    short = rewrite(log, tmp_path / "short.log", first_seconds(20.0))
    err = _judge(short, tmp_path / "out", capsys, "--set", "pilot.approach_depth_m=0.4")
    assert "approach depth ([pilot].approach_depth_m)" in err and "0.4 m" in err


def test_a_log_far_longer_than_the_time_limit(quick_run, tmp_path, capsys):
    err = _judge(quick_run.out_dir / "bus.log", tmp_path / "out", capsys,
                 *set_options({**QUICK, "scenario.duration_s": 40.0}))
    assert "far beyond the time limit of scenario ball (40 s" in err


def test_a_bad_nodes_file(short_log, tmp_path, capsys):
    nodes = tmp_path / "nodes.toml"
    nodes.write_text("esc9 = 3\n")
    err = _judge(short_log, tmp_path / "out", capsys, "--nodes", str(nodes))
    assert f"{nodes}: esc9: expected one of the roles" in err


def test_a_full_out_folder_is_refused_before_reading(short_log, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    assert main(["judge", str(short_log), "--scenario", "ball", "--out", str(out)]) == 2
    assert "not empty" in capsys.readouterr().err and [p.name for p in out.iterdir()] == ["mine.txt"]


def test_a_failure_while_writing_leaves_nothing_half_written(short_log, tmp_path, monkeypatch):
    from bench.recorded import command
    from bench.scenario.loader import load
    from bench.scenario.resolve import resolve_scenario

    def disk_full(*args, **kwargs):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(command, "write_html", disk_full)        # the last file of the folder
    out = tmp_path / "out"
    with pytest.raises(BadInput, match="No space left on device"):
        command.judge_log(short_log, load(resolve_scenario("ball")), out=out)
    assert list(tmp_path.iterdir()) == []
