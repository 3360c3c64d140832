"""Scenario files as pytest tests (entry point ``pytest11``: active once the bench is installed).

``pytest scenarios/`` (or the folders and files of the ``bench_scenarios`` ini option when
pytest is run without arguments) collects every TOML file with a ``[scenario]`` table as
one test; ``--bench-seeds 1,2,3`` makes one test per seed.  A test passes when the run's
verdict is the scenario's ``expect`` (``"pass"`` by default; a fault scenario says
``expect = "fail"``).  Each bound becomes JUnit properties (``--junitxml``): its value,
limit and unit; the run folder is a property too and is printed with a failure.
Runs are independent (each has its own bus), so ``pytest -n auto`` (pytest-xdist) works.

Nothing heavy is imported until a scenario test runs.
"""
from __future__ import annotations

import tomllib
from pathlib import Path

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("udrobot-bench", "udrobot-bench scenarios")
    group.addoption("--bench-seeds", default=None, metavar="N,N,...",
                    help="run every collected scenario once per seed (default: the scenario's seed)")
    group.addoption("--bench-set", action="append", default=[], metavar="KEY=VALUE",
                    help="set a key of every collected scenario, as bench run --set; repeatable")
    group.addoption("--bench-out", default=None, metavar="DIR",
                    help="where the run folders go (default: pytest's temporary directory)")
    parser.addini("bench_scenarios", "scenario files or folders to collect when pytest is run without arguments",
                  type="paths", default=[])


def pytest_configure(config: pytest.Config) -> None:
    extra = config.getini("bench_scenarios")
    if extra and config.args_source != pytest.Config.ArgsSource.ARGS:       # pytest run without arguments
        config.args[:] = [*config.args, *(str(p) for p in extra)]


def _is_scenario(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
        return False
    return isinstance(doc.get("scenario"), dict) and "sweep" not in doc


def pytest_collect_file(file_path: Path, parent: pytest.Collector):
    if file_path.suffix == ".toml" and _is_scenario(file_path):
        return ScenarioFile.from_parent(parent, path=file_path)
    return None


def _seeds(config: pytest.Config) -> list[int] | None:
    text = config.getoption("bench_seeds")
    if not text:
        return None
    try:
        return [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise pytest.UsageError(f"--bench-seeds {text!r}: expected seeds separated by commas, e.g. 1,2,3") from None


class ScenarioFile(pytest.File):
    """One scenario file: one item, or one per seed."""

    def collect(self):
        from .errors import BadInput
        from .scenario.loader import load
        from .scenario.overrides import parse_assignment

        try:
            overrides = [parse_assignment(t) for t in self.config.getoption("bench_set")]
            scenario = load(self.path, overrides=overrides)
        except (BadInput, ValueError) as exc:
            raise self.CollectError(str(exc)) from None
        seeds = _seeds(self.config)
        if seeds is None:
            yield ScenarioItem.from_parent(self, name=scenario.name, scenario=scenario)
        else:
            for seed in seeds:
                yield ScenarioItem.from_parent(self, name=f"{scenario.name}[seed={seed}]",
                                               scenario=scenario.with_seed(seed))


class ScenarioFailure(Exception):
    """The verdict of a run was not the scenario's ``expect``."""


class ScenarioItem(pytest.Item):
    def __init__(self, *, scenario, **kwargs):
        super().__init__(**kwargs)
        self.scenario = scenario
        self.out_dir: Path | None = None

    def _out_dir(self) -> Path:
        base = self.config.getoption("bench_out")
        safe = self.name.replace("[", "-").replace("]", "").replace("=", "")
        if base:
            out = Path(base) / f"{self.path.stem}-{safe}"
            out.mkdir(parents=True, exist_ok=True)
            return out
        return self.config._tmp_path_factory.mktemp(safe, numbered=True)

    def runtest(self) -> None:
        from .api import run

        self.out_dir = self._out_dir()
        result = run(self.scenario, out=self.out_dir)
        self.user_properties.append(("run_dir", str(self.out_dir)))
        self.user_properties.append(("verdict", result.verdict))
        self.user_properties.append(("seed", result.summary["seed"]))
        for b in result.bounds:
            self.user_properties += [(f"{b['name']}.value", b["value"]), (f"{b['name']}.limit", b["limit"]),
                                     (f"{b['name']}.unit", b["unit"]), (f"{b['name']}.passed", b["passed"])]
        self.add_report_section("call", "bench", f"run folder: {self.out_dir}\n" + _table(result.summary))
        if not result.as_expected:
            raise ScenarioFailure(result)

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, ScenarioFailure):
            summary = excinfo.value.args[0].summary
            why = f"error: {summary['error']}\n" if summary.get("error") else ""
            return (f"verdict {summary['verdict']}, expected {summary.get('expect', 'pass')}\n{why}"
                    f"{_table(summary)}\nrun folder: {self.out_dir}")
        return super().repr_failure(excinfo, style=style)

    def reportinfo(self):
        return self.path, None, f"scenario {self.name}"


def _table(summary: dict) -> str:
    import io

    from .cosim.runner import print_table

    stream = io.StringIO()
    print_table(summary, None, stream)
    return stream.getvalue()
