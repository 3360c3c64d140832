"""FMI 3.0 Co-Simulation from the same sources: valid, compilable by fmpy, same results as FMI 2.0."""
from __future__ import annotations

import shutil
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from bench.fmu import OUTPUTS, build
from support.paths import ROOT


@pytest.fixture(scope="module")
def fmu3_path():
    return build(fmi_version="3.0")


def simulate(path, **kwargs):
    inputs = np.array([(0.0, 900.0, -400.0, 700.0, 0.0)],
                      dtype=[("time", float), ("n1", float), ("n2", float), ("n3", float), ("n4", float)])
    return fmpy.simulate_fmu(str(path), stop_time=2.0, output_interval=0.01, output=list(OUTPUTS), input=inputs,
                             start_values={"phi0": 0.3, "theta0": -0.1}, **kwargs)


def test_the_fmi3_fmu_validates_and_declares_fmi3(fmu3_path):
    assert validate_fmu(str(fmu3_path)) == []
    md = fmpy.read_model_description(str(fmu3_path))
    assert md.fmiVersion == "3.0" and md.coSimulation is not None
    assert [u.variable.name for u in md.outputs] == list(OUTPUTS)
    assert md.buildConfigurations[0].sourceFileSets[0].preprocessorDefinitions[0].name == "DISABLE_PREFIX"


def test_fmi3_and_fmi2_give_the_same_trajectory(fmu_path, fmu3_path):
    r2, r3 = simulate(fmu_path), simulate(fmu3_path)
    for name in OUTPUTS:
        np.testing.assert_array_equal(r3[name], r2[name], err_msg=name)
    assert abs(r3["phi"]).max() > 0.1   # the inputs did something


def test_fmi3_errors_are_statuses_with_messages(fmu3_path):
    messages = []
    with pytest.raises(FMICallException):
        fmpy.simulate_fmu(str(fmu3_path), stop_time=1.0, start_values={"m": -2.0},
                          logger=lambda *args: messages.append(args[-1]))
    assert any(b"m = -2: expected > 0" in m for m in messages)


@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy's own build path needs CMake")
def test_fmpy_compiles_the_fmi3_sources_with_the_build_description(fmu3_path, tmp_path):
    from fmpy.build import build_platform_binary
    unzipdir = Path(fmpy.extract(str(fmu3_path), tmp_path / "fmu"))
    shutil.rmtree(unzipdir / "binaries")
    (tmp_path / "cmake").mkdir()
    build_platform_binary(unzipdir, build_dir=tmp_path / "cmake")   # unprefixed names thanks to DISABLE_PREFIX
    result = fmpy.simulate_fmu(str(unzipdir), stop_time=0.5, output_interval=0.01, output=["z"])
    reference = fmpy.simulate_fmu(str(fmu3_path), stop_time=0.5, output_interval=0.01, output=["z"])
    assert result["z"][-1] == pytest.approx(reference["z"][-1], rel=1e-12)


def test_a_run_on_the_fmi3_fmu_records_what_the_fmi2_run_records(fmu_path, fmu3_path, tmp_path):
    """``bench run --fmu`` takes the FMI 3.0 build: the same scenario and seed give the same
    telemetry.csv and bus.log, byte for byte, as on the FMI 2.0 build."""
    from bench.cosim.runner import RunOptions, run_scenario
    from bench.scenario.loader import load

    scenario = load(ROOT / "scenarios" / "faults" / "esc_errors.toml")
    outcomes = {}
    for name, path in (("fmi2", fmu_path), ("fmi3", fmu3_path)):
        outcomes[name] = run_scenario(scenario, RunOptions(out_dir=tmp_path / name, progress=False, report=False,
                                                           fmu=Path(path)))
    assert outcomes["fmi3"].exit_status == outcomes["fmi2"].exit_status == 0
    assert outcomes["fmi3"].summary["versions"]["fmu"] == outcomes["fmi2"].summary["versions"]["fmu"]
    for file in ("telemetry.csv", "bus.log"):
        assert (tmp_path / "fmi3" / file).read_bytes() == (tmp_path / "fmi2" / file).read_bytes(), file
    assert outcomes["fmi3"].summary["metrics"]["rmse"]["depth_m"] > 0      # it flew
