"""The code passes the project's lint configuration ([tool.ruff] in pyproject.toml): pyflakes
(unused or undefined names), pycodestyle errors and warnings, lines of at most 120 characters."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_ruff_finds_nothing():
    result = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "bench", "tests"], cwd=ROOT,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
