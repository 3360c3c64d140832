"""Open-loop replay of a recorded run: the plant FMU driven by what the log recorded, by multiple shooting.

The plant is the one a run uses (:mod:`bench.cosim.master`): the FMU with bench/udrobot.toml, the
scenario's ``[plant]`` and what ``[pool.mass]`` changes, and the same payload inputs.  It is driven by
the log's rotor speeds and holds the scenario's ``[object]`` from the grasp to the release found in
the log (:mod:`bench.recorded.recording`).  An underactuated robot drifts away open loop, so the
state restarts from the recorded sensors every ``horizon_s`` (multiple shooting); each segment
predicts the sensors over its horizon and the residuals are predicted minus recorded.

**The restart state** at the first sample t_0 of a segment, from the sensor samples that report the
state at t_0 (``[pool.latency]`` later):

- phi, theta, psi and p, q, r: the AHRS's attitude and rates (less the scenario's gyro bias), each the
  mean of 5 samples centred there (the sensor noise divided by about 2, unbiased for smooth motion);
- z: the sensed depth, a straight line fitted over +-0.25 s, less the port's offset R^T r_sensor;
  the heave from that line's slope: eta_1' = (0, 0, dz/dt), nu_1 = R_I^B eta_1' (4);
- x, y: the scenario's [start] position, and zero horizontal velocity: the log's sensors do not
  observe them, and nothing the replay models depends on x or y (the walls, which would, are left out);
  zero is the mean of a hovering robot's horizontal speed (a few cm/s in a bench run).

The FMU starts a segment from rest at eta (``Plant.reset``); its first step adds the generalised
impulse M nu_0 / h to the disturbance inputs (M = M_RB + M_A of (16), with the payload), which puts
nu = nu_0 at the end of that step (the FMU has no initial-velocity parameters).

**The pool.** The replay runs the ``[pool.*]`` parts whose forces follow from the state, the inputs
and the scenario (:data:`KEPT`): the mass offsets and trim, the tether's weight, drag and constant
twist, the held object's swing and the jets on it, and the sensors' latency.  It leaves out what is
random and unknown to it (the tether's slowly varying twist, the current and wash, the waves, the
sensors' noise, vibration and drift) and the walls (they act on x, y); the residuals hold those, and
the fit (:mod:`bench.recorded.identify`) is made robust to them.  In the shipped pool the tether's
twist (0.3 N m, 1 sigma) is what the controller's yaw moment mostly answers: left out, it turns the
predicted yaw away within a second, so the yaw and r residuals are the largest.  The default horizon,
2 s, keeps the drift of the unknown forces small against what the keys change (a 1 N trim error moves
the robot 0.14 m in 2 s).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from .. import params as robot_params
from ..canbus.attitude import body_to_ned_matrix
from ..pool.object import GraspObject
from ..pool.sensing import latency_steps
from ..fmu import INDEX, Plant, PlantError, ensure_built
from ..pool import Environment
from ..scenario.loader import Scenario
from ..twin import Twin
from .recording import SIGNALS, Recording

#: [pool.*] models the replay runs (the tether with its random twist off); the others are left out.
KEPT = ("mass", "tether", "swing", "jets", "latency")
LEFT_OUT = {"current": "random (recirculation, wash)", "waves": "random phase", "walls": "acts on x, y (unobserved)",
            "ahrs": "random (vibration, drift)", "depth_sensor": "random (wash, drift)",
            "power": "in the rotor speeds (esc.Status), or in the ESC model's supply"}
_OUT = [INDEX[n] for n in ("depth", "phi", "theta", "psi", "p", "q", "r")]     # SIGNALS order
_AVERAGE = 2            # samples either side of a restart sample (attitude, rates)
_DEPTH_FIT_S = 0.25     # s either side for the depth line


@dataclass
class Prediction:
    """The predicted signals on the log's samples (nan where no segment predicts), and the segments."""

    recording: Recording
    predicted: np.ndarray                   # (n, 7), SIGNALS order, as the sensors would report them
    segments: list[tuple[int, int]]         # [i0, i1) sample ranges of the shooting segments
    steps: int = 0                          # FMU steps taken

    def residuals(self) -> np.ndarray:
        """Predicted minus recorded (n, 7), yaw wrapped to (-pi, pi]; nan where not predicted."""
        r = self.predicted - self.recording.sensed
        yaw = SIGNALS.index("yaw_rad")
        r[:, yaw] = np.angle(np.exp(1j * r[:, yaw]))
        return r

    def residual_rms(self) -> dict[str, float]:
        r = self.residuals()
        return {name: float(np.sqrt(np.nanmean(r[:, i] ** 2))) for i, name in enumerate(SIGNALS)}

    def segment_of(self) -> np.ndarray:
        """The segment number of each sample (-1 where none predicts)."""
        out = np.full(len(self.recording), -1)
        for j, (i0, i1) in enumerate(self.segments):
            out[i0:i1] = j
        return out


