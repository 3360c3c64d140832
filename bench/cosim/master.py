"""The co-simulation master: lockstep on simulated time, FMU + restbus + pilot + controller.

One communication step of ``h`` seconds (10 ms by default), at t_k = k h:

1. faults switch on or off; the restbus nodes publish: pilot setpoint, the
   depth sensor and the AHRS sample of y(t_k), stamped t_k, then the status
   traffic of the other nodes;
2. while the controller computes its answer, the plant steps over
   [t_k, t_k+1]: the ESC models turn the commands they have into rotor speeds,
   the gripper moves, the object is caught or released (:mod:`bench.cosim.world`),
   the FMU steps; the plant outputs y(t_k+1) are read and the pilot sets its
   references (:mod:`bench.pilot`);
3. lockstep (:mod:`bench.cosim.lockstep`): wait (wall-clock timeout) for the
   controller's esc.RawCommand answering the sample; everything else it sent
   arrives before it;
4. one telemetry row (formatted after the next sample went out).

Steps 2 and 3 are one call of the run's exchange strategy (:mod:`bench.cosim.exchange`):
step 2 before step 3 (``AheadExchange``) is exact for the thrust, which acts on a
command only ``dead_time`` (20 ms) after it arrives; what acts at once on the answer
to y(t_k) (a gripper command) acts from t_k+1.  With a dead time shorter than the
step (``LockstepExchange``), or in real-time mode (``RealtimeExchange``), step 2
follows step 3.  Time is the run's one :class:`~bench.cosim.clock.SimClock`.

Simulated time is k h (no accumulation).  The wall clock is read only for
timeouts, the progress bar, the run time (and how much of it the lockstep
waited; with the process's CPU time, and the start-up's phases up to the end of
the first step and the teardown's, for ``bench benchmark``), and to pace
``realtime`` runs.  The controller process starts first, so that it boots while
the bench checks and loads the FMU.  A real-time run (``--realtime``, ``--real-esc``) is paced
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

import can
import numpy as np

from .. import __version__, errors
from .. import params as robot_params
from ..canbus import ids
from ..canbus.bus import BusSpec, opened
from ..canbus.log import SimTimeLogger
from ..fmu import INDEX, FmuError, Plant, PlantError, ensure_built, model_description
from ..hil.watch import Pacer, Watch, await_escs
from ..pilot import Pilot, View, make_pilot
from ..pilot.planar import planar_effectiveness
from ..pool import Environment
from ..pool.object import GraspObject
from ..scenario.bounds import Bound, BoundResult
from ..scenario.loader import Scenario
from .clock import SimClock
from .exchange import AheadExchange, LockstepExchange, RealtimeExchange, steps_ahead
from .injector import FaultInjector
from .lockstep import Lockstep
from .port import BenchPort
from .process import ControllerProcess, ControllerProcessError
from .progress import Progress
from .recorder import RowBuilder, StepState, TelemetryRecorder
from .restbus import Restbus, build_nodes
from .startup import ask_node_info, await_controller
from .verdict import RunRecord
from .world import World

__all__ = ["CoSimulation"]

#: Errors of the run directory's file system: the run aborts (exit 3) naming the path.
DISK_ERRNOS = frozenset((errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EIO))


I_X, I_Y, I_Z, I_PHI, I_THETA, I_PSI = (INDEX[n] for n in ("x", "y", "z", "phi", "theta", "psi"))
I_GX, I_GY = INDEX["gripper_x"], INDEX["gripper_y"]


class _Rig(NamedTuple):
    """The parts of one run that step together."""

    plant: Plant
    restbus: Restbus
    pilot: Pilot
    world: World                              # the object, caught and released
    pool: Environment                         # the [pool.*] models acting on the robot
    port: BenchPort                           # the bench's end of the bus
    telemetry: TelemetryRecorder
    faults: FaultInjector
    lockstep: Lockstep
    controller: ControllerProcess | None      # None: firmware already on the bus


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
        self.pacer = Pacer(self.h) if self.realtime else None
        self.clock = SimClock(self.h, self.pacer)
        self.record = RunRecord(scenario, self.out, scenario.info.seed, bus=str(bus))
        self._loop_counters: dict[str, float] = {}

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
        rec.versions = {"bench": __version__, "fmu": "unknown", "controller": "unknown"}
        logger = SimTimeLogger(self.out / "bus.log", clock=None)      # the port stamps frames with the clock
        controller = None
        phases = self._loop_counters.setdefault("startup_wall_s", {})  # s after the controller's start
        try:
            if self.fmu is not None:
                model_description(Path(self.fmu))      # a file that is no plant FMU is bad input: no process started
            if self.controller_argv is not None:       # first: it starts up while the bench loads the FMU
                self.progress.note("starting the controller, waiting for its NodeStatus")
                controller = ControllerProcess(self.controller_argv, str(self.bus_spec), self.out / "controller.log",
                                               log_max_bytes=self.s.run.controller_log_max_bytes)
                controller.start()
            started = time.perf_counter()
            if self.fmu is None:
                self.progress.note("building the FMU (or checking the cached one)")
            fmu_path = Path(self.fmu) if self.fmu is not None else ensure_built()
            with opened(self.bus_spec) as bus, \
                    Plant(fmu_path, {**self._plant_parameters(), **pool_values},
                          self._start()) as plant, \
                    TelemetryRecorder(self.out / "telemetry.csv") as telemetry:
                phases["fmu_loaded"] = round(time.perf_counter() - started, 3)
                md = plant.model_description
                rec.versions["fmu"] = f"{md.modelName} {md.version or ''} ({md.guid})".replace("  ", " ")
                nodes = build_nodes(self.s, robot, rng, self._emulated())
                port = BenchPort(bus, [*(n.node_id for n in nodes), ids.NodeId.BENCH], clock=self.clock,
                                 listeners=[logger])
                restbus = Restbus(nodes, port, plant_values)
                pool.attach(restbus.rotors)
                lockstep = Lockstep(self.s.run.sensor_timeout_s, self.s.run.lockstep_timeout_s)
                lockstep.attach(port, rec.events)
                faults = FaultInjector(self.s.faults, port, restbus, rng, self.clock, events=rec.events)
                obj = GraspObject(self.s.object, plant_values["floor_depth"], plant_values["rho"], plant_values["g"])
                gripper_b = (plant_values["gripper_x"], plant_values["gripper_y"], plant_values["gripper_z"])
                pilot = make_pilot(self.s, gripper_b[2], planar_effectiveness({**plant_values, **pool_values}, obj),
                                   restbus.gripper.actuation_time_s)
                world = World(obj, restbus.gripper, gripper_b, pool, plant, pilot, rec.events, self.h)
                faults.controller = controller
                try:
                    handshake = lockstep.unowed(restbus.handle)
                    await_escs(port, handshake, restbus.real_escs, self.s.run.startup_timeout_s)
                    await_controller(port, handshake, controller, self.s.run.startup_timeout_s)
                    rec.versions["controller"] = ask_node_info(port, handshake) or "unknown"
                    phases["controller_ready"] = round(time.perf_counter() - started, 3)
                    self._loop(_Rig(plant, restbus, pilot, world, pool, port, telemetry, faults, lockstep,
                                    controller))
                finally:
                    if controller is not None:
                        controller.ask_to_stop()    # it exits while the bench closes the run's files
                    port.flush_log()                # the last frames of the run, into the CAN log
                    rec.counters = self._counters(faults, restbus, pool, port, lockstep)
        except PlantError as exc:       # before the other RunAborted kinds: the FMU's message gets its prefix
            rec.error = f"FMU error: {exc}"
        except errors.RunAborted as exc:
            rec.error = str(exc)
        except KeyboardInterrupt as exc:
            rec.error = f"interrupted ({exc})" if str(exc) else "interrupted"
        except (FmuError, ControllerProcessError):
            raise                       # bad input (exit status 2), not a run that went wrong
        except can.CanOperationError as exc:        # the bus itself failed: an adapter unplugged, a driver down
            cause = f" ({exc.__cause__})" if exc.__cause__ is not None else ""
            rec.error = (f"the bus failed at t = {self.clock.t:.2f} s: {exc}{cause}; is the CAN adapter still "
                         f"plugged in and its driver up? (--bus {self.bus_spec})")
        except Exception as exc:        # a bug of the bench must still leave a verdict and the logs
            if isinstance(exc, OSError) and exc.errno in DISK_ERRNOS:      # a full disk: exit 3 naming the path
                rec.error = f"cannot write {exc.filename or self.out}: {exc.strerror} (the run directory)"
            else:
                (self.out / "bench-error.txt").write_text(traceback.format_exc())
                rec.error = f"internal error of the bench: {type(exc).__name__}: {exc} (see bench-error.txt)"
        finally:
            ended = time.perf_counter()
            if controller is not None:
                rec.counters["controller_exit_code"] = controller.stop()
            logger.stop()
            self.progress.close()
            rec.counters["teardown_wall_s"] = round(time.perf_counter() - ended, 3)
            rec.wall_time_s = time.perf_counter() - wall0
            rec.sim_time_s = rec.sim_time_s or self.clock.t     # an aborted run: as far as it got
        return rec

    def _counters(self, faults: FaultInjector, restbus: Restbus, pool: Environment, port: BenchPort,
                  lockstep: Lockstep) -> dict:
        """summary.json's ``counters``, collected once at the end of the run from the parts that keep them."""
        counters = {"faults": faults.counters, **self._loop_counters, **restbus.counters()}
        if pool.counters():
            counters["pool"] = pool.counters()
        counters["socket"] = port.socket_counters()
        counters["node_id_conflicts"] = {str(n): c for n, c in sorted(lockstep.conflicts.items())}
        counters["answers_ahead_of_echo"] = lockstep.ahead_of_echo
        return counters

    # ------------------------------------------------------------------ the loop
    def _exchange(self, rig: _Rig):
        """The run's exchange strategy (:mod:`bench.cosim.exchange`)."""
        if self.realtime:
            watch = Watch(rig.restbus.real_escs, self.s.run.esc_timeout_s, rig.controller,
                          self.s.run.lockstep_timeout_s, self.record.events)
            return RealtimeExchange(rig.lockstep, rig.port, rig.restbus.handle, watch, self.h)
        cls = AheadExchange if steps_ahead(rig.restbus.rotors, self.h) else LockstepExchange
        return cls(rig.lockstep, rig.port, rig.restbus.handle, rig.controller)

    def _loop(self, rig: _Rig) -> None:
        rec = self.record
        exchange = self._exchange(rig)
        loop = self._loop_counters
        loop["plant_steps_while_controller_answers"] = int(isinstance(exchange, AheadExchange))
        loop0, cpu0 = time.perf_counter(), time.process_time()
        try:
            steps = self._steps(rig, exchange, int(round(self.s.info.duration_s / self.h)))
        finally:
            if self.pacer is not None:
                rec.realtime = self.pacer.summary()
            if rig.restbus.real_escs:
                rec.bounds.append(_esc_health_bound(exchange.watch.esc_health))
        loop["loop_wall_s"] = round(time.perf_counter() - loop0, 3)
        loop["loop_cpu_s"] = round(time.process_time() - cpu0, 3)     # the bench process's CPU time
        loop["lockstep_wait_wall_s"] = round(exchange.waited_s, 3)
        rec.sim_time_s = steps * self.h
        rec.grasp_tries = rig.pilot.tries_at_capture

    def _steps(self, rig: _Rig, exchange, steps: int) -> int:
        """The steps of the loop (see the module docstring) from y(0).  Returns the number of steps taken:
        ``steps``, or fewer when the procedure is over (``[scenario].end_when_done_s`` after the pilot
        has finished)."""
        clock, restbus, pilot, faults, telemetry = self.clock, rig.restbus, rig.pilot, rig.faults, rig.telemetry
        end_when_done = self.s.info.end_when_done_s
        row = RowBuilder().build
        first0 = time.perf_counter()
        y, sp = self._look(rig, 0.0)
        for k in range(steps):
            t = clock.tick(k)                        # real time: at the step's wall-clock deadline
            faults.apply(t)
            restbus.publish(t, y, sp)
            telemetry.catch_up()                     # while the controller computes its answer
            stage, try_number = pilot.stage, pilot.try_number
            last = k + 1 == steps
            following = exchange.exchange(t, lambda: self._advance(rig, t, y, last))
            telemetry.write(row(StepState(t, stage, try_number, sp, y, restbus, rig.world.obj, rig.pool)))
            self.progress.update(t, stage, try_number)
            if end_when_done is not None:           # the pilot is asked only when the scenario ends on it
                done = pilot.finished_at_s
                if done is not None and t >= done + end_when_done - 1e-9:
                    return k + 1
            if following is not None:
                y, sp = following
            if k == 0:                               # s, for bench benchmark startup
                self._loop_counters.setdefault("startup_wall_s", {})["first_step"] = round(
                    time.perf_counter() - first0, 4)
        return steps

    def _advance(self, rig: _Rig, t: float, y, last: bool):
        """The plant over [t, t + h]; then y(t + h) and the pilot's setpoint (None after the last step)."""
        self._physics(rig, t, y)
        return None if last else self._look(rig, t + self.h)

    def _look(self, rig: _Rig, t: float):
        """The plant outputs y(t) and what the pilot, seeing them, sets at ``t``."""
        y = rig.plant.output_values()
        view = View(t, y[I_X], y[I_Y], y[I_Z], y[I_PSI], y[I_PHI], y[I_THETA], y[I_GX], y[I_GY],
                    rig.restbus.gripper.position, rig.world.obj.held)
        return y, rig.pilot.update(view)

    def _physics(self, rig: _Rig, t: float, y) -> None:
        """Supply, ESCs, gripper, the world (grasp or release, the object) over [t, t + h]; the pool's
        forces from y(t) (bench.pool); then the FMU steps."""
        plant, pool, h = rig.plant, rig.pool, self.h
        pool.supply(t, h)
        plant.set_rotor_speeds(rig.restbus.step(t, h))
        rig.world.step(t, y)
        if pool.acting:
            plant.set_disturbance(*pool.step(t, h, y))
        plant.do_step(h)


def _esc_health_bound(worst: int) -> BoundResult:
    """The built-in bound of a real-ESC run: no real ESC reported NodeStatus health ERROR or CRITICAL."""
    bound = Bound(name="esc_health", metric="esc_health_worst", unit="1", max=1.0,
                  doc="built-in (--real-esc): the worst NodeStatus health of the real ESCs, 0 OK 1 WARNING "
                      "2 ERROR 3 CRITICAL")
    return BoundResult(bound, float(worst), bound.check(float(worst)))
