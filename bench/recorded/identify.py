"""Fit scenario keys to recorded runs: the replay's residuals, least squares, honest intervals.

The residuals are those of :mod:`bench.recorded.replay` (predicted minus recorded, every signal,
yaw as its chord on the unit circle, on every second sample), each signal divided by its RMS at the
start of the fit (so each counts about as much at the start, whatever its unit), from every log
given (stacked: logs of different procedures fit together).  :func:`scipy.optimize.least_squares`
(trust region, bounded by the keys' rules) minimises them with the ``soft_l1`` loss: the pool's
random disturbances that the replay cannot know (the tether's twist, the current, the waves) give long excursions that a
quadratic loss would follow.  Each key moves in units of its scale (:mod:`bench.recorded.keys`);
the Jacobian is by forward differences of 0.1 % of the scale, its columns evaluated in parallel
on the sweep's engines (:mod:`bench.sweep.engines`: a local process pool, or Dask).

**Intervals.** The residuals are not white: an unknown disturbance lasts tens of seconds, so
neighbouring residuals share it.  The covariance is the M-estimator's sandwich with the scores
summed over blocks of consecutive samples (cluster-robust, Liang and Zeger 1986), A^-1 B A^-1 with
A = J^T W'' J the loss's Hessian, B = sum over blocks of (J_g^T W_g r_g)(...)^T its gradient's blocks
(W, W'' the loss's weights, :func:`_weights`), times G / (G - 1);
the blocks are a horizon, 2, 4, ... horizons long while there are at least :data:`MIN_BLOCKS`, and
each key takes the largest variance over those lengths (the variance grows with the block until
the blocks outlast the disturbances' correlation, which the log does not tell: the shipped pool's
tether twist lasts 30 s, so a two-minute log has only a few blocks that outlast it, and the
t quantile of so few degrees of freedom widens the interval for it).  The 95 %
interval is the estimate +- t(0.975, G - 1) standard errors.  Their coverage is checked on logs
with known values (tests/recorded/test_identify.py).

**Unidentifiable keys.** A key whose change does not change the residuals (no excitation in the
log, or a part of the pool the replay leaves out) or whose estimate is confounded with another
one's (correlation above :data:`MAX_CORRELATION`) is reported ``identifiable: false`` with the
reason, and the other keys are fitted again without it (it stays at its scenario value).
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from scipy import optimize, stats

from ..scenario.loader import from_document
from ..scenario.overrides import apply as apply_overrides
from .keys import FitKey
from .recording import SIGNALS, Recording
from .replay import Replay

STRIDE = 2                 # every second sample (the depth sensor's 50 Hz on the AHRS's 100 Hz)
FD_STEP = 1e-3             # forward-difference step, in units of a key's scale (the replay is deterministic)
MIN_BLOCKS = 4             # the longest blocks: a few (the t quantile of G - 1 pays for so few)
MAX_CORRELATION = 0.98
LOSS, F_SCALE = "soft_l1", 1.0


@dataclass(frozen=True)
class Problem:
    """What a worker needs to evaluate the residuals at some values of the keys (picklable)."""

    recordings: tuple[Recording, ...]
    scenario_doc: Mapping[str, Any]     # the scenario document, with --set-file and --set applied
    scenario_path: str
    keys: tuple[str, ...]
    horizon_s: float
    fmu: str


@dataclass
class Evaluation:
    """The raw residuals (predicted minus recorded) of each log at one set of values, strided."""

    residuals: list[np.ndarray]         # per log (m, 9): SIGNALS (yaw wrapped), then yaw's chord (cos, sin)
    steps: int


def evaluate(problem: Problem, values: Sequence[float]) -> Evaluation:
    """Replay every log of ``problem`` with the keys at ``values`` (a worker's task)."""
    doc = apply_overrides(problem.scenario_doc, dict(zip(problem.keys, map(float, values))), problem.scenario_path)
    scenario = from_document(doc, problem.scenario_path)
    replay = Replay(scenario, problem.horizon_s, problem.fmu)
    out, steps = [], 0
    yaw = SIGNALS.index("yaw_rad")
    for rec in problem.recordings:
        prediction = replay.predict(rec)
        psi, psi_rec = prediction.predicted[::STRIDE, yaw], rec.sensed[::STRIDE, yaw]
        chord = np.column_stack([np.cos(psi) - np.cos(psi_rec), np.sin(psi) - np.sin(psi_rec)])
        out.append(np.column_stack([prediction.residuals()[::STRIDE], chord]))
        steps += prediction.steps
    return Evaluation(out, steps)


#: The columns of Evaluation.residuals the fit uses: yaw by its chord on the unit circle (smooth where the
#: wrapped difference jumps by 2 pi, as it does when an unknown twist turns the prediction half a turn away).
FIT_COLUMNS = [i for i, name in enumerate(SIGNALS) if name != "yaw_rad"] + [len(SIGNALS), len(SIGNALS) + 1]


def _rms(residuals: Sequence[np.ndarray]) -> dict[str, float]:
    stacked = np.vstack(residuals)[:, :len(SIGNALS)]
    return {name: float(np.sqrt(np.nanmean(stacked[:, i] ** 2))) for i, name in enumerate(SIGNALS)}


class _Objective:
    """x (the keys in units of their scale, from their initial values) -> the normalised residual vector;
    the Jacobian's columns on the engine."""

    def __init__(self, problem: Problem, keys: Sequence[FitKey], engine, progress: Callable[[str], None]):
        self.problem, self.keys, self.engine, self.progress = problem, list(keys), engine, progress
        self.initial = np.array([k.initial for k in keys])
        self.scale = np.array([k.scale for k in keys])
        self.lower = np.array([(k.lower - k.initial) / k.scale for k in keys])
        self.upper = np.array([(k.upper - k.initial) / k.scale for k in keys])
        self.evaluations = self.steps = 0
        self.t0 = time.perf_counter()
        self._cache: dict[bytes, Evaluation] = {}
        base = self._local(np.zeros(len(keys)))
        self.before = _rms(base.residuals)
        fitted = [r[:, FIT_COLUMNS] for r in base.residuals]
        self.masks = [np.isfinite(r) for r in fitted]
        # each signal of each log divided by its RMS at the start (a floor keeps a perfect signal finite)
        self.norm = [np.maximum(np.sqrt(np.nanmean(r ** 2, axis=0)), 1e-9) for r in fitted]
        times = [rec.time_s[::STRIDE] for rec in problem.recordings]
        self.times = np.concatenate([np.broadcast_to(t[:, None], m.shape)[m] for t, m in zip(times, self.masks)])
        self.log_of = np.concatenate([np.full(m.sum(), i) for i, m in enumerate(self.masks)])
        self.jacobians: dict[bytes, np.ndarray] = {}

    def values(self, x: np.ndarray) -> np.ndarray:
        return self.initial + self.scale * x

    def _local(self, x: np.ndarray) -> Evaluation:
        key = x.tobytes()
        if key not in self._cache:
            self._cache[key] = self._count(evaluate(self.problem, self.values(x)))
        return self._cache[key]

    def _count(self, e: Evaluation) -> Evaluation:
        self.evaluations += 1
        self.steps += e.steps
        return e

    def vector(self, e: Evaluation) -> np.ndarray:
        parts = [np.nan_to_num((r[:, FIT_COLUMNS] / n)[m], nan=0.0)
                 for r, n, m in zip(e.residuals, self.norm, self.masks)]
        return np.concatenate(parts)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        new = np.asarray(x, float).tobytes() not in self._cache
        v = self.vector(self._local(np.asarray(x, float)))
        if new:
            self.progress(f"identify: evaluation {self.evaluations:3d}  {self._where(x)}  "
                          f"cost {0.5 * np.sum(v ** 2):.6g}  ({time.perf_counter() - self.t0:.0f} s)")
        return v

    def _where(self, x) -> str:
        return "  ".join(f"{k.key}={v:.6g}" for k, v in zip(self.keys, self.values(np.asarray(x, float))))

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, float)
        key = x.tobytes()
        if key in self.jacobians:
            return self.jacobians[key]
        f0 = self.vector(self._local(x))
        steps = [FD_STEP if x[j] + FD_STEP <= self.upper[j] else -FD_STEP for j in range(len(x))]
        points = [x + np.eye(len(x))[j] * steps[j] for j in range(len(x))]
        futures = [self.engine.call(evaluate, self.problem, self.values(p)) for p in points]
        columns = [(self.vector(self._count(f.result())) - f0) / s for f, s in zip(futures, steps)]
        J = np.column_stack(columns)
        self.jacobians[key] = J
        self.progress(f"identify: Jacobian at {self._where(x)}  ({self.evaluations} evaluations, "
                      f"{time.perf_counter() - self.t0:.0f} s)")
        return J

    def blocks(self, length_s: float) -> np.ndarray:
        """The block number of each residual: blocks of ``length_s`` of one log."""
        return self.log_of * 10**6 + np.floor(self.times / length_s).astype(int)


