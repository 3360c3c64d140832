"""Where things are, for tests at any depth of tests/."""
from __future__ import annotations

from pathlib import Path

#: tests/
TESTS = Path(__file__).resolve().parent.parent
#: The top of the repository (bench/, scenarios/, fmus/, docs/).
ROOT = TESTS.parent
#: Data files of the tests (tests/data/).
DATA = TESTS / "data"
