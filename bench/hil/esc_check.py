"""``bench esc-check``: sweep each real ESC through a small command profile, in real time, before a HIL run.

As the controller node (``ids.NodeId.CONTROLLER``: no controller may be on the bus), the
check sends esc.RawCommand at 100 Hz, one ESC at a time (the others are sent 0), along
:data:`PROFILE`: a rest, a slow ramp from 0 to 0.12 of full scale (where the rotor starts:
the dead band), a step to 0.3 (the lag: time to 63 % of the step, dead time included),
then 0.5, -0.3 and 0.  It reads the ESC's esc.Status (it must be node 20 + thruster,
esc_index = thruster - 1, as in a run: :class:`bench.devices.esc.RealEsc` checks it) and
prints commanded vs reported rpm against the T200 curve of bench/udrobot.toml (``[esc]``),
with the dead band and lag it measured.  It moves real propellers: without ``confirm`` it
prints the profile and spins nothing.
"""
from __future__ import annotations

import math
import time
from typing import NamedTuple, Sequence, TextIO

import numpy as np

from .. import params as robot_params
from .. import t200
from ..canbus import codec, ids
from ..canbus.bus import BusSpec, carries_fd, open_bus
from ..devices.esc import EscFault, RealEsc

RATE_HZ = 100.0
SPIN_RPM = 50.0               # a rotor reported faster than this turns


class Segment(NamedTuple):
    start: float              # command at the start (share of full scale, -1..1)
    end: float                # command at the end (a ramp when it differs)
    duration_s: float
    steady: bool              # its last third is a steady level to compare with the curve


PROFILE: tuple[Segment, ...] = (
    Segment(0.0, 0.0, 0.5, False),
    Segment(0.0, 0.12, 3.0, False),          # the dead band
    Segment(0.3, 0.3, 1.5, True),            # the lag: the step 0.12 -> 0.3
    Segment(0.5, 0.5, 1.2, True),
    Segment(-0.3, -0.3, 1.5, True),
    Segment(0.0, 0.0, 0.8, True),
)


def command_at(t: float, profile: Sequence[Segment] = PROFILE) -> tuple[float, int]:
    """The command (share of full scale) at ``t`` s into the profile and the segment's number (-1: after it)."""
    for number, seg in enumerate(profile):
        if t < seg.duration_s:
            return seg.start + (seg.end - seg.start) * t / seg.duration_s, number
        t -= seg.duration_s
    return 0.0, -1


class Sweep(NamedTuple):
    """One ESC's answer to the profile: (wall s, command sent) and (wall s, rpm reported)."""

    index: int
    sent: np.ndarray          # shape (n, 2)
    reported: np.ndarray      # shape (m, 2)


def sweep(bus, index: int, profile: Sequence[Segment] = PROFILE) -> Sweep:
    """Run the profile on ESC ``index`` (real time, absolute 10 ms deadlines); what it reported."""
    esc, fd, reassembler = RealEsc(index), carries_fd(bus), codec.Reassembler(warn=False)
    sent, reported = [], []
    total = sum(seg.duration_s for seg in profile)
    t0 = time.monotonic()
    for k in range(int(round(total * RATE_HZ)) + 1):
        t = k / RATE_HZ
        unity = command_at(t, profile)[0]
        cmd = [0, 0, 0, 0]
        cmd[index] = int(t200.raw_from_unity(unity))
        for frame in codec.encode(codec.message(ids.DataTypeId.ESC_RAW_COMMAND, cmd=cmd),
                                  source_node_id=ids.NodeId.CONTROLLER, transfer_id=k & 0x1F,
                                  priority=ids.PRIORITY_HIGH, fd=fd):
            bus.send(frame)
        sent.append((t, unity))
        deadline = t0 + (k + 1) / RATE_HZ
        while (remaining := deadline - time.monotonic()) > 0:
            msg = bus.recv(remaining)
            transfer = reassembler.feed(msg) if msg is not None else None
            if transfer is not None and transfer.data_type_id in esc.accepts and esc.handle(transfer, 0.0) \
                    and transfer.data_type_id == ids.DataTypeId.ESC_STATUS:
                reported.append((time.monotonic() - t0, esc.rpm))
    if not reported:
        raise EscFault(f"{esc.name} sent no esc.Status during the check")
    return Sweep(index, np.asarray(sent), np.asarray(reported))


