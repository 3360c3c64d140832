"""Run the UDrobot plant FMU through fmpy, fast: one set, one step and one get of reals
per communication step, on preallocated ctypes arrays; FMI 2.0 or FMI 3.0 Co-Simulation
(:mod:`bench.fmu.binding`)."""
from __future__ import annotations

import ctypes
import shutil
from collections import deque
from pathlib import Path
from typing import Mapping, Sequence

import fmpy
import numpy as np

from .binding import BINDINGS
from .build import ensure_built
from .errors import FmuError, PlantError
from .variables import (DISTURBANCE, INDEX, NO_PAYLOAD, OUTPUTS, PAYLOAD, REQUIRED, ROTORS, START, Payload,
                        fmu_parameter_name)


class PlantOutputs:
    """One sample of the outputs: ``out.z``, ``out["z"]``, or the array ``out.values`` (OUTPUTS order)."""

    __slots__ = ("values",)

    def __init__(self, values: np.ndarray):
        self.values = values

    def __getattr__(self, name: str) -> float:
        try:
            return float(self.values[INDEX[name]])
        except KeyError:
            raise AttributeError(f"no plant output {name!r}; outputs are {', '.join(OUTPUTS)}") from None

    def __getitem__(self, name: str) -> float:
        return self.__getattr__(name)

    @property
    def eta(self) -> np.ndarray:
        """(x, y, z, phi, theta, psi): m, rad."""
        return self.values[0:6]

    @property
    def nu(self) -> np.ndarray:
        """(u, v, w, p, q, r): m/s, rad/s."""
        return self.values[6:12]

    def as_dict(self) -> dict[str, float]:
        return {name: float(v) for name, v in zip(OUTPUTS, self.values)}


def model_description(path: Path):
    """The model description of the FMU at ``path``, checked to be a UDrobot plant the bench can run
    (FmuError naming what is not); reads the archive's XML only, loads no binary."""
    if not path.is_file():
        raise FmuError(f"{path}: no such FMU file")
    try:
        md = fmpy.read_model_description(str(path))
    except Exception as exc:   # fmpy raises plain Exceptions for broken archives and XML
        raise FmuError(f"{path}: not an FMU ({exc})") from None
    if md.fmiVersion not in BINDINGS or md.coSimulation is None:
        raise FmuError(f"{path}: expected an FMI {' or '.join(BINDINGS)} Co-Simulation FMU, got FMI {md.fmiVersion}"
                       f"{'' if md.coSimulation else ' without Co-Simulation'}")
    names = {v.name for v in md.modelVariables}
    missing = [n for n in REQUIRED if n not in names]
    if missing:
        raise FmuError(f"{path}: not a UDrobot plant FMU, missing variables: {', '.join(missing)}")
    return md