def deterministic(scenario: Scenario) -> Scenario:
    """The scenario with only the :data:`KEPT` pool models, and the tether's random twist off."""
    pool = scenario.pool
    models = {name: m for name, m in pool.models.items() if name in KEPT}
    if "tether" in models:
        models["tether"] = dataclasses.replace(models["tether"], twist_std_Nm=0.0)
    return dataclasses.replace(scenario, pool=dataclasses.replace(pool, models=models))


def segments(rec: Recording, horizon_s: float) -> list[tuple[int, int]]:
    """[i0, i1) sample ranges of about ``horizon_s`` each, none across a gap of the log."""
    t, out = rec.time_s, []
    cuts = [0, *(k + 1 for k in rec.gaps), len(t)]
    for a, b in zip(cuts[:-1], cuts[1:]):
        i0 = a
        while b - i0 > 2 * _AVERAGE + 2:
            i1 = min(int(np.searchsorted(t, t[i0] + horizon_s - 1e-9)), b)
            if b - i1 < 2 * _AVERAGE + 2:        # too short a rest: the last segment takes it
                i1 = b
            out.append((i0, i1))
            i0 = i1
    return out


class Replay:
    """The plant of ``scenario`` (its ``[plant]``, ``[pool.*]``, ``[object]``, ``[start]``) for replays."""

    def __init__(self, scenario: Scenario, horizon_s: float = 2.0, fmu: str | Path | None = None):
        if not horizon_s > 0:
            raise ValueError(f"horizon {horizon_s} s: expected > 0")
        self.scenario, self.horizon_s = deterministic(scenario), float(horizon_s)
        self.fmu = Path(fmu) if fmu is not None else ensure_built()
        robot = robot_params.load()
        self.esc = robot.values("esc")
        self.plant_values = {**robot.values("plant"), **scenario.plant}
        probe = Environment(self.scenario, self.plant_values, self.esc)
        self.pool_values = probe.plant_parameters(self.plant_values)
        self.fmu_parameters = {**scenario.plant, **self.pool_values}       # as the master sets them
        values = {**self.plant_values, **self.pool_values}
        self.values = values
        self.sensor_b = (values["sensor_x"], values["sensor_y"], values["sensor_z"])
        self.gripper_b = (values["gripper_x"], values["gripper_y"], values["gripper_z"])
        latency = self.scenario.pool.get("latency")
        self.latency = latency_steps(latency.latency_s, scenario.info.step_s) if latency is not None else 0
        self.gyro_bias = np.array(scenario.sensors.gyro_bias_radps) + robot.values("sensors")["gyro_bias"]

    # ---------------------------------------------------------------- the parts of a segment
    def _object(self) -> GraspObject:
        v = self.values
        return GraspObject(self.scenario.object, v["floor_depth"], v["rho"], v["g"])

    def _mass_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """M of (16) without and with the held object where the replay holds it (6x6, {b})."""
        twin = Twin({k: v for k, v in self.values.items()})
        free = twin.M.copy()
        obj = self._object()
        self._hold(obj, None)
        twin.set_payload(obj.payload())
        return free, twin.M.copy()

    def _hold(self, obj: GraspObject, env: Environment | None, y=None) -> None:
        """Hold the object at the grasp point, ``hang_m`` below it (the miss is not in the log), and
        with ``[pool.mass]``'s offset across the fingers (Environment.hold)."""
        g = self.gripper_b
        obj.offset_b = (g[0], g[1], g[2] + obj.spec.hang_m)
        obj.held = True
        if env is not None:
            env.hold(obj, y)
        elif (mass := self.scenario.pool.get("mass")) is not None:
            x, yb, z = obj.offset_b
            obj.offset_b = (x, yb + mass.payload_y_m, z)

    def restart_state(self, rec: Recording, i0: int) -> tuple[dict[str, float], np.ndarray]:
        """(eta by name, nu (6,)) at sample i0, from the sensors that report it (see the module docstring)."""
        t, s = rec.time_s, rec.sensed
        j = min(i0 + self.latency, len(t) - 1)
        window = slice(max(j - _AVERAGE, 0), j + _AVERAGE + 1)
        phi, theta = (float(np.nanmean(s[window, c])) for c in (1, 2))
        psi = float(np.angle(np.nanmean(np.exp(1j * s[window, 3]))))       # yaw: the mean on the circle
        pqr = np.nanmean(s[window, 4:7], axis=0) - self.gyro_bias
        a, b = np.searchsorted(t, (t[j] - _DEPTH_FIT_S - 1e-9, t[j] + _DEPTH_FIT_S + 1e-9))
        tau, depth = t[a:b] - t[j], s[a:b, 0]
        ok = np.isfinite(depth)
        if ok.sum() >= 3 and np.ptp(tau[ok]) > 0:
            slope, level = np.polyfit(tau[ok], depth[ok], 1)
        else:
            slope, level = 0.0, float(s[j, 0])
        R = np.array(body_to_ned_matrix(phi, theta, psi))                  # {b} -> {n}
        z = float(level) - float(R[2] @ np.array(self.sensor_b))
        nu_1 = R.T @ np.array([0.0, 0.0, float(slope)])                     # nu_1 = R_I^B eta_1' (4)
        start = self.scenario.start
        eta = {"x": start.x_m, "y": start.y_m, "z": z, "phi": phi, "theta": theta, "psi": psi}
        return eta, np.r_[nu_1, pqr]

    # ---------------------------------------------------------------- the replay
    def predict(self, rec: Recording) -> Prediction:
        """Every segment of ``rec``: the predicted signals on its samples."""
        n = len(rec)
        predicted = np.full((n, len(SIGNALS)), np.nan)
        segs = segments(rec, self.horizon_s)
        M_free, M_held = self._mass_matrices()
        steps = 0
        with Plant(self.fmu, self.fmu_parameters) as plant:
            for i0, i1 in segs:
                steps += self._segment(plant, rec, i0, i1, predicted, M_held if rec.held(rec.time_s[i0]) else M_free)
        return Prediction(rec, predicted, segs, steps)

    def _segment(self, plant: Plant, rec: Recording, i0: int, i1: int, out: np.ndarray, M: np.ndarray) -> int:
        """Predict the sensors of the states at samples (i0, i1) from the state at i0; the FMU steps taken.

        An FMU error (the state leaving the model's range, as a grossly wrong key can make it) holds
        the last prediction to the end of the segment: a large residual, not a crash of the fit."""
        t, L = rec.time_s[i0:i1 + 1].tolist(), self.latency
        rpm = rec.rpm[i0:i1].tolist()
        eta, nu = self.restart_state(rec, i0)
        plant.reset(eta)
        env = Environment(self.scenario, self.plant_values, self.esc)
        obj = self._object()
        y = plant.output_values()
        grasp, release = rec.held_s if rec.held_s is not None else (math.inf, math.inf)
        R = np.array(body_to_ned_matrix(eta["phi"], eta["theta"], eta["psi"]))
        impulse = M @ nu / (t[1] - t[0])                                   # tau over the first step ({b})
        kick = (R @ impulse[:3]).tolist(), impulse[3:].tolist()            # F in {n}, M in {b}
        acting = env.acting
        n = min(i1 + L, len(rec)) - L - i0                                 # states whose sensor sample is in the log
        rows = []
        set_rotors, step, outputs, set_disturbance = (plant.set_rotor_speeds, plant.do_step, plant.output_values,
                                                      plant.set_disturbance)
        try:
            for k in range(n - 1):
                tk, h = t[k], t[k + 1] - t[k]
                if not obj.held and grasp <= tk + 1e-9 < release:          # the grasp found in the log
                    self._hold(obj, env, y)
                    plant.set_payload(obj.payload())
                elif obj.held and tk + 1e-9 >= release:
                    obj.release()
                    env.release()
                    plant.set_payload(None)
                set_rotors(rpm[k])
                if k == 0:
                    F, Mb = env.step(tk, h, y) if acting else ((0.0,) * 3, (0.0,) * 3)
                    set_disturbance([a + b for a, b in zip(F, kick[0])], [a + b for a, b in zip(Mb, kick[1])])
                elif acting:
                    set_disturbance(*env.step(tk, h, y))
                elif k == 1:
                    set_disturbance((0.0,) * 3, (0.0,) * 3)
                step(h)
                y = outputs()
                rows.append([y[i] for i in _OUT])
        except PlantError:
            rows += [rows[-1] if rows else [math.nan] * len(_OUT)] * (n - 1 - len(rows))
        if rows:
            block = np.array(rows)
            block[:, 0] = np.maximum(block[:, 0], 0.0)                     # the port out of the water reads 0
            block[:, 4:7] += self.gyro_bias
            out[i0 + 1 + L:i0 + 1 + L + len(rows)] = block
        return len(rows)


def residual_rms(prediction: Prediction) -> dict[str, float]:
    """``residual_rms`` of replay.json: the RMS of predicted minus recorded, per signal."""
    return prediction.residual_rms()


def plant_values(scenario: Scenario) -> Mapping[str, float]:
    """The run's plant values (bench/udrobot.toml, then the scenario's [plant])."""
    return {**robot_params.load().values("plant"), **scenario.plant}
