"""The example log of docs/replay.md (examples/ball-pool/bus.log.gz): a ball run of a robot unlike the shipped plant.

The robot is the shipped ball scenario with the keys of examples/ball-pool/truth.toml changed (a set-file:
the truth a fit should recover), flown at seed :data:`SEED`; its bus.log, gzip-compressed (python-can
reads ``.log.gz``) with no time stamp in the gzip header, so that the same bench makes the same file::

    python -m bench.compare.example [--out DIR] [--duration-s SECONDS]
"""
from __future__ import annotations

import argparse
import gzip
import shutil
import tempfile
from pathlib import Path
from typing import Sequence

FOLDER = Path(__file__).resolve().parents[2] / "examples" / "ball-pool"
TRUTH = FOLDER / "truth.toml"
LOG = FOLDER / "bus.log.gz"
SCENARIO = "ball"
SEED = 11


def make(out: Path, duration_s: float | None = None, fmu: str | Path | None = None) -> Path:
    """Fly the example robot and write ``out/bus.log.gz``; ``duration_s`` cuts the run short (a test)."""
    from ..cosim.runner import RunOptions, run_scenario
    from ..scenario.resolve import resolve_scenario
    from ..scenario.setfile import load_with

    overrides = [("scenario.seed", SEED), *([("scenario.duration_s", duration_s)] if duration_s else [])]
    scenario = load_with(resolve_scenario(SCENARIO), TRUTH, overrides)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="bench-example-") as tmp:
        run_scenario(scenario, RunOptions(out_dir=Path(tmp) / "run", progress=False, report=False, table=False,
                                          fmu=Path(fmu) if fmu else None))
        target = out / LOG.name
        with open(Path(tmp) / "run" / "bus.log", "rb") as src, open(target, "wb") as raw, \
                gzip.GzipFile(filename="bus.log", mode="wb", fileobj=raw, mtime=0, compresslevel=9) as dst:
            shutil.copyfileobj(src, dst)
    return target


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.compare.example", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(FOLDER), help=f"folder of bus.log.gz (default {FOLDER})")
    parser.add_argument("--duration-s", type=float, help="cut the run short (default: the whole procedure)")
    args = parser.parse_args(argv)
    print(make(Path(args.out), args.duration_s))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