class Findings(NamedTuple):
    levels: list[tuple[float, float, float]]      # (command, T200 rpm, reported rpm)
    dead_band: float                                # share of full scale (nan: never turned)
    lag_s: float                                    # to 63 % of the 0.12 -> 0.3 step (nan: not reached)


def analyse(result: Sweep, curve: t200.Curve, profile: Sequence[Segment] = PROFILE) -> Findings:
    t, rpm = result.reported[:, 0], result.reported[:, 1]
    starts = np.cumsum([0.0, *(seg.duration_s for seg in profile)])
    levels = []
    for seg, begin, end in zip(profile, starts, starts[1:]):
        if seg.steady:
            window = (t >= end - seg.duration_s / 3) & (t < end)
            levels.append((seg.end, curve.rpm(seg.end), float(np.mean(rpm[window])) if window.any() else math.nan))
    lag = _lag(t, rpm, starts[2], profile[1].end, profile[2].end, curve)
    ramp = (t >= starts[1]) & (t < starts[2])
    turning = np.flatnonzero(ramp & (np.abs(rpm) > SPIN_RPM))
    dead_band = math.nan
    if turning.size:
        at = t[turning[0]] - (lag if math.isfinite(lag) else 0.0)          # the command that started it
        ramp_seg = profile[1]
        reached = ramp_seg.start + (ramp_seg.end - ramp_seg.start) * (at - starts[1]) / ramp_seg.duration_s
        dead_band = reached - SPIN_RPM / curve.n_max          # SPIN_RPM is already past the dead band's edge
    return Findings(levels, dead_band, lag)


def _lag(t, rpm, step_s: float, before: float, after: float, curve: t200.Curve) -> float:
    settled = (t >= step_s - 0.2) & (t < step_s)
    final = (t >= step_s + 1.0) & (t < step_s + 1.5)
    if not settled.any() or not final.any():
        return math.nan
    low, high = float(np.mean(rpm[settled])), float(np.mean(rpm[final]))
    crossed = np.flatnonzero((t >= step_s) & (rpm >= low + 0.63 * (high - low)))
    return float(t[crossed[0]] - step_s) if crossed.size and high - low > SPIN_RPM else math.nan


def print_findings(result: Sweep, found: Findings, esc: dict, stream: TextIO) -> None:
    print(f"{RealEsc(result.index).name}: {len(result.reported)} esc.Status in "
          f"{result.sent[-1, 0]:.1f} s", file=stream)
    print(f"  {'command':>8s}  {'T200 rpm':>9s}  {'reported':>9s}  {'difference':>11s}", file=stream)
    for command, expected, got in found.levels:
        diff = got - expected
        share = f"{100 * diff / expected:+.1f} %" if abs(expected) > 1 else ""
        print(f"  {command:+8.2f}  {expected:9.0f}  {got:9.0f}  {diff:+7.0f} {share}", file=stream)
    print(f"  dead band: {found.dead_band:.3f} of full scale (T200 curve: {esc['deadband']:.4f}); "
          f"lag to 63 %: {found.lag_s:.3f} s (model: dead time + tau = {esc['dead_time'] + esc['tau']:.3f} s)",
          file=stream)


def describe_profile(stream: TextIO) -> None:
    for seg in PROFILE:
        what = f"{seg.start:+.2f}" if seg.start == seg.end else f"{seg.start:+.2f} -> {seg.end:+.2f}"
        print(f"  {what:>14s} of full scale for {seg.duration_s:g} s", file=stream)


def run_check(spec: BusSpec, thrusters: Sequence[int], *, confirm: bool, stream: TextIO) -> int:
    """The check of ``thrusters`` (1-4); 0 when every ESC answered (the figures are for a person to judge)."""
    print(f"esc-check on {spec}: thrusters {', '.join(map(str, thrusters))}, one at a time, "
          f"esc.RawCommand at {RATE_HZ:g} Hz from node {int(ids.NodeId.CONTROLLER)}:", file=stream)
    describe_profile(stream)
    if not confirm:
        return -1
    esc = robot_params.load().values("esc")
    curve = t200.Curve(esc)
    with open_bus(spec) as bus:
        for thruster in thrusters:
            result = sweep(bus, thruster - 1)
            print_findings(result, analyse(result, curve), esc, stream)
    return 0
