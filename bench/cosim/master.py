"""The co-simulation master: lockstep on simulated time, FMU + restbus + pilot + controller.

One communication step of ``h`` seconds (10 ms by default), at t_k = k h:

1. faults switch on or off; the restbus nodes publish: pilot setpoint, the
   depth sensor and the AHRS sample of y(t_k), stamped t_k, then the status
   traffic of the other nodes;
2. while the controller computes its answer, the plant steps over
   [t_k, t_k+1]: the ESC models turn the commands they have into rotor speeds,
   the gripper moves, the object is caught or released, the FMU steps; the
   plant outputs y(t_k+1) are read and the pilot sets its references;
3. lockstep (:mod:`bench.cosim.lockstep`): wait (wall-clock timeout) for the
   controller's esc.RawCommand answering the sample; everything else it sent
   arrives before it;
4. one telemetry row (formatted after the next sample went out).

Step 2 before step 3 is exact for the thrust, which acts on a command only
``dead_time`` (20 ms) after it arrives; what acts at once on the answer to
y(t_k) (a gripper command) acts from t_k+1 (see :meth:`CoSimulation._steps_ahead`).
With a dead time shorter than the step, or in real-time mode, step 2
follows step 3.

Simulated time is k h (no accumulation).  The wall clock is read only for
timeouts, the progress bar, the run time (and how much of it the lockstep
waited; with the process's CPU time, for ``bench benchmark``), and to pace
``realtime`` runs.  A real-time run (``--realtime``, ``--real-esc``) is paced
on absolute deadlines and watched every step, after what arrived is handled
and before the plant steps (:mod:`bench.hil.watch`): a real ESC silent for
``[run].esc_timeout_s``, a controller that exited or sent no RawCommand for
``[run].lockstep_timeout_s`` end the run (exit 3).
"""
from __future__ import annotations

import errno
import time
import traceback
from pathlib import Path
from typing import Iterable, NamedTuple, Sequence

import numpy as np

from .. import __version__, errors
from .. import params as robot_params
from ..canbus import ids
from ..canbus.bus import BusSpec, open_bus
from ..canbus.log import SimTimeLogger
from ..devices.esc import EscModel
from ..fmu import INDEX, FmuError, Plant, PlantError, ensure_built
from ..hil.watch import Pacer, Watch, await_escs
from ..pilot import Pilot, View, make_pilot
from ..pilot.planar import planar_effectiveness
from ..pool import Environment
from ..pool.object import GraspObject
from ..scenario.bounds import Bound, BoundResult
from ..scenario.loader import Scenario
from .injector import FaultInjector
from .lockstep import Lockstep, RunAborted
from .port import BenchPort
from .process import ControllerProcess, ControllerProcessError
from .progress import Progress
from .recorder import RowBuilder, StepState, TelemetryRecorder
from .restbus import Restbus, build_nodes
from .startup import ask_node_info, await_controller
from .verdict import RunRecord

__all__ = ["CoSimulation", "RunAborted"]

#: Errors of the run directory's file system: the run aborts (exit 3) naming the path.
DISK_ERRNOS = frozenset((errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EIO))


I_X, I_Y, I_Z, I_PHI, I_THETA, I_PSI = (INDEX[n] for n in ("x", "y", "z", "phi", "theta", "psi"))
I_GX, I_GY, I_GZ = INDEX["gripper_x"], INDEX["gripper_y"], INDEX["gripper_z"]


class _Rig(NamedTuple):
    """The parts of one run that step together."""

    plant: Plant
    restbus: Restbus
    pilot: Pilot
    obj: GraspObject
    gripper_b: tuple[float, float, float]     # the gripper's position in {b} (m)
    pool: Environment                         # the [pool.*] models acting on the robot
    port: BenchPort                           # the bench's end of the bus
    telemetry: TelemetryRecorder
    faults: FaultInjector
    lockstep: Lockstep
    controller: ControllerProcess | None      # None: firmware already on the bus


class _Pace(NamedTuple):
    """How the loop keeps time: lockstep on simulated time, or paced and watched in real time."""

    ahead: bool                               # the plant steps while the controller answers
    pacer: Pacer | None                       # real time: absolute deadlines
    watch: Watch | None                       # real time: silent ESCs and controller


def viewer_command(spec: BusSpec) -> str:
    """A ``python -m can.viewer`` command line that attaches to the bus of ``spec``."""
    kwargs = " ".join(f"{k}={v}" for k, v in spec.options.items() if k != "fd")
    # the spec comes from BusSpec, which keeps udp_multicast at hop_limit=0
    fd = " --fd" if spec.options.get("fd", spec.interface == "udp_multicast") else ""
    return (f"python -m can.viewer -i {spec.interface} -c {spec.channel}{fd}"
            + (f" --bus-kwargs {kwargs}" if kwargs else ""))


