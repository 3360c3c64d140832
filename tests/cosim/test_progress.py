"""The progress bar says what the bench does before t = 0, then how fast it goes and how long is left."""
from __future__ import annotations

import io

from bench.cosim.progress import Progress


def test_notes_and_lines_with_speed_and_time_left():
    out = io.StringIO()
    progress = Progress(100.0, stream=out)
    progress.note("building the FMU")
    for k in range(1001):
        progress.update(k * 0.1, stage=1, try_number=0)
    progress.close()
    lines = out.getvalue().splitlines()
    assert lines[0] == "bench: building the FMU"
    assert len(lines) == 11                              # the note and one line per 10 % (not a terminal)
    assert lines[1].startswith(" 10 %  t = 10 s  stage 1  try 0") and "x " in lines[1] and "s left" in lines[1]
    assert lines[-1].rstrip().endswith("0 s left")


def test_disabled_progress_writes_nothing():
    out = io.StringIO()
    progress = Progress(10.0, enabled=False, stream=out)
    progress.note("starting the controller")
    progress.update(5.0, 1, 0)
    progress.close()
    assert out.getvalue() == ""
