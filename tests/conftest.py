"""Shared set-up of the test suite.

* SIGTERM ends the session as Ctrl-C does (pytest then tears every fixture down,
  so the processes the tests started are reaped), instead of killing pytest and
  leaving its children behind.  Processes the tests start also get
  ``preexec_fn=die_with_parent()``, so that even a SIGKILLed pytest leaves none.
* Every test has a time limit (``timeout`` in pyproject.toml, pytest-timeout):
  no wait can hold CI for its 90 minutes.
"""
from __future__ import annotations

import signal

import pytest


def _interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session):
    session.config._previous_sigterm = signal.signal(signal.SIGTERM, _interrupt)


def pytest_sessionfinish(session):
    previous = getattr(session.config, "_previous_sigterm", None)
    if previous is not None:
        signal.signal(signal.SIGTERM, previous)
