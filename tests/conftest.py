"""Shared set-up of the test suite.

* SIGTERM ends the session as Ctrl-C does (pytest then tears every fixture down,
  so the processes the tests started are reaped), instead of killing pytest and
  leaving its children behind.  Processes the tests start also get
  ``preexec_fn=die_with_parent()``, so that even a SIGKILLed pytest leaves none.
* The layout mirrors the package: tests/<package>/test_<module>.py for bench/<package>/<module>.py,
  tests/test_<module>.py for the top-level modules, tests/system/ for end-to-end, hostile-bus,
  guard and process tests.  Shared fixtures live here (``fmu_path``); shared helpers that are not fixtures live in
  ``tests/support/`` (plain modules, no tests): no test module imports another.
* Every test has a time limit (``timeout`` in pyproject.toml, pytest-timeout):
  no wait can hold CI for its 90 minutes.
"""
from __future__ import annotations

import signal

import pytest

from bench.fmu import build


def _interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session):
    session.config._previous_sigterm = signal.signal(signal.SIGTERM, _interrupt)


def pytest_sessionfinish(session):
    previous = getattr(session.config, "_previous_sigterm", None)
    if previous is not None:
        signal.signal(signal.SIGTERM, previous)


@pytest.fixture(scope="session")
def fmu_path():
    """The FMI 2.0 FMU, built once (and reused from the cache while the sources are unchanged)."""
    return build()
