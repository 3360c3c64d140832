"""Real runs of the bench for the recorded-run tests, made once per session."""
from __future__ import annotations

import pytest
from support.recorded import QUICK, bench_run


@pytest.fixture(scope="session")
def quick_run(tmp_path_factory):
    """The shortened ball procedure (support.recorded.QUICK) on the default bus (CAN FD frames)."""
    return bench_run(tmp_path_factory.mktemp("quick") / "run", QUICK)


@pytest.fixture(scope="session")
def classic_run(tmp_path_factory):
    """Twelve seconds of the ball on classic 8-byte frames (``udp_multicast,fd=false``)."""
    return bench_run(tmp_path_factory.mktemp("classic") / "run", {"scenario.duration_s": 12.0},
                     bus="udp_multicast,fd=false")


@pytest.fixture(scope="session")
def known_logs(tmp_path_factory, fmu_path):
    """seed -> a log of the ball flown by the robot of support.known_logs.TRUTH (log-only telemetry.csv)."""
    from support.known_logs import make_logs
    return make_logs(tmp_path_factory, fmu_path)
