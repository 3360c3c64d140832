"""The C FMU and the NumPy twin are two implementations of the same equations: they must agree."""
from __future__ import annotations

import numpy as np

from bench.fmu import OUTPUTS, Payload, Plant
from bench.twin import Twin

TOLERANCE = dict(rtol=1e-9, atol=1e-9)


def lockstep(plant: Plant, twin: Twin, schedule, seconds: float, h: float = 0.01) -> float:
    """Step both with the same inputs; assert agreement after every step; return the worst difference."""
    worst = 0.0
    for k in range(round(seconds / h)):
        inputs = schedule(k * h)
        if inputs is not None:
            n_rpm, payload = inputs
            plant.set_rotor_speeds(n_rpm), twin.set_rotor_speeds(n_rpm)
            plant.set_payload(payload), twin.set_payload(payload)
        plant.do_step(h)
        twin.do_step(h)
        fmu, ref = plant.outputs.values, twin.outputs()
        np.testing.assert_allclose(fmu, ref, **TOLERANCE, err_msg=f"at t = {plant.time_s:.2f} s ({OUTPUTS})")
        worst = max(worst, float(np.max(np.abs(fmu - ref) / (1.0 + np.abs(ref)))))
    return worst


def test_fmu_matches_the_twin_on_random_inputs_for_five_seconds(fmu_path):
    rng = np.random.default_rng(20240501)
    start = dict(zip(("x", "y", "z", "phi", "theta", "psi"),
                     [*rng.uniform(-1, 1, 2), 1.0, *rng.uniform(-0.3, 0.3, 3)]))
    payload = Payload(mass_kg=0.77, volume_m3=0.00075, position_b_m=tuple(rng.uniform(-0.05, 0.05, 2)) + (0.27,),
                      added_mass_kg=0.3, drag_Kq=2.0)
    parameters = {"tether_bias": 0.3, "r_com_x": 0.003, "r_cob_z": -0.01}

    def schedule(t: float):
        if round(t / 0.01) % 20:
            return None
        return rng.uniform(-2000.0, 2000.0, 4), payload if 1.5 <= t < 3.5 else None

    with Plant(fmu_path, parameters, start) as plant:
        worst = lockstep(plant, Twin(parameters, start), schedule, 5.0)
        assert plant.outputs.contact == 0.0
    assert worst < 1e-9


def test_fmu_matches_the_twin_through_floor_contact(fmu_path):
    start = {"z": 1.55, "theta": 0.05}
    with Plant(fmu_path, start=start) as plant:
        lockstep(plant, Twin(start=start), lambda t: ([2500.0, 2000.0, 2500.0, 2000.0], None) if t == 0 else None, 2.0)
        assert plant.outputs.contact == 1.0


def test_fmu_matches_the_twin_through_the_surface(fmu_path):
    start = {"z": 0.4, "phi": 0.1}
    with Plant(fmu_path, start=start) as plant:
        lockstep(plant, Twin(start=start), lambda t: ([-1500.0] * 4, None) if t == 0 else None, 2.0)
        assert plant.outputs.z < 0.1   # the hull is breaching


def test_fmu_matches_the_twin_under_external_force_and_moment(fmu_path):
    """The disturbance inputs (a force in {n}, a moment in {b}) mean the same in both."""
    rng = np.random.default_rng(7)
    start = {"z": 1.0, "phi": 0.2, "theta": -0.1, "psi": 0.7}
    with Plant(fmu_path, start=start) as plant:
        twin = Twin(start=start)
        for k in range(4):
            F, M = rng.uniform(-3.0, 3.0, 3), rng.uniform(-0.3, 0.3, 3)
            plant.set_disturbance(F, M), twin.set_disturbance(F, M)
            lockstep(plant, twin, lambda t: None, 1.0)
        assert abs(plant.outputs.u) + abs(plant.outputs.v) > 0.01      # it was pushed
