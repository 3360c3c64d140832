"""Running the FMU: time, determinism, internal step, payload at run time, error statuses with messages."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

import fmpy
from bench.fmu import OUTPUTS, Payload, Plant, PlantError
from support.fmu import run

BALL = Payload(mass_kg=0.121, volume_m3=0.000112, position_b_m=(0.0, 0.03, 0.25), added_mass_kg=0.05, drag_Kq=0.3)


def scripted(plant: Plant, steps: int = 200, h: float = 0.01) -> np.ndarray:
    rows = []
    for k in range(steps):
        plant.set_rotor_speeds([800.0 * math.sin(0.05 * k + i) for i in range(4)])
        plant.set_payload(BALL if 50 <= k < 150 else None)
        plant.do_step(h)
        rows.append(plant.outputs.values)
    return np.array(rows)


def test_time_is_start_plus_n_h_without_drift(fmu_path):
    with Plant(fmu_path, start_time_s=2.0) as plant:
        for _ in range(1000):
            plant.do_step(0.01)
        assert plant.time_s == 2.0 + 1000 * 0.01
        assert plant.get(["time"]) == [pytest.approx(12.0, abs=1e-12)]


def test_runs_are_deterministic_and_reset_restarts(fmu_path):
    with Plant(fmu_path, start={"z": 0.8, "phi": 0.1}) as a, Plant(fmu_path, start={"z": 0.8, "phi": 0.1}) as b:
        first, second = scripted(a), scripted(b)
        assert np.array_equal(first, second)
        a.reset()
        assert a.time_s == 0.0 and a.outputs.z == 0.8
        assert np.array_equal(scripted(a), first)


def test_the_internal_step_does_not_depend_on_the_communication_step(fmu_path):
    """10 ms steps (10 internal RK4 steps each) and 1 ms steps (1 each) are the same integration."""
    with Plant(fmu_path, start={"phi": 0.4, "theta": -0.2}) as coarse, \
            Plant(fmu_path, start={"phi": 0.4, "theta": -0.2}) as fine:
        run(coarse, 2.0, h=0.01)
        run(fine, 2.0, h=0.001)
        np.testing.assert_allclose(coarse.outputs.values, fine.outputs.values, rtol=1e-12, atol=1e-12)


def test_h_int_sets_the_internal_step(fmu_path):
    """Halving h_int changes the result by an RK4-sized amount (1e-9 here), not by nothing."""
    with Plant(fmu_path, start={"phi": 0.4}) as a, Plant(fmu_path, {"h_int": 5e-4}, start={"phi": 0.4}) as b:
        run(a, 1.0), run(b, 1.0)
        diff = abs(a.outputs.p - b.outputs.p)
        assert 0.0 < diff < 1e-7


def test_payload_can_be_attached_and_released_without_reinstantiating(fmu_path):
    with Plant(fmu_path, start={"z": 1.0}) as plant:
        run(plant, 0.5)
        before = plant.outputs.dw
        plant.set_payload(BALL)
        plant.do_step(0.01)
        with_ball = plant.outputs
        assert with_ball.dw > before            # net weight 0.09 N makes the robot rise more slowly
        assert with_ball.dp != 0.0              # off-centre (y = 3 cm): a roll moment
        plant.set_payload(None)
        run(plant, 0.5)
        assert plant.outputs.dw < with_ball.dw


def test_fmu_state_can_be_saved_and_restored(fmu_path):
    md = fmpy.read_model_description(str(fmu_path))
    unzipdir = fmpy.extract(str(fmu_path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="UDrobot")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vr = [v.valueReference for v in md.modelVariables if v.name in ("z", "w")]
    fmu.doStep(0.0, 0.5)
    state = fmu.deSerializeFMUstate(fmu.serializeFMUstate(fmu.getFMUstate()))
    fmu.doStep(0.5, 0.5)
    later = fmu.getReal(vr)
    fmu.setFMUstate(state)
    fmu.doStep(0.5, 0.5)
    assert fmu.getReal(vr) == later
    fmu.terminate()
    fmu.freeInstance()


# ---------------------------------------------------------------- errors: a status and a message, never NaN

def test_negative_mass_is_refused_at_initialization(fmu_path):
    with pytest.raises(PlantError, match=r"m = -1: expected > 0"):
        Plant(fmu_path, {"m": -1.0})


def test_internal_step_above_one_millisecond_is_refused(fmu_path):
    with pytest.raises(PlantError, match=r"h_int = 0.002: expected a value in \(0, 0.001\]"):
        Plant(fmu_path, {"h_int": 0.002})


def test_unknown_parameter_and_start_names_are_bad_input(fmu_path):
    from bench.fmu import FmuError
    with pytest.raises(FmuError, match=r"UDrobot.fmu: Plant parameters: 'mass' is not a parameter"):
        Plant(fmu_path, {"mass": 6.0})                   # exit status 2 in bench run, naming the FMU and the key
    with pytest.raises(FmuError, match="'depth' is not one of x, y, z"):
        Plant(fmu_path, start={"depth": 1.0})


def test_nan_rotor_speed_is_refused_and_the_state_stays_finite(fmu_path):
    with Plant(fmu_path) as plant:
        plant.do_step(0.01)
        with pytest.raises(PlantError, match=r"n2 = nan: expected a finite number"):
            plant.set_rotor_speeds([0.0, math.nan, 0.0, 0.0])
        plant.do_step(0.01)
        assert np.all(np.isfinite(plant.outputs.values))


def test_negative_payload_mass_is_refused(fmu_path):
    with Plant(fmu_path) as plant:
        with pytest.raises(PlantError, match=r"payload_m = -0.5: expected >= 0"):
            plant.set_payload(Payload(-0.5, 0.0, (0.0, 0.0, 0.2)))


def test_fixed_parameters_cannot_change_after_initialization(fmu_path):
    with Plant(fmu_path) as plant:
        with pytest.raises(PlantError, match="parameter m is fixed"):
            plant.set_variables({"m": 7.0})


def test_a_step_past_the_stop_time_is_an_error_and_keeps_the_state(fmu_path):
    with Plant(fmu_path, stop_time_s=0.05) as plant:
        run(plant, 0.05)
        before = plant.outputs.values
        with pytest.raises(PlantError, match="would pass the stop time"):
            plant.do_step(0.01)
        assert np.array_equal(plant.get(list(OUTPUTS)), before)


def test_pitching_past_the_singularity_guard_is_an_error_with_a_finite_state(fmu_path):
    # thrusters 2, 3 (front) push down, 1, 4 (rear) push up: nose down until the guard stops it
    with Plant(fmu_path, start={"theta": -1.3}) as plant:
        plant.set_rotor_speeds([-3000.0, 3000.0, 3000.0, -3000.0])
        with pytest.raises(PlantError, match=r"pitch theta = .* singular"):
            run(plant, 5.0)
        theta = plant.outputs.theta
        assert np.all(np.isfinite(plant.outputs.values)) and abs(theta) <= 1.5


def test_a_failed_instance_refuses_to_step_until_reset(fmu_path):
    with Plant(fmu_path, stop_time_s=0.01) as plant:
        plant.do_step(0.01)
        with pytest.raises(PlantError):
            plant.do_step(0.01)
        with pytest.raises(PlantError, match="not allowed in state 'failed'"):
            plant.do_step(0.01)
        plant.reset()
        plant.do_step(0.01)
        assert plant.time_s == 0.01


def test_a_refused_payload_changes_nothing(fmu_path):
    """Every value of a set call is checked before any is stored."""
    with Plant(fmu_path) as plant:
        with pytest.raises(PlantError, match=r"payload_V = -0.001: expected >= 0"):
            plant.set_payload(Payload(2.0, -0.001, (0.0, 0.0, 0.2)))
        assert plant.get(["payload_m", "payload_V"]) == [0.0, 0.0]
        with pytest.raises(ValueError, match="no FMU variable 'mass'"):
            plant.get(["mass"])


def test_the_loop_reads_the_same_outputs_as_the_named_view(fmu_path):
    with Plant(fmu_path) as plant:
        plant.set_rotor_speeds([1500.0, -800.0, 1200.0, 300.0])
        for _ in range(20):
            plant.do_step(0.01)
            values = plant.output_values()
            assert values == plant.outputs.values.tolist() and len(values) == len(OUTPUTS)
            values[0] = 1e9                                   # a list of its own
            assert plant.output_values()[0] != 1e9
