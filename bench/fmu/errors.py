"""Exceptions of bench.fmu: each message says what failed, where, and what to do."""
from __future__ import annotations

from ..errors import BadInput, RunAborted


class FmuError(BadInput):
    """The plant FMU cannot be used: the file is missing, not an FMU, lacks variables, or cannot be built."""


class FmuBuildError(FmuError):
    """The FMU could not be built (e.g. no C compiler: the message says what to install)."""


class PlantError(RunAborted, RuntimeError):
    """The FMU returned an error status while running; the message carries the FMU's log."""
