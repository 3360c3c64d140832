"""``bench replay`` and ``bench identify``: the commands on top of :mod:`.replay` and :mod:`.identify`.

Both read the logs and check every input (the scenario, ``--set-file``, ``--set``, the keys) before
anything is computed, compute everything, and only then write ``--out``: bad input exits 2 naming
the file and the key, and nothing is half-written.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..errors import BadInput


def _document(args: argparse.Namespace):
    """(the scenario document with --set-file then --set applied, its path, the validated scenario)."""
    from ..scenario.loader import read_document
    from ..scenario.overrides import apply as apply_overrides, parse_assignment
    from ..scenario.resolve import resolve_scenario
    from ..scenario.setfile import load_set_file, load_with

    path = resolve_scenario(args.scenario)
    keys = load_set_file(args.set_file) if args.set_file else {}
    try:
        overrides = [parse_assignment(text) for text in args.set or ()]
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    scenario = load_with(path, args.set_file, overrides, keys=keys if args.set_file else None)
    doc = apply_overrides(read_document(path), [*keys.items(), *overrides], str(path))
    return doc, path, scenario


def _recording(log: str, scenario, nodes):
    from .. import params as robot_params
    from .recording import from_telemetry, load_telemetry

    tel = load_telemetry(log, nodes)
    power = scenario.pool.get("power")
    esc = robot_params.load().values("esc")
    return from_telemetry(tel, esc, (power, esc) if power is not None else None)


def _out(args: argparse.Namespace, kind: str, log: str) -> Path:
    from ..cosim.runner import open_out_dir, prepare_out_dir

    if args.out:
        out = Path(args.out)
        prepare_out_dir(out, overwrite=args.overwrite)
        return open_out_dir(out)
    return open_out_dir(Path("runs") / f"{kind}-{Path(log).stem}-{time.strftime('%Y%m%d-%H%M%S')}", explicit=False)


def _horizon(args: argparse.Namespace) -> float:
    if not args.horizon > 0:
        raise BadInput(f"--horizon {args.horizon}: expected a positive number of seconds")
    return float(args.horizon)


def replay_command(args: argparse.Namespace) -> int:
    from .outputs import write_replay
    from .replay import Replay

    _, path, scenario = _document(args)
    horizon = _horizon(args)
    rec = _recording(args.log, scenario, args.nodes)
    prediction = Replay(scenario, horizon, args.fmu).predict(rec)
    out = _out(args, "replay", args.log)
    doc = write_replay(out, prediction, horizon, str(path))
    print(f"{'signal':10s} {'residual RMS':>14s}")
    for name, value in doc["residual_rms"].items():
        print(f"{name:10s} {value:14.5g}")
    print(f"replay: {len(doc['segments'])} segments of {horizon:g} s, rotor speeds from {doc['rotor_speeds']}; "
          f"report: {out / 'report.html'}")
    return 0


def identify_command(args: argparse.Namespace) -> int:
    from ..fmu import ensure_built
    from ..sweep.engines import engine
    from .identify import Problem, identified_toml, identify
    from .keys import fit_keys
    from .outputs import write_identify

    doc, path, scenario = _document(args)
    keys = fit_keys(scenario, args.fit)
    horizon = _horizon(args)
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers {args.workers}: expected at least 1")
    recordings = tuple(_recording(log, scenario, args.nodes) for log in args.log)
    fmu = str(args.fmu) if args.fmu else str(ensure_built())
    problem = Problem(recordings, doc, str(path), tuple(k.key for k in keys), horizon, fmu)
    workers = args.workers or 2
    with engine(args.cluster, workers) as pool:
        result = identify(problem, keys, pool, max_evaluations=args.max_evaluations)
    out = _out(args, "identify", args.log[0])
    write_identify(out, result, identified_toml(result))
    for key, p in result["parameters"].items():
        if p["identifiable"]:
            print(f"{key:28s} {p['value']:12.6g}  95 % [{p['ci95'][0]:.6g}, {p['ci95'][1]:.6g}] {p['unit']}"
                  f"   (was {p['initial']:.6g})")
        else:
            print(f"{key:28s} not identifiable: {p['reason']}")
    opt = result["optimizer"]
    print(f"identify: {opt['evaluations']} evaluations, {opt['fmu_steps']} FMU steps, {opt['wall_time_s']:.1f} s; "
          f"{out / 'identify.json'}")
    return 0


def add_parsers(sub, common) -> None:
    """The ``replay`` and ``identify`` subcommands (``common``: adds --set, --set-file, --nodes, --out ...)."""
    replay = sub.add_parser("replay", help="drive the plant open loop with a recorded log; residuals per signal")
    replay.add_argument("log", help="a CAN log (.log, .asc, .blf, .csv) or a run's telemetry.csv")
    common(replay)
    replay.set_defaults(func=replay_command)

    ident = sub.add_parser("identify", help="fit [plant] and [pool.*] keys to recorded logs (least squares)")
    ident.add_argument("log", nargs="+", help="one or more logs (of any procedure of the scenario)")
    ident.add_argument("--fit", action="append", required=True, metavar="KEY",
                       help="a numeric scenario key to fit, e.g. pool.mass.buoyancy_N (repeatable)")
    ident.add_argument("--workers", type=int, default=None, help="local worker processes (default 2)")
    ident.add_argument("--cluster", default=None, metavar="ADDRESS",
                       help="a Dask scheduler (tcp://HOST:PORT) or 'local'")
    ident.add_argument("--max-evaluations", type=int, default=40, help="the optimiser's budget of evaluations")
    common(ident)
    ident.set_defaults(func=identify_command)


def common_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", required=True, help="the scenario the log flew (a file or a shipped name)")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE", help="set a scenario key (repeatable)")
    parser.add_argument("--set-file", default=None, metavar="FILE", help="a TOML of scenario keys, before --set")
    parser.add_argument("--horizon", type=float, default=2.0, metavar="SECONDS",
                        help="restart the state from the sensors every SECONDS (default 2)")
    parser.add_argument("--nodes", default=None, metavar="FILE", help="role-to-node-id map of a CAN log")
    parser.add_argument("--fmu", default=None, help="the plant FMU (default: the bench's own)")
    parser.add_argument("--out", default=None, metavar="DIR", help="where to write (default runs/<kind>-<log>-<time>)")
    parser.add_argument("--overwrite", action="store_true", help="clear a non-empty --out first")
