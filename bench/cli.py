"""``bench``: run scenarios, build the FMU, regenerate reports, decode CAN logs, benchmark.

Exit statuses of ``bench run``: 0 every bound passed, 1 a bound failed,
2 bad input (scenario, FMU, bus spec, options), 3 the run aborted
(controller crash or timeout, FMU error, interruption: SIGINT or SIGTERM; a second
one kills the controller at once and still writes summary.json).  ``bench sweep``:
0 every requirement holds, 1 one fails, 2 bad input, 3 the sweep could not
run (or was interrupted).
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
from dataclasses import replace
from pathlib import Path
from typing import Callable, Sequence

from . import __version__
from .errors import BadInput, BenchError, RunAborted
from .scenario.resolve import resolve_scenario, scenarios_dir


# ------------------------------------------------------------------ options
def thruster_numbers(text: str) -> tuple[int, ...]:
    """``--real-esc 1,3``: thruster numbers 1-4, each once."""
    try:
        numbers = tuple(int(part) for part in text.split(","))
    except ValueError:
        numbers = ()
    if not numbers or any(not 1 <= n <= 4 for n in numbers) or len(set(numbers)) != len(numbers):
        raise argparse.ArgumentTypeError(f"expected thruster numbers 1-4, each once, comma-separated "
                                         f"(e.g. 2 or 1,3), got {text!r}")
    return tuple(sorted(numbers))


# ------------------------------------------------------------------ commands
def cmd_run(args: argparse.Namespace) -> int:
    from .cosim.runner import RunOptions, prepare_out_dir, run_scenario
    from .scenario.setfile import load_with

    if len(args.scenario) > 1 or Path(args.scenario[0]).is_dir():
        return run_suite(args)
    scenario = load_with(resolve_scenario(args.scenario[0]), args.set_file, _overrides(args))
    if args.out:
        prepare_out_dir(Path(args.out), overwrite=args.overwrite)
    options = RunOptions(out_dir=Path(args.out) if args.out else None, controller=args.controller, bus=args.bus,
                         seed=args.seed, realtime=args.realtime, real_esc=args.real_esc,
                         progress=not args.quiet, fmu=Path(args.fmu) if args.fmu else None,
                         report=not args.no_report)
    return run_scenario(scenario, options).expected_status


def _overrides(args: argparse.Namespace) -> list[tuple[str, object]]:
    """``--set KEY=VALUE`` options, parsed (the values are checked when the scenario loads)."""
    from .scenario.overrides import parse_assignment

    try:
        sets = [parse_assignment(text) for text in args.set or ()]
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    profile = [("scenario.profile", args.profile)] if getattr(args, "profile", None) else []
    return profile + sets


def _set_file(args: argparse.Namespace, scenarios: Sequence[str | Path]) -> dict[str, object]:
    """``--set-file FILE``: its keys, checked against each of ``scenarios`` ({} without the option)."""
    from .scenario.setfile import check

    return check(scenarios, args.set_file) if args.set_file else {}


def run_suite(args: argparse.Namespace) -> int:
    """``bench run A.toml B.toml`` or ``bench run FOLDER``: a sweep with no variation."""
    from .sweep.runner import SweepOptions, run_sweep
    from .sweep.spec import suite

    if args.realtime or args.real_esc:
        raise BadInput("--realtime and --real-esc take one scenario, not a suite")
    paths = []
    for name in args.scenario:
        path = resolve_scenario(name)
        paths += sorted(path.glob("*.toml")) if path.is_dir() else [path]
    if not paths:
        raise BadInput(f"{' '.join(args.scenario)}: expected scenario files (a folder with *.toml files)")
    fixed = _set_file(args, paths)
    fixed.update((key, value) for key, value in (("run.controller", args.controller), ("run.bus", args.bus),
                                                 ("scenario.seed", args.seed)) if value is not None)
    fixed.update(_overrides(args))
    options = SweepOptions(out_dir=Path(args.out) if args.out else None, workers=args.workers,
                           fmu=Path(args.fmu) if args.fmu else None, progress=not args.quiet)
    return run_sweep(suite(paths, fixed=fixed), options).exit_status


def cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep.runner import SweepOptions, run_sweep
    from .sweep.spec import load as load_sweep

    sweep = load_sweep(args.sweep)
    if args.set_file:                   # under the sweep's own [set], [grid] and [vary]
        sweep = replace(sweep, fixed={**_set_file(args, sweep.scenarios), **sweep.fixed})
    options = SweepOptions(out_dir=Path(args.out) if args.out else None, workers=args.workers, cluster=args.cluster,
                           resume=args.resume, fmu=Path(args.fmu) if args.fmu else None, progress=not args.quiet)
    return run_sweep(sweep, options).exit_status


def cmd_calibrate(args: argparse.Namespace) -> int:
    from .calibration import paper, trust
    from .calibrate.run import CalibrationOptions, calibrate, record, recorded
    from .sweep.runner import SweepOptions

    if args.record is not None and not args.tables:
        raise BadInput("--record: expected --tables DIR... (the calibrations to record)")
    if args.tables:
        folders = [Path(f) for f in args.tables]
        status, text = recorded(folders)
        print(text)
        if args.record is not None:
            path = record(folders, Path(args.record) if args.record else None)
            objects = trust.load_record(path)["objects"]
            print(f"recorded: {path}")
            for obj in paper.OBJECTS:
                entry = objects.get(obj)
                where = (", ".join(entry.get("folders") or ["(its folders not recorded)"]) if entry
                         else "none (not calibrated as it is now)")
                print(f"  {obj}: {where}")
        return status
    if args.seeds < 1:
        raise BadInput(f"--seeds {args.seeds}: expected a number of seeds >= 1")
    if args.first_seed < 0:
        raise BadInput(f"--first-seed {args.first_seed}: expected a seed >= 0")
    sweep = SweepOptions(out_dir=Path(args.out) if args.out else None, workers=args.workers, cluster=args.cluster,
                         resume=args.resume, fmu=Path(args.fmu) if args.fmu else None, progress=not args.quiet)
    fixed = _set_file(args, [resolve_scenario(name) for name in args.objects])
    fixed.update((k, v) for k, v in _overrides(args) if k != "scenario.profile")
    status, out, text = calibrate(CalibrationOptions(seeds=args.seeds, first_seed=args.first_seed,
                                                     profile=args.profile, sweep=sweep,
                                                     objects=tuple(args.objects), fixed=fixed))
    print(text)
    print(f"calibration: {out / 'calibration.md'}")
    if not fixed and args.profile == "pool" and args.seeds >= trust.MIN_SEEDS:
        print(f"to make it what runs of the procedures report: bench calibrate --tables {out} --record")
    return status


def cmd_compare(args: argparse.Namespace) -> int:
    from .compare import CompareOptions, compare_log, table

    outcome = compare_log(args.log, CompareOptions(
        scenario=args.scenario, set_file=args.set_file, seeds=args.seeds, nodes=args.nodes,
        out_dir=Path(args.out) if args.out else None, workers=args.workers, fmu=Path(args.fmu) if args.fmu else None,
        progress=not args.quiet))
    print(table(outcome.doc))
    print(f"compare: {outcome.out_dir / 'compare.json'}  report: {outcome.out_dir / 'report.html'}")
    return outcome.exit_status


def cmd_list(args: argparse.Namespace) -> int:
    from .scenario.loader import key_reference, load

    if args.keys:
        print("\n".join(key_reference()))
        return 0
    root = scenarios_dir()
    for path in sorted(root.rglob("*.toml")):
        s = load(path)
        name = path.relative_to(root).with_suffix("").as_posix()
        expect = "" if s.info.expect == "pass" else f"  (expect {s.info.expect})"
        print(f"{name:28s} {s.info.duration_s:6.0f} s  {len(s.bounds):2d} bounds  {s.info.description}{expect}")
    return 0


def cmd_build(args: argparse.Namespace) -> int:
    from .fmu import build

    path = build(Path(args.out) if args.out else None, force=args.force, fmi_version=args.fmi)
    print(path)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from .report import write_report

    for path in write_report(Path(args.dir)):
        print(path)
    return 0


def cmd_decode(args: argparse.Namespace) -> int:
    from .canbus.log import LogFilter, decode_command

    try:
        keep = LogFilter(tuple(args.type or ()), tuple(args.node or ()))
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    try:
        return decode_command(Path(args.log), keep=keep, json_lines=args.json)
    except (FileNotFoundError, ValueError) as exc:
        raise BadInput(f"{args.log}: {exc}") from None
    except BrokenPipeError:            # bench decode LOG | head
        sys.stderr.close()
        return 0


def cmd_docs(args: argparse.Namespace) -> int:
    from . import reference

    if args.check:
        stale = reference.stale(Path(args.check), build_parser())
        for name in stale:
            print(f"{Path(args.check) / name}: stale; run bench docs --write {args.check}")
        return 1 if stale else 0
    if args.write:
        for path in reference.write(Path(args.write), build_parser()):
            print(path)
        return 0
    print("\n".join([*reference.PAGES, reference.COMMANDS]))
    return 0


def cmd_judge(args: argparse.Namespace) -> int:
    from .recorded.command import judge_log
    from .recorded.nodes import NodeMap
    from .scenario.loader import load

    scenario = load(resolve_scenario(args.scenario), overrides=_overrides(args))
    nodes = NodeMap.load(args.nodes) if args.nodes else NodeMap.default()
    return judge_log(args.log, scenario, nodes=nodes, out=args.out, overwrite=args.overwrite).status


def cmd_esc_check(args: argparse.Namespace) -> int:
    from .canbus.bus import BusSpec
    from .hil.esc_check import run_check

    try:
        spec = BusSpec.parse(args.bus)
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    if run_check(spec, args.thrusters, confirm=args.confirm, stream=sys.stdout) < 0:
        raise BadInput("esc-check spins real propellers (props in water, hands clear): nothing was sent; "
                       "add --confirm to run the profile above")
    return 0


def cmd_benchmark(args: argparse.Namespace) -> int:
    from .benchmarks import BENCHMARKS, DEFAULT

    unknown = [name for name in args.which if name not in BENCHMARKS]
    if unknown:
        raise BadInput(f"benchmark {unknown[0]!r}: expected one of {', '.join(BENCHMARKS)}")
    for name in args.which or DEFAULT:
        BENCHMARKS[name]()
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bench", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"udrobot-bench {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario (lockstep co-simulation) and check its bounds")
    run.add_argument("scenario", nargs="+", help="scenario file, or the name of a shipped one (ball, bottle, plant); "
                     "several, or a folder: a suite")
    run.add_argument("--out", help="run directory (default runs/<scenario>-<time>)")
    run.add_argument("--overwrite", action="store_true", help="clear --out first if it is not empty (else refused)")
    run.add_argument("--controller", help="controller command line, 'default' or 'none' (overrides the scenario)")
    run.add_argument("--bus", help="bus spec, e.g. udp_multicast (a fresh local group, hop_limit=0), socketcan:vcan0, "
                     "config (overrides the scenario)")
    run.add_argument("--seed", type=int, help="random seed (overrides the scenario)")
    run.add_argument("--profile", choices=("pool", "ideal"),
                     help="pool: the scenario's [pool.*] models (default); ideal: all of them off")
    run.add_argument("--realtime", action="store_true", help="pace the loop by the wall clock (hardware in the loop)")
    run.add_argument("--real-esc", nargs="?", const=(1, 2, 3, 4), default=(), type=thruster_numbers, metavar="N,N",
                     help="real ESCs on the bus for these thrusters (1-4, e.g. 2 or 1,3; alone: all four); "
                     "rotor speeds from their esc.Status, in real time")
    run.add_argument("--fmu", help="plant FMU to use (default: build fmus/UDrobot for this machine)")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    run.add_argument("--no-report", action="store_true", help="no plots and no report.html (summary.json and "
                     "junit.xml only; bench report DIR makes them later)")
    run.add_argument("--set", action="append", metavar="KEY=VALUE",
                     help="set a scenario key by dotted path, TOML value (scenario.duration_s=30, "
                          "pilot.carry_depths_m=[1.0]); repeatable; see bench list --keys")
    run.add_argument("--set-file", metavar="FILE", help="a TOML of scenario keys ([plant] K_qw = 13.1, "
                     "[pool.mass] buoyancy_N = 4.2; e.g. bench identify's identified.toml), before any --set")
    run.add_argument("--workers", type=int, help="a suite: runs at once (default: one per core)")
    run.set_defaults(func=cmd_run)

    sweep = sub.add_parser("sweep", help="run a sweep file (suites, grids, Monte Carlo) and judge its requirements")
    sweep.add_argument("sweep", help="sweep file (TOML), e.g. sweeps/smoke.toml")
    sweep.add_argument("--workers", type=int, help="runs at once (default: one per core)")
    sweep.add_argument("--cluster", help="'local' (a Dask LocalCluster on 127.0.0.1) or tcp://HOST:PORT "
                       "of a Dask scheduler")
    sweep.add_argument("--out", help="sweep directory (default runs/sweep-<name>-<time>)")
    sweep.add_argument("--resume", action="store_true", help="finish the sweep in --out: skip its complete runs")
    sweep.add_argument("--fmu", help="plant FMU to use (default: build fmus/UDrobot for this machine)")
    sweep.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    sweep.add_argument("--set-file", metavar="FILE", help="a TOML of scenario keys set in every run, under the "
                       "sweep's [set], [grid] and [vary]")
    sweep.set_defaults(func=cmd_sweep)

    cal = sub.add_parser("calibrate", help="ball, bottle and plant over N seeds against the paper's Section 6 "
                         "(the 12 RMS cells and the described behaviours)")
    cal.add_argument("--seeds", type=int, default=10, help="seeds per object (1..N, default 10)")
    cal.add_argument("--first-seed", type=int, default=1, help="the first seed (default 1): --seeds 10 "
                     "--first-seed 11 runs seeds 11-20, to join with a first folder by --tables")
    cal.add_argument("--profile", choices=("pool", "ideal"), default="pool", help="which pool (default pool)")
    cal.add_argument("--objects", nargs="+", choices=("ball", "bottle", "plant"), default=["ball", "bottle", "plant"])
    cal.add_argument("--workers", type=int, help="runs at once (default: one per core)")
    cal.add_argument("--cluster", help="'local' (a Dask LocalCluster on 127.0.0.1) or tcp://HOST:PORT")
    cal.add_argument("--out", help="folder (default runs/sweep-calibration-<time>)")
    cal.add_argument("--resume", action="store_true", help="finish the calibration in --out")
    cal.add_argument("--fmu", help="plant FMU to use")
    cal.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    cal.add_argument("--set", action="append", metavar="KEY=VALUE", help="set a scenario key in every run")
    cal.add_argument("--set-file", metavar="FILE", help="a TOML of scenario keys set in every run, before any "
                     "--set (e.g. bench identify's identified.toml)")
    cal.add_argument("--tables", nargs="+", metavar="DIR", help="run nothing: print the tables of calibrations "
                     "already in these folders, joined (an object's seeds pooled over them) and judged anew")
    cal.add_argument("--record", nargs="?", const="", metavar="FILE", help="with --tables: write them as the "
                     "shipped procedures' calibration, which every run of them then reports on its RMS bounds "
                     "(default FILE: bench/calibration/shipped.json); refused unless the runs are of the "
                     "shipped scenarios as they are now")
    cal.set_defaults(func=cmd_calibrate)

    compare = sub.add_parser("compare", help="fly a recorded run's setpoints on the bench over seeds (the log pilot, "
                             "the controller in the loop) and set the bench's RMS errors and verdicts beside the log's")
    compare.add_argument("log", help="CAN log of the run (.log, .asc, .blf, .csv, optionally .gz)")
    compare.add_argument("--scenario", required=True, help="the procedure the log flew: a scenario file or name (ball)")
    compare.add_argument("--set-file", metavar="FILE", help="a TOML of scenario keys for the bench's robot "
                         "(e.g. bench identify's identified.toml)")
    compare.add_argument("--seeds", type=int, default=3, help="bench runs, seeds 1..N (default 3)")
    compare.add_argument("--nodes", metavar="FILE", help="a TOML mapping roles to the log's node ids")
    compare.add_argument("--out", help="folder (default runs/compare-<scenario>-<time>)")
    compare.add_argument("--workers", type=int, help="runs at once (default: one per core)")
    compare.add_argument("--fmu", help="plant FMU to use")
    compare.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    compare.set_defaults(func=cmd_compare)

    listing = sub.add_parser("list", help="list the shipped scenarios (the fault and profile ones too)")
    listing.add_argument("--keys", action="store_true", help="every scenario key with its type, unit and default")
    listing.set_defaults(func=cmd_list)

    build = sub.add_parser("build", help="compile the UDrobot FMU for this machine")
    build.add_argument("--out", help="where to put UDrobot.fmu")
    build.add_argument("--force", action="store_true", help="rebuild even if up to date")
    build.add_argument("--fmi", choices=("2.0", "3.0"), default="2.0", help="FMI version of the FMU (default 2.0)")
    build.set_defaults(func=cmd_build)

    report = sub.add_parser("report", help="regenerate plots, report.html and junit.xml of a run directory")
    report.add_argument("dir")
    report.set_defaults(func=cmd_report)

    decode = sub.add_parser("decode", help="print a CAN log (.log, .asc, .blf) as decoded DroneCAN messages")
    decode.add_argument("log")
    decode.add_argument("--type", action="append", metavar="TYPE",
                        help="only this message type: full name, its last part (RawCommand) or data type id; "
                             "repeatable")
    decode.add_argument("--node", action="append", metavar="NODE",
                        help="only messages from this source node: id or name (controller, esc1, ahrs...); repeatable")
    decode.add_argument("--json", action="store_true", help="one JSON object per message (JSON Lines)")
    decode.set_defaults(func=cmd_decode)

    docs = sub.add_parser("docs", help="generate the reference pages (scenario keys, metrics, faults, ids, "
                          "telemetry, commands) from the registries")
    where = docs.add_mutually_exclusive_group()
    where.add_argument("--write", metavar="DIR", help="write the pages into DIR (e.g. docs/reference)")
    where.add_argument("--check", metavar="DIR", help="exit 1 naming each page of DIR that is missing or stale")
    docs.set_defaults(func=cmd_docs)

    judge = sub.add_parser("judge", help="judge a recorded CAN log against a scenario's bounds (sensed signals), "
                           "as bench run judges a run")
    judge.add_argument("log", help="CAN log of the bus (.log candump, .asc, .blf, .csv, .trc)")
    judge.add_argument("--scenario", required=True, help="the procedure the log is a run of: file or shipped name")
    judge.add_argument("--nodes", metavar="FILE", help="TOML of role = node id (controller, esc1-4, gripper, ahrs, "
                       "depth, pilot) for a bus whose nodes have other ids than the bench's")
    judge.add_argument("--out", help="folder to write (default runs/judge-<scenario>-<time>)")
    judge.add_argument("--overwrite", action="store_true", help="replace --out if it is not empty (else refused)")
    judge.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="set a scenario key as the run had it (repeatable; as bench run --set)")
    judge.set_defaults(func=cmd_judge)

    check = sub.add_parser("esc-check", help="sweep real ESCs through a small command profile (real time) and "
                           "print commanded vs reported rpm against the T200 curve")
    check.add_argument("--bus", required=True, help="bus spec of the real ESCs, e.g. socketcan:can0")
    check.add_argument("--thrusters", type=thruster_numbers, default=(1, 2, 3, 4), metavar="N,N",
                       help="which ESCs (thruster numbers 1-4, default all)")
    check.add_argument("--confirm", action="store_true", help="really spin the propellers")
    check.set_defaults(func=cmd_esc_check)

    from .benchmarks import BENCHMARKS, DEFAULT

    bench = sub.add_parser("benchmark", help="print performance figures (" + ", ".join(BENCHMARKS) + ")")
    bench.add_argument("which", nargs="*", metavar="NAME",
                       help=f"which benchmarks, of {', '.join(BENCHMARKS)} (default: {', '.join(DEFAULT)})")
    bench.set_defaults(func=cmd_benchmark)

    from .recorded.commands import add_parsers, common_options     # replay, identify
    add_parsers(sub, common_options)
    return parser


class Interrupts:
    """SIGINT and SIGTERM.  The first ends the run: KeyboardInterrupt, so that the run tears down,
    writes summary.json and exits 3.  A later one never interrupts the teardown: it hurries it
    (the controller SIGKILLed at once instead of its grace after SIGTERM)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.count = 0

    def __call__(self, signum, frame) -> None:
        self.count += 1
        if self.count == 1:
            raise KeyboardInterrupt(f"signal {signum}")
        from .cosim.process import kill_children

        kill_children()
        print(f"bench: signal {signum} again: the controller killed now; still writing summary.json",
              file=sys.stderr, flush=True)

    def install(self) -> Callable[[], None]:
        """Handle the signals; returns a function that restores the previous handlers."""
        previous = {sig: signal.signal(sig, self) for sig in self.SIGNALS}
        return lambda: [signal.signal(sig, handler) for sig, handler in previous.items()]


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    restore = Interrupts().install()
    try:
        return args.func(args)
    except BenchError as exc:           # BadInput: 2, RunAborted: 3 (bench.errors)
        print(f"bench: error: {exc}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:           # before the run started or after its summary: exit 3 too
        print("bench: interrupted", file=sys.stderr)
        return RunAborted.exit_status
    except BrokenPipeError:             # bench list --keys | head: the reader stopped reading
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())   # no second error at exit
        return 0
    finally:
        restore()


if __name__ == "__main__":
    raise SystemExit(main())
