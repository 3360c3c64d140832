"""docs/reference/ is what the registries say: regenerated, it equals the committed pages."""
from __future__ import annotations

from support.paths import ROOT

from bench import reference
from bench.cli import build_parser, main
from bench.scenario.faults import FAULT_KINDS

COMMITTED = ROOT / "docs" / "reference"


def test_committed_reference_pages_are_the_generated_ones(tmp_path):
    written = {path.name: path.read_text(encoding="utf-8") for path in reference.write(tmp_path, build_parser())}
    assert sorted(written) == sorted([*reference.PAGES, reference.COMMANDS])
    for name, text in written.items():
        committed = COMMITTED / name
        assert committed.is_file(), f"{committed} is missing: run bench docs --write docs/reference"
        assert committed.read_text(encoding="utf-8") == text, \
            f"{committed} is stale: run bench docs --write docs/reference"


def test_every_fault_kind_and_command_has_its_entry():
    faults = reference.PAGES["faults.md"]()
    assert all(f"## `{kind}`" in faults for kind in FAULT_KINDS)
    commands = reference.commands(build_parser())
    for name in ("run", "sweep", "calibrate", "list", "docs"):
        assert f"## `bench {name}`" in commands


def test_check_names_a_stale_page_and_write_mends_it(tmp_path, capsys):
    assert main(["docs", "--write", str(tmp_path)]) == 0
    assert main(["docs", "--check", str(tmp_path)]) == 0
    (tmp_path / "metrics.md").write_text("old\n", encoding="utf-8")
    (tmp_path / "ids.md").unlink()
    capsys.readouterr()
    assert main(["docs", "--check", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "metrics.md: stale" in out and "ids.md: stale" in out and "faults.md" not in out
    assert main(["docs", "--write", str(tmp_path)]) == 0
    assert reference.stale(tmp_path, build_parser()) == []