class Plant:
    """The plant FMU (FMI 2.0 or 3.0 Co-Simulation) as a context manager, stepped in simulated time.

    ``parameters`` uses the names of bench/udrobot.toml (or the FMU's own names, e.g.
    ``h_int``); ``start`` sets the initial eta by component name (x, y, z, phi, theta, psi).
    """

    def __init__(self, fmu_path: str | Path | None = None, parameters: Mapping[str, float] | None = None,
                 start: Mapping[str, float] | None = None, *, start_time_s: float = 0.0,
                 stop_time_s: float | None = None, instance_name: str = "udrobot"):
        path = Path(fmu_path) if fmu_path is not None else ensure_built()
        self.model_description = md = model_description(path)
        self._vr = {v.name: v.valueReference for v in md.modelVariables}
        try:
            self._settings = self._initial_settings(parameters or {}, start or {})
        except ValueError as exc:       # a [plant] key the FMU does not have: the FMU does not fit the scenario
            raise FmuError(f"{path}: {exc}") from None
        self.start_time_s, self.stop_time_s = float(start_time_s), stop_time_s
        self.log: deque[str] = deque(maxlen=50)
        self._four, self._n_out = ctypes.c_size_t(4), ctypes.c_size_t(len(OUTPUTS))
        self._rotor_vr = self._vrs(ROTORS)              # before the extraction: nothing to clean up if these fail
        self._rotor_buf = (ctypes.c_double * len(ROTORS))()
        self._payload_vr = self._vrs(PAYLOAD)
        self._disturbance_vr = None            # looked up on first use: an FMU may lack these inputs
        self._out_vr = self._vrs(OUTPUTS)
        self._unzipdir = fmpy.extract(str(path))
        try:
            self._fmi = BINDINGS[md.fmiVersion](md, self._unzipdir, instance_name, self.log)
        except Exception as exc:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            raise FmuError(f"{path}: cannot load the binary for {fmpy.platform} ({exc})") from None
        self._out_buf = (ctypes.c_double * len(OUTPUTS))()
        self._out = np.frombuffer(self._out_buf, dtype=np.float64)
        try:
            self._initialize()
        except BaseException:
            self.close()
            raise

    # ---------------------------------------------------------------- set-up

    def _initial_settings(self, parameters: Mapping[str, float], start: Mapping[str, float]) -> dict[str, float]:
        settings = {}
        causality = {v.name: v.causality for v in self.model_description.modelVariables}
        for key, value in parameters.items():
            name = fmu_parameter_name(key)
            if causality.get(name) != "parameter":
                raise ValueError(f"Plant parameters: {key!r} is not a parameter of the FMU")
            settings[name] = float(value)
        for key, value in start.items():
            if key not in START:
                raise ValueError(f"Plant start: {key!r} is not one of {', '.join(START)}")
            settings[START[key]] = float(value)
        return settings

    def _vrs(self, names: Sequence[str]):
        unknown = [n for n in names if n not in self._vr]
        if unknown:
            raise ValueError(f"no FMU variable {', '.join(map(repr, unknown))} in {self.model_description.modelName}")
        return (ctypes.c_uint32 * len(names))(*(self._vr[n] for n in names))

    def _check(self, function: str, status: int) -> None:
        if status > 1:   # a warning is fine
            detail = self.log[-1] if self.log else "(no log message)"
            self.log.clear()
            raise PlantError(f"{function} failed at t = {self.time_s:.6g} s: {detail}")

    def _initialize(self) -> None:
        self._t0, self._n, self._h, self._h_c = self.start_time_s, 0, 0.0, ctypes.c_double(0.0)
        self._check(*self._fmi.enter_initialization(self.start_time_s, self.stop_time_s))
        self.set_variables(self._settings)
        self._check(*self._fmi.exit_initialization())
        self._payload = NO_PAYLOAD
        self._check(self._fmi.GET, self._fmi.get_reals(self._out_vr, self._n_out, self._out_buf))

    def reset(self, start: Mapping[str, float] | None = None) -> None:
        """Back to the initial state, parameters and start time given at construction; ``start`` (names
        as at construction: x, y, z, phi, theta, psi) changes the initial eta from now on."""
        if start:
            self._settings.update(self._initial_settings({}, start))
        self._check(*self._fmi.reset())
        self._initialize()

    # ---------------------------------------------------------------- stepping

    @property
    def time_s(self) -> float:
        """Simulated time: start + n h, without accumulated rounding."""
        return self._t0 + self._n * self._h

    def set_rotor_speeds(self, n_rpm: Sequence[float]) -> None:
        """The four signed rotor speeds (rpm) of thrusters 1..4, held until the next call."""
        buf = self._rotor_buf
        buf[0], buf[1], buf[2], buf[3] = n_rpm
        if (status := self._fmi.set_reals(self._rotor_vr, self._four, buf)) > 1:
            self._check(self._fmi.SET, status)

    def set_payload(self, payload: Payload | None) -> None:
        """Attach (or with None release) a payload at run time."""
        values = NO_PAYLOAD if payload is None else payload.values()
        if values != self._payload:
            self._check(self._fmi.SET, self._fmi.set_reals(self._payload_vr, ctypes.c_size_t(len(PAYLOAD)),
                                                           (ctypes.c_double * len(PAYLOAD))(*values)))
            self._payload = values

    def set_disturbance(self, F_ext_n_N: Sequence[float], M_ext_b_Nm: Sequence[float]) -> None:
        """External disturbance held until the next call: a force in {n} at the body origin (N)
        and a moment in {b} (N m) (inputs F_ext_x..z, M_ext_x..z).  An FMU without these inputs
        raises ValueError."""
        if self._disturbance_vr is None:
            self._disturbance_vr = self._vrs(DISTURBANCE)
            self._disturbance_buf = (ctypes.c_double * len(DISTURBANCE))()
            self._six = ctypes.c_size_t(len(DISTURBANCE))
        buf = self._disturbance_buf
        buf[0], buf[1], buf[2] = F_ext_n_N
        buf[3], buf[4], buf[5] = M_ext_b_Nm
        if (status := self._fmi.set_reals(self._disturbance_vr, self._six, buf)) > 1:
            self._check(self._fmi.SET, status)

    def do_step(self, h_s: float) -> None:
        """Advance by h_s seconds (RK4 inside, internal steps <= h_int)."""
        if h_s != self._h:
            self._t0, self._n, self._h, self._h_c = self.time_s, 0, h_s, ctypes.c_double(h_s)
        fmi = self._fmi
        if (status := fmi.do_step(ctypes.c_double(self._t0 + self._n * h_s), self._h_c)) > 1:
            self._check(fmi.STEP, status)
        self._n += 1
        if (status := fmi.get_reals(self._out_vr, self._n_out, self._out_buf)) > 1:
            self._check(fmi.GET, status)

    @property
    def outputs(self) -> PlantOutputs:
        """The outputs at time_s (a copy)."""
        return PlantOutputs(self._out.copy())

    def output_values(self) -> list[float]:
        """The outputs at time_s as a list in ``OUTPUTS`` order (what the co-simulation loop reads per step)."""
        return self._out.tolist()

    # ---------------------------------------------------------------- any variable by name

    def get(self, names: Sequence[str]) -> list[float]:
        """Current values of FMU variables by their FMU names."""
        vr = self._vrs(names)
        buf = (ctypes.c_double * len(names))()
        self._check(self._fmi.GET, self._fmi.get_reals(vr, ctypes.c_size_t(len(names)), buf))
        return list(buf)

    def set_variables(self, values: Mapping[str, float]) -> None:
        """Set FMU variables (parameters before initialization, inputs any time) by FMU name."""
        if not values:
            return
        names = list(values)
        buf = (ctypes.c_double * len(names))(*(float(values[n]) for n in names))
        self._check(self._fmi.SET, self._fmi.set_reals(self._vrs(names), ctypes.c_size_t(len(names)), buf))

    # ---------------------------------------------------------------- life cycle

    def close(self) -> None:
        if getattr(self, "_fmi", None) is None:
            return
        self._fmi.free()
        self._fmi = None
        shutil.rmtree(self._unzipdir, ignore_errors=True)

    def __enter__(self) -> Plant:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
