"""The few FMI calls a co-simulation step needs, for FMI 2.0 and FMI 3.0 Co-Simulation.

A thin layer over fmpy's ``FMU2Slave`` / ``FMU3Slave`` (which load the binary and
instantiate it): each binding names the calls as the standard does and makes the
per-step ones (set reals, do step, get reals) on fresh function pointers without
fmpy's argtypes, called with ready ctypes objects.  Every call returns the FMI
status (0 OK, 1 warning, 2 discard, 3 error, 4 fatal); the FMU's log messages go to
``log`` (a deque of lines).

===================  =============================  ==================================
what                 FMI 2.0                        FMI 3.0
===================  =============================  ==================================
set / get reals      fmi2SetReal / fmi2GetReal      fmi3SetFloat64 / fmi3GetFloat64
start                fmi2SetupExperiment +          fmi3EnterInitializationMode
                     fmi2EnterInitializationMode    (start and stop time in the call)
step                 fmi2DoStep                     fmi3DoStep (+ 4 output arguments)
===================  =============================  ==================================
"""
from __future__ import annotations

import ctypes
from collections import deque
from typing import Any

import fmpy
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.fmi3 import FMU3Slave
from fmpy.logging import addLoggerProxy

STATUS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")
_TRUE = ctypes.c_int(1)


def _raw(dll: ctypes.CDLL, name: str):
    """A new pointer to an FMI function, without argtypes: arguments must be ctypes objects."""
    function = dll[name]
    function.restype = ctypes.c_int
    return function


def _line(status: int, message: bytes | None) -> str:
    label = STATUS[status] if 0 <= status < len(STATUS) else status
    return f"[{label}] {message.decode('utf-8', 'replace') if message else ''}"


class Fmi2Binding:
    """An instantiated FMI 2.0 Co-Simulation FMU."""

    fmi_version = "2.0"
    SET, GET, STEP = "fmi2SetReal", "fmi2GetReal", "fmi2DoStep"

    def __init__(self, md: Any, unzipdir: str, instance_name: str, log: deque):
        self._fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)

        def logger(env, instance, status, category, message):
            log.append(_line(status, message))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        addLoggerProxy(ctypes.byref(cb))   # formats printf-style messages before they reach Python
        self._callbacks = cb               # kept alive as long as the instance
        self._fmu.instantiate(callbacks=cb)
        dll = self._fmu.dll
        self._dll, self._c = dll, ctypes.c_void_p(self._fmu.component)
        self._set, self._get, self._step = (_raw(dll, f) for f in (self.SET, self.GET, self.STEP))

    def enter_initialization(self, start_time_s: float, stop_time_s: float | None) -> tuple[str, int]:
        dll, c = self._dll, self._fmu.component
        status = dll.fmi2SetupExperiment(c, 0, 0.0, start_time_s, stop_time_s is not None,
                                         0.0 if stop_time_s is None else float(stop_time_s))
        if status > 1:
            return "fmi2SetupExperiment", status
        return "fmi2EnterInitializationMode", dll.fmi2EnterInitializationMode(c)

    def exit_initialization(self) -> tuple[str, int]:
        return "fmi2ExitInitializationMode", self._dll.fmi2ExitInitializationMode(self._fmu.component)

    def set_reals(self, vr, n: ctypes.c_size_t, values) -> int:
        return self._set(self._c, vr, n, values)

    def get_reals(self, vr, n: ctypes.c_size_t, values) -> int:
        return self._get(self._c, vr, n, values)

    def do_step(self, t: ctypes.c_double, h: ctypes.c_double) -> int:
        return self._step(self._c, t, h, _TRUE)

    def reset(self) -> tuple[str, int]:
        return "fmi2Reset", self._dll.fmi2Reset(self._fmu.component)

    def free(self) -> None:
        self._dll.fmi2Terminate(self._fmu.component)   # status ignored: the instance is freed either way
        self._fmu.freeInstance()


class Fmi3Binding:
    """An instantiated FMI 3.0 Co-Simulation FMU (no event mode, no early return)."""

    fmi_version = "3.0"
    SET, GET, STEP = "fmi3SetFloat64", "fmi3GetFloat64", "fmi3DoStep"

    def __init__(self, md: Any, unzipdir: str, instance_name: str, log: deque):
        self._fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir,
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)

        def log_message(env, status, category, message):
            log.append(_line(status, message))

        self._fmu.instantiate(logMessage=log_message)
        dll = self._fmu.dll
        self._dll, self._c = dll, ctypes.c_void_p(self._fmu.component)
        self._set, self._get, self._step = (_raw(dll, f) for f in (self.SET, self.GET, self.STEP))
        self._flags = tuple(ctypes.c_bool() for _ in range(3))    # event, terminate, early return
        self._flag_refs = tuple(ctypes.byref(f) for f in self._flags)
        self._last_time = ctypes.c_double()
        self._last_time_ref = ctypes.byref(self._last_time)
        self._no_set_state = ctypes.c_bool(True)

    def enter_initialization(self, start_time_s: float, stop_time_s: float | None) -> tuple[str, int]:
        stop = stop_time_s is not None
        return "fmi3EnterInitializationMode", self._dll.fmi3EnterInitializationMode(
            self._fmu.component, False, 0.0, start_time_s, stop, float(stop_time_s) if stop else 0.0)

    def exit_initialization(self) -> tuple[str, int]:
        return "fmi3ExitInitializationMode", self._dll.fmi3ExitInitializationMode(self._fmu.component)

    def set_reals(self, vr, n: ctypes.c_size_t, values) -> int:
        return self._set(self._c, vr, n, values, n)

    def get_reals(self, vr, n: ctypes.c_size_t, values) -> int:
        return self._get(self._c, vr, n, values, n)

    def do_step(self, t: ctypes.c_double, h: ctypes.c_double) -> int:
        event, terminate, early = self._flag_refs
        return self._step(self._c, t, h, self._no_set_state, event, terminate, early, self._last_time_ref)

    def reset(self) -> tuple[str, int]:
        return "fmi3Reset", self._dll.fmi3Reset(self._fmu.component)

    def free(self) -> None:
        self._dll.fmi3Terminate(self._fmu.component)
        self._fmu.freeInstance()


#: The binding for each supported ``fmiVersion`` of a modelDescription.xml.
BINDINGS: dict[str, type] = {"2.0": Fmi2Binding, "3.0": Fmi3Binding}
