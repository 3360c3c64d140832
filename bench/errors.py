"""The bench's exceptions for the user: one root, two branches, one exit status each.

``BadInput`` (exit status 2): input the user can fix (a scenario, a bus spec, an FMU, a
controller command, an option); the message names the file, the key and what was expected.
``RunAborted`` (exit status 3): the run could not go on (controller crash or silence, FMU
error).  Every error the bench raises for the user derives from one of them, so that the
command line catches :class:`BenchError` once.

The exit statuses of ``bench run`` and ``bench sweep`` are defined here and nowhere else.
"""

#: 0 every bound (requirement) passed, 1 one failed, 2 bad input, 3 the run (sweep) aborted.
EXIT_PASS, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_ABORTED = 0, 1, 2, 3


class BenchError(Exception):
    """An error the bench reports to the user as one line; raise one of its two branches."""

    exit_status = EXIT_ABORTED      # what is not bad input ends the run


class BadInput(BenchError):
    """Input the user can fix (a bus spec, an option); the message says what was expected."""

    exit_status = EXIT_BAD_INPUT


class RunAborted(BenchError):
    """The run cannot go on (controller crash or silence, FMU error, interruption)."""

    exit_status = EXIT_ABORTED