class CoSimulation:
    """One run of one scenario; ``run()`` returns the :class:`RunRecord` and leaves every file on disk."""

    def __init__(self, scenario: Scenario, out_dir: Path, *, bus: BusSpec, controller_argv: Sequence[str] | None,
                 realtime: bool = False, real_esc: bool | Iterable[int] = False, progress: bool = True,
                 fmu: Path | None = None):
        self.s = scenario
        self.fmu = fmu                  # the plant FMU (None: build bench's own from fmus/)
        self.out = Path(out_dir)
        self.bus_spec = bus
        self.controller_argv = controller_argv
        #: esc_index of the real ESCs (``real_esc``: True for all four, or thruster numbers 1-4)
        self.real_esc = frozenset(range(len(ids.ESC_NODES)) if real_esc is True
                                  else (n - 1 for n in (real_esc or ())))
        self.realtime = realtime or bool(self.real_esc)
        self.progress = Progress(scenario.info.duration_s, enabled=progress)
        self.h = scenario.info.step_s
        self.t = 0.0
        self._waited = 0.0              # wall-clock s spent waiting for the controller
        self.record = RunRecord(scenario, self.out, scenario.info.seed, bus=str(bus))

    # ------------------------------------------------------------------ setup
    def _plant_parameters(self) -> dict[str, float]:
        return dict(self.s.plant)

    def _start(self) -> dict[str, float]:
        st = self.s.start
        return {"x": st.x_m, "y": st.y_m, "z": st.depth_m, "psi": st.yaw_rad}

    def _emulated(self) -> frozenset[ids.NodeId]:
        """The nodes the bench emulates: all of ``ids.BENCH_NODES`` but the real ones."""
        real = frozenset(ids.ESC_NODES[i] for i in self.real_esc)
        return frozenset(ids.BENCH_NODES) - real

    def run(self) -> RunRecord:
        rec = self.record
        wall0 = time.perf_counter()
        robot = robot_params.load()
        plant_values = {**robot.values("plant"), **self.s.plant}
        pool = Environment(self.s, plant_values, robot.values("esc"))     # its own generators, not rng
        pool_values = pool.plant_parameters(plant_values)                  # what [pool.mass] changes
        rng = np.random.default_rng(self.s.info.seed)
        (self.out / "bus.txt").write_text(f"{self.bus_spec}\n# listen: {viewer_command(self.bus_spec)}\n")
        self.progress.note(f"bus {self.bus_spec}  listen: {viewer_command(self.bus_spec)}")
        if self.fmu is None:
            self.progress.note("building the FMU (or checking the cached one)")
        fmu_path = Path(self.fmu) if self.fmu is not None else ensure_built()
        rec.versions = {"bench": __version__, "fmu": "unknown", "controller": "unknown"}
        logger = SimTimeLogger(self.out / "bus.log", clock=None)      # the port stamps frames with self.t
        controller = None
        try:
            with open_bus(self.bus_spec) as bus, \
                    Plant(fmu_path, {**self._plant_parameters(), **pool_values},
                          self._start()) as plant, \
                    TelemetryRecorder(self.out / "telemetry.csv") as telemetry:
                md = plant.model_description
                rec.versions["fmu"] = f"{md.modelName} {md.version or ''} ({md.guid})".replace("  ", " ")
                nodes = build_nodes(self.s, robot, rng, self._emulated())
                port = BenchPort(bus, [*(n.node_id for n in nodes), ids.NodeId.BENCH], clock=lambda: self.t,
                                 listeners=[logger])
                restbus = Restbus(nodes, port, plant_values)
                pool.attach(restbus.rotors)
                lockstep = Lockstep(self.s.run.sensor_timeout_s, self.s.run.lockstep_timeout_s)
                lockstep.attach(port, rec.events)
                faults = FaultInjector(self.s.faults, port, restbus, rng, events=rec.events, counters=rec.counters)
                obj = GraspObject(self.s.object, plant_values["floor_depth"], plant_values["rho"], plant_values["g"])
                gripper_b = (plant_values["gripper_x"], plant_values["gripper_y"], plant_values["gripper_z"])
                pilot = make_pilot(self.s, gripper_b[2], planar_effectiveness({**plant_values, **pool_values}, obj),
                                   restbus.gripper.actuation_time_s)
                if self.controller_argv is not None:
                    self.progress.note("starting the controller, waiting for its NodeStatus")
                    controller = ControllerProcess(self.controller_argv, str(self.bus_spec),
                                                   self.out / "controller.log",
                                                   log_max_bytes=self.s.run.controller_log_max_bytes)
                    controller.start()
                    faults.controller = controller
                try:
                    handshake = lockstep.unowed(restbus.handle)
                    await_escs(port, handshake, restbus.real_escs, self.s.run.startup_timeout_s)
                    await_controller(port, handshake, controller, self.s.run.startup_timeout_s)
                    rec.versions["controller"] = ask_node_info(port, handshake) or "unknown"
                    self._loop(_Rig(plant, restbus, pilot, obj, gripper_b, pool, port, telemetry, faults, lockstep,
                                    controller))
                finally:
                    if pool.counters():
                        rec.counters["pool"] = pool.counters()
                    port.flush_log()                # the last frames of the run, into the CAN log
                    rec.counters["socket"] = port.socket_counters()
                    rec.counters["node_id_conflicts"] = {str(n): c for n, c in sorted(lockstep.conflicts.items())}
                    rec.counters["answers_ahead_of_echo"] = lockstep.ahead_of_echo
        except PlantError as exc:       # before the other RunAborted kinds: the FMU's message gets its prefix
            rec.error = f"FMU error: {exc}"
        except errors.RunAborted as exc:
            rec.error = str(exc)
        except KeyboardInterrupt as exc:
            rec.error = f"interrupted ({exc})" if str(exc) else "interrupted"
        except (FmuError, ControllerProcessError):
            raise                       # bad input (exit status 2), not a run that went wrong
        except Exception as exc:        # a bug of the bench must still leave a verdict and the logs
            if isinstance(exc, OSError) and exc.errno in DISK_ERRNOS:      # a full disk: exit 3 naming the path
                rec.error = f"cannot write {exc.filename or self.out}: {exc.strerror} (the run directory)"
            else:
                (self.out / "bench-error.txt").write_text(traceback.format_exc())
                rec.error = f"internal error of the bench: {type(exc).__name__}: {exc} (see bench-error.txt)"
        finally:
            if controller is not None:
                code = controller.stop()
                rec.counters["controller_exit_code"] = code
            logger.stop()
            self.progress.close()
            rec.wall_time_s = time.perf_counter() - wall0
            rec.sim_time_s = rec.sim_time_s or self.t       # an aborted run: as far as it got
        return rec

    # ------------------------------------------------------------------ the loop
    def _loop(self, rig: _Rig) -> None:
        rec, h = self.record, self.h
        restbus, pilot = rig.restbus, rig.pilot
        steps = int(round(self.s.info.duration_s / h))
        pace = _Pace(self._steps_ahead(restbus), Pacer(h) if self.realtime else None,
                     Watch(restbus.real_escs, self.s.run.esc_timeout_s, rig.controller, self.s.run.lockstep_timeout_s,
                           rec.events) if self.realtime else None)
        rec.counters["plant_steps_while_controller_answers"] = int(pace.ahead)
        loop0, cpu0 = time.perf_counter(), time.process_time()
        y, sp = self._look(rig, 0.0)
        try:
            steps = self._steps(rig, pace, steps, y, sp)
        finally:
            if pace.pacer is not None:
                rec.realtime = pace.pacer.summary()
            if restbus.real_escs:
                rec.bounds.append(_esc_health_bound(pace.watch.esc_health))
        self.t = steps * h
        rec.counters["loop_wall_s"] = round(time.perf_counter() - loop0, 3)
        rec.counters["loop_cpu_s"] = round(time.process_time() - cpu0, 3)     # the bench process's CPU time
        rec.counters["lockstep_wait_wall_s"] = round(self._waited, 3)
        rec.sim_time_s = self.t
        rec.grasp_tries = pilot.tries_at_capture
        rec.counters.update(restbus.counters())

    def _steps(self, rig: _Rig, pace: _Pace, steps: int, y, sp) -> int:
        """The steps of the loop (see the module docstring) from y(0) and the pilot's setpoint ``sp``;
        real time: paced and watched each step.  Returns the number of steps taken: ``steps``, or fewer
        when the procedure is over (``[scenario].end_when_done_s`` after the pilot has finished)."""
        h, restbus, pilot, obj, pool = self.h, rig.restbus, rig.pilot, rig.obj, rig.pool
        port, telemetry, faults, lockstep = rig.port, rig.telemetry, rig.faults, rig.lockstep
        controller = rig.controller
        ahead, pacer, watch = pace
        end_when_done = self.s.info.end_when_done_s
        row = RowBuilder().build
        for k in range(steps):
            self.t = t = k * h
            if pacer is not None:
                pacer.wait(t)
            faults.apply(t)
            restbus.publish(t, y, sp)
            telemetry.catch_up()                     # while the controller computes its answer
            stage, try_number = pilot.stage, pilot.try_number
            last = k + 1 == steps
            if ahead:                                # the plant over [t_k, t_k+1] while the controller answers y(t_k)
                following = self._advance(rig, t, y, last)
            sampled = lockstep.owed()                # RawCommands the controller owes (its contract)
            if sampled and not self.realtime:
                wait0 = time.perf_counter()
                for _ in range(sampled):
                    lockstep.await_answer(port, restbus.handle, controller, t)
                self._waited += time.perf_counter() - wait0
            else:
                self._drain(port, restbus.handle if self.realtime else lockstep.unowed(restbus.handle), t, watch)
            if watch is not None:
                watch.check(t)                       # before the plant steps on what the ESCs last said
            if not ahead:
                following = self._advance(rig, t, y, last)
            telemetry.write(row(StepState(t, stage, try_number, sp, y, restbus, obj, pool)))
            self.progress.update(t, stage, try_number)
            if end_when_done is not None:           # the pilot is asked only when the scenario ends on it
                done = pilot.finished_at_s
                if done is not None and t >= done + end_when_done - 1e-9:
                    return k + 1
            if following is not None:
                y, sp = following
        return steps

    def _steps_ahead(self, restbus) -> bool:
        """True when the plant can step over [t_k, t_k+1] while the controller works on y(t_k).

        The thrust cannot answer a RawCommand within a step: the ESCs act on it
        ``dead_time`` s after it arrives (20 ms, two steps of 10 ms), so rotor
        speeds over [t_k, t_k+1] follow from commands the bench already has.  What
        the answer could change at once acts from t_k+1 instead (a Jacobi step,
        one step of latency): a gripper command, and the reset of the ESC's
        command timeout.  With a dead time shorter than the step, in real-time
        mode (nothing is waited for) or with real ESCs, the plant steps after the
        answer (Gauss-Seidel).
        """
        if self.realtime or self.real_esc:
            return False
        return all(isinstance(esc, EscModel) and esc.params["dead_time"] >= self.h - 1e-9 for esc in restbus.rotors)

    def _advance(self, rig: _Rig, t: float, y, last: bool):
        """The plant over [t, t + h]; then y(t + h) and the pilot's setpoint (None after the last step)."""
        self._physics(rig, t, y)
        return None if last else self._look(rig, t + self.h)

    def _look(self, rig: _Rig, t: float):
        """The plant outputs y(t) and what the pilot, seeing them, sets at ``t``."""
        y = rig.plant.output_values()
        view = View(t, y[I_X], y[I_Y], y[I_Z], y[I_PSI], y[I_PHI], y[I_THETA], y[I_GX], y[I_GY],
                    rig.restbus.gripper.position, rig.obj.held)
        return y, rig.pilot.update(view)

    def _physics(self, rig: _Rig, t: float, y) -> None:
        """Supply, ESCs, gripper, grasp or release and the object over [t, t + h]; the pool's forces from
        y(t) (bench.pool); then the FMU steps."""
        plant, restbus, obj, h, pool = rig.plant, rig.restbus, rig.obj, self.h, rig.pool
        eta_2 = (y[I_PHI], y[I_THETA], y[I_PSI])
        pool.supply(t, h)
        plant.set_rotor_speeds(restbus.step(t, h))
        gripper = restbus.gripper
        held_before = obj.held
        if gripper.closed and not obj.held:
            if obj.try_capture((y[I_GX], y[I_GY], y[I_GZ]), rig.gripper_b, eta_2):
                self.record.events.append({"time_s": t, "kind": "grasp", "detail": f"try {rig.pilot.try_number}"})
                gripper.held_weight_N = obj.net_weight_N
                pool.hold(obj, y)
        elif obj.held and gripper.open_enough:
            obj.release()
            pool.release()
            gripper.held_weight_N = 0.0
            self.record.events.append({"time_s": t, "kind": "release", "detail": f"at x={y[I_X]:.2f} y={y[I_Y]:.2f}"})
        if obj.held != held_before:
            plant.set_payload(obj.payload())
        obj.update(h, (y[I_X], y[I_Y], y[I_Z]), eta_2)
        if pool.acting:
            plant.set_disturbance(*pool.step(t, h, y))
        plant.do_step(h)

    def _drain(self, port, deliver, t: float, watch: Watch | None) -> None:
        while (transfer := port.receive(0.0)) is not None:
            deliver(transfer, t)
            if watch is not None:
                watch.saw(transfer)


def _esc_health_bound(worst: int) -> BoundResult:
    """The built-in bound of a real-ESC run: no real ESC reported NodeStatus health ERROR or CRITICAL."""
    bound = Bound(name="esc_health", metric="esc_health_worst", unit="1", max=1.0,
                  doc="built-in (--real-esc): the worst NodeStatus health of the real ESCs, 0 OK 1 WARNING "
                      "2 ERROR 3 CRITICAL")
    return BoundResult(bound, float(worst), bound.check(float(worst)))
