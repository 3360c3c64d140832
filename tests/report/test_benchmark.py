"""``bench benchmark report`` prints what each report step costs (no speed is asserted, only the figures)."""
from __future__ import annotations

from bench.report.benchmark import benchmark


def test_the_report_benchmark_prints_every_step_with_its_cost_and_page(capsys):
    timings = benchmark(rows=600, passes=1)
    out = capsys.readouterr().out
    assert list(timings) == ["load telemetry.csv", "bench run --no-report (junit.xml)",
                             "bench run (3 PNG, report.html, junit.xml)", "bench report DIR (every PNG, without load)"]
    assert all(first >= least >= 0 and wall > 0 for first, least, wall in timings.values())
    assert all(name in out for name in timings) and out.count(" MB") >= 3      # telemetry.csv and two pages