def _weights(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """soft_l1, rho(z) = 2 (sqrt(1 + z) - 1) of z = (r / f)^2: (rho'(z), the weight of a residual in the
    gradient; rho'(z) + 2 z rho''(z) = (1 + z)^-3/2, its weight in the Hessian, r'' neglected)."""
    z = (r / F_SCALE) ** 2
    return 1.0 / np.sqrt(1.0 + z), (1.0 + z) ** -1.5


def covariance(J: np.ndarray, r: np.ndarray, blocks: np.ndarray) -> tuple[np.ndarray, int]:
    """(the cluster-robust sandwich covariance of x, the number of blocks G) (see the module docstring)."""
    w, w_hessian = _weights(r)
    A = (J * w_hessian[:, None]).T @ J
    scores = J * (w * r)[:, None]
    _, inverse = np.unique(blocks, return_inverse=True)
    G = int(inverse.max()) + 1
    sums = np.zeros((G, J.shape[1]))
    np.add.at(sums, inverse, scores)
    A_inv = np.linalg.pinv(A)
    return G / max(G - 1, 1) * A_inv @ (sums.T @ sums) @ A_inv, G


def intervals(objective: _Objective, J: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[dict]]:
    """(standard errors of x, t quantile, the block lengths tried) over the block lengths of the docstring."""
    horizon = objective.problem.horizon_s
    tried, best_var, best_t = [], np.zeros(J.shape[1]), np.full(J.shape[1], stats.t.ppf(0.975, MIN_BLOCKS - 1))
    length = horizon
    while True:
        cov, G = covariance(J, r, objective.blocks(length))
        if G < MIN_BLOCKS and tried:
            break
        var = np.diag(cov)
        tried.append({"block_s": length, "blocks": G, "se": np.sqrt(var).tolist()})
        worse = var > best_var
        best_var[worse], best_t[worse] = var[worse], stats.t.ppf(0.975, max(G - 1, 1))
        length *= 2
        if G < MIN_BLOCKS:
            break
    return np.sqrt(best_var), best_t, tried


def _confounded(J: np.ndarray, r: np.ndarray, keys: Sequence[FitKey]) -> dict[str, str]:
    """Keys whose estimates are correlated beyond MAX_CORRELATION with another's, with the reason."""
    cov = np.linalg.pinv((J * _weights(r)[1][:, None]).T @ J)
    sd = np.sqrt(np.maximum(np.diag(cov), 1e-300))
    corr = cov / np.outer(sd, sd)
    out = {}
    for i in range(len(keys)):
        for j in range(len(keys)):
            if i != j and abs(corr[i, j]) > MAX_CORRELATION:
                out[keys[i].key] = (f"confounded with {keys[j].key} (correlation {corr[i, j]:+.3f} of the estimates): "
                                    "the log cannot tell them apart")
    return out


def _fit(objective: _Objective, max_evaluations: int):
    return optimize.least_squares(objective, np.zeros(len(objective.keys)), jac=objective.jacobian,
                                  bounds=(objective.lower, objective.upper), loss=LOSS, f_scale=F_SCALE,
                                  x_scale=1.0, max_nfev=max_evaluations, xtol=1e-3, ftol=1e-5, gtol=1e-8)


def identify(problem: Problem, keys: Sequence[FitKey], engine, *, max_evaluations: int = 40,
             progress: Callable[[str], None] | None = None) -> dict:
    """Fit ``keys`` to the logs of ``problem``; the identify.json document (see the module docstring)."""
    say = progress or (lambda line: print(line, file=sys.stderr, flush=True))
    t0 = time.perf_counter()
    unidentifiable: dict[str, str] = {}
    fitted = list(keys)
    objective = result = None
    evaluations = steps = 0
    before = None
    while fitted:
        sub = Problem(problem.recordings, problem.scenario_doc, problem.scenario_path, tuple(k.key for k in fitted),
                      problem.horizon_s, problem.fmu)
        objective = _Objective(sub, fitted, engine, say)
        before = before or objective.before
        J0 = objective.jacobian(np.zeros(len(fitted)))
        dead = [k for k, col in zip(fitted, J0.T) if not np.any(np.abs(col) > 1e-9)]
        for k in dead:
            unidentifiable[k.key] = ("the residuals do not change with it: the log does not excite it, or it acts "
                                     "through a part the replay leaves out (bench.recorded.replay.LEFT_OUT)")
        confounded = {} if dead else _confounded(J0, objective(np.zeros(len(fitted))), fitted)
        unidentifiable.update(confounded)
        if dead or confounded:
            evaluations, steps = evaluations + objective.evaluations, steps + objective.steps
            fitted = [k for k in fitted if k not in dead and k.key not in confounded]
            continue
        result = _fit(objective, max_evaluations)
        J = objective.jacobian(result.x)
        r = objective(result.x)
        confounded = _confounded(J, r, fitted)
        if confounded:
            unidentifiable.update(confounded)
            evaluations, steps = evaluations + objective.evaluations, steps + objective.steps
            fitted = [k for k in fitted if k.key not in confounded]
            result = None
            continue
        break
    parameters: dict[str, dict] = {}
    tried: list[dict] = []
    after = before
    if result is not None:
        se, tq, tried = intervals(objective, J, r)
        values = objective.values(result.x)
        for k, value, s, t in zip(fitted, values, se * objective.scale, tq):
            parameters[k.key] = {"value": float(value), "initial": k.initial, "ci95": [float(value - t * s),
                                 float(value + t * s)], "se": float(s), "unit": k.unit, "identifiable": True}
        after = _rms(objective._local(result.x).residuals)
        evaluations, steps = evaluations + objective.evaluations, steps + objective.steps
    for k in keys:
        if k.key in unidentifiable:
            parameters[k.key] = {"initial": k.initial, "unit": k.unit, "identifiable": False,
                                 "reason": unidentifiable[k.key]}
    wall = time.perf_counter() - t0
    return {
        "parameters": {k.key: parameters[k.key] for k in keys},
        "residual_rms_before": before, "residual_rms_after": after,
        "logs": [rec.source for rec in problem.recordings], "horizon_s": problem.horizon_s,
        "signals": list(SIGNALS), "loss": LOSS,
        "optimizer": {"status": int(result.status) if result is not None else None,
                      "message": result.message if result is not None else "no key left to fit",
                      "evaluations": evaluations, "fmu_steps": steps, "wall_time_s": round(wall, 2)},
        "intervals": {"method": "cluster-robust sandwich over blocks of consecutive samples, the largest variance "
                                "over the block lengths", "blocks": tried},
    }


def identified_toml(document: Mapping[str, Any]) -> str:
    """identified.toml: the fitted keys as scenario tables (the unidentifiable ones as comments)."""
    tables: dict[str, list[str]] = {}
    lines = [f"# bench identify: {', '.join(document['logs'])}"]
    for key, p in document["parameters"].items():
        table, _, name = key.rpartition(".")
        if p["identifiable"]:
            lo, hi = p["ci95"]
            tables.setdefault(table, []).append(f"{name} = {p['value']!r}    # {p['unit']}, 95 % interval "
                                                f"[{lo:.6g}, {hi:.6g}], was {p['initial']:.6g}")
        else:
            lines.append(f"# {key} (left at {p['initial']:.6g}): not identifiable from the log: {p['reason']}")
    for table, rows in tables.items():
        lines += ["", f"[{table}]", *rows]
    return "\n".join(lines) + "\n"

