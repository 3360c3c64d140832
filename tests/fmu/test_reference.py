"""The FMU reproduces its reference result fmus/UDrobot/UDrobot_ref.csv (and the twin agrees with it).

Regenerate the CSV after an intended change of the model: ``python tests/fmu/test_reference.py``.
"""
from __future__ import annotations

import sys

import numpy as np

from bench.fmu import OUTPUTS, Payload, Plant, build
from bench.twin import Twin
from support.paths import ROOT

CSV = ROOT / "fmus" / "UDrobot" / "UDrobot_ref.csv"
H, SAMPLE, DURATION = 0.01, 5, 10.0        # 10 ms steps, a row every 50 ms, 10 s
START = {"z": 1.0}
BOTTLE = Payload(mass_kg=0.77, volume_m3=0.00075, position_b_m=(0.0, 0.03, 0.25), added_mass_kg=0.2, drag_Kq=1.0)
#: (from t in s, rotor speeds n1..n4 in rpm, payload held)
SCHEDULE = [
    (0.0, (0.0, 0.0, 0.0, 0.0), False),           # float
    (1.0, (900.0, 900.0, 900.0, 900.0), False),   # dive
    (3.0, (600.0, 600.0, 1000.0, 1000.0), False), # roll to starboard (K row of (15))
    (4.0, (900.0, 600.0, 600.0, 900.0), True),    # grasp; nose up (M row)
    (6.0, (900.0, 700.0, 900.0, 700.0), True),    # yaw (N row)
    (8.0, (-800.0, -800.0, -800.0, -800.0), False),  # release; ascend
]


def inputs_at(t: float):
    return next((n, BOTTLE if held else None) for start, n, held in reversed(SCHEDULE) if t >= start - 1e-9)


def reference_run(plant) -> np.ndarray:
    """Rows of (time, OUTPUTS...) every SAMPLE steps; works with Plant and Twin alike."""
    outputs = (lambda: plant.outputs.values) if isinstance(plant, Plant) else plant.outputs
    rows = [[0.0, *outputs()]]
    for k in range(round(DURATION / H)):
        n_rpm, payload = inputs_at(k * H)
        plant.set_rotor_speeds(n_rpm)
        plant.set_payload(payload)
        plant.do_step(H)
        if (k + 1) % SAMPLE == 0:
            rows.append([(k + 1) * H, *outputs()])
    return np.array(rows)


def read_reference() -> np.ndarray:
    return np.loadtxt(CSV, delimiter=",", skiprows=1)


def test_the_reference_csv_has_the_outputs_as_columns():
    assert CSV.read_text().splitlines()[0].split(",") == ["time", *OUTPUTS]


def test_the_fmu_reproduces_its_reference_result(fmu_path):
    with Plant(fmu_path, start=START) as plant:
        result = reference_run(plant)
    np.testing.assert_allclose(result, read_reference(), rtol=1e-7, atol=1e-9)


def test_the_twin_reproduces_the_reference_result():
    np.testing.assert_allclose(reference_run(Twin(start=START)), read_reference(), rtol=1e-7, atol=1e-8)


if __name__ == "__main__":
    with Plant(build(), start=START) as plant:
        rows = reference_run(plant)
    np.savetxt(CSV, rows, delimiter=",", fmt="%.17g", header=",".join(["time", *OUTPUTS]), comments="")
    print(f"wrote {CSV} ({len(rows)} rows)", file=sys.stderr)
