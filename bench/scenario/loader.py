"""Scenario files (TOML): the object, the pool, the pilot's procedure, faults and bounds.

``load(path)`` returns a frozen :class:`Scenario` or raises
:class:`~bench.scenario.schema.ScenarioError` naming the file, the key and what
was expected.  Every section is declared once, as a dataclass with its rules.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Iterable, Mapping

from .. import params as robot_params
from ..metrics import metric_reference
from ..tomlwrite import value as toml_value
from .bounds import Bound, parse_bound
from .faults import Fault, parse_fault
from .overrides import apply as apply_overrides, blame_override
from .pilot import Pilot
from .pool import PROFILES, Pool, parse_pool
from .profile import Profile, parse_profile
from .schema import ScenarioError, check_value, parse, parse_list, rule

POOL_LENGTH_M = 4.0   # x extent of the pool, centred on the origin (paper, Section 5)
POOL_WIDTH_M = 2.0    # y extent


@dataclass(frozen=True)
class Info:
    name: str = field(metadata=rule(str))
    duration_s: float = field(metadata=rule(float, "s", minimum=1.0, maximum=7200.0, doc=(
        "how long the run lasts; with end_when_done_s, the longest the procedure may take")))
    description: str = field(default="", metadata=rule(str))
    seed: int = field(default=0, metadata=rule(int, minimum=0))
    step_s: float = field(default=0.01, metadata=rule(float, "s", minimum=0.001, maximum=0.1))
    end_when_done_s: float | None = field(default=None, metadata=rule(float, "s", minimum=0.0, doc=(
        "end the run this long after the grasp procedure is over (the pilot has released the object and "
        "watched it fall), as a test in the pool ends; unset: the run lasts duration_s")))
    require_last_stage: bool | None = field(default=None, metadata=rule(bool, doc=(
        "add the bound 'reached the last stage' (stages_reached >= 4 for the grasp procedure, >= 2 for a "
        "profile); default: true for a profile, false for the grasp procedure")))
    expect: str = field(default="pass", metadata=rule(str, choices=("pass", "fail", "error"),
                                                      doc="the verdict this scenario should give "
                                                          "(a fault scenario: fail)"))
    profile: str = field(default="pool", metadata=rule(str, choices=PROFILES, doc=(
        "which pool: 'pool' uses the [pool.*] models the scenario declares (the calibrated pool), "
        "'ideal' switches them all off (controller regression tests); bench run --profile")))


@dataclass(frozen=True)
class Run:
    """How the run is wired: bus, controller process, and the timing of the controller contract.

    ``controller`` is the whole command line (the bench appends exactly ``--bus SPEC``):
    the shipped controller with another configuration is e.g.
    ``"udrobot-controller --config gains.toml"``.  ``sensor_timeout_s`` is the failsafe
    timeout the contract (docs/controller.md) requires of any controller; the default is
    the shipped controller's.
    """

    bus: str = field(default="udp_multicast", metadata=rule(str))   # hop_limit=0 enforced by BusSpec
    controller: str = field(default="default", metadata=rule(str, doc="'default', 'none' or a command line"))
    sensor_timeout_s: float = field(default=0.5, metadata=rule(float, "s", minimum=0.01, maximum=60.0))
    lockstep_timeout_s: float = field(default=5.0, metadata=rule(float, "s", minimum=0.05, maximum=600.0))
    startup_timeout_s: float = field(default=30.0, metadata=rule(float, "s", minimum=0.1, maximum=600.0))
    real_esc: bool = field(default=False, metadata=rule(bool, doc="true: all four ESCs are real hardware"))
    esc_timeout_s: float = field(default=0.3, metadata=rule(float, "s", minimum=0.01, maximum=60.0,
                                                            doc="a real ESC silent this long (wall clock) "
                                                                "ends the run"))
    controller_log_max_bytes: int = field(default=64 * 2**20, metadata=rule(int, "B", minimum=1024))


@dataclass(frozen=True)
class Start:
    x_m: float = field(default=0.0, metadata=rule(float, "m"))
    y_m: float = field(default=0.0, metadata=rule(float, "m"))
    depth_m: float = field(default=0.05, metadata=rule(float, "m", minimum=0.0))
    yaw_rad: float = field(default=0.0, metadata=rule(float, "rad", minimum=-math.pi, maximum=math.pi))


@dataclass(frozen=True)
class Object:
    """An object of Table 1, lying on the pool floor."""

    name: str = field(metadata=rule(str))
    mass_kg: float = field(metadata=rule(float, "kg", minimum=0.0, exclusive_minimum=True))
    volume_m3: float = field(metadata=rule(float, "m3", minimum=0.0, exclusive_minimum=True))
    x_m: float = field(metadata=rule(float, "m"))
    y_m: float = field(metadata=rule(float, "m"))
    height_m: float = field(default=0.06, metadata=rule(float, "m", minimum=0.0, exclusive_minimum=True))
    added_mass_kg: float = field(default=0.0, metadata=rule(float, "kg", minimum=0.0))
    drag_Kq: float = field(default=0.0, metadata=rule(float, "N.s2/m2", minimum=0.0))
    hang_m: float = field(default=0.0, metadata=rule(float, "m", minimum=0.0,
                                                     doc="centre of the held object below the grasp point"))
    capture_radius_m: float = field(default=0.05, metadata=rule(float, "m", minimum=0.0, exclusive_minimum=True))
    width_m: float = field(default=0.0, metadata=rule(float, "m", minimum=0.0, doc=(
        "horizontal extent (diameter) of the object under the thrusters' jets ([pool.jets]); 0: too small to "
        "cross a jet")))


@dataclass(frozen=True)
class Sensors:
    ahrs_rate_hz: float = field(default=100.0, metadata=rule(float, "Hz", minimum=1.0))
    depth_rate_hz: float = field(default=50.0, metadata=rule(float, "Hz", minimum=1.0))
    noise_scale: float = field(default=1.0, metadata=rule(float, "1", minimum=0.0, maximum=100.0))
    gyro_bias_radps: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0),
                                                        metadata=rule("vector", "rad/s", length=3))


@dataclass(frozen=True)
class Scenario:
    """A loaded, validated scenario file."""

    path: Path
    info: Info
    run: Run
    start: Start
    object: Object
    sensors: Sensors
    pilot: Pilot
    plant: Mapping[str, float]       # FMU parameter overrides (names of bench/udrobot.toml [plant])
    faults: tuple[Fault, ...]
    bounds: tuple[Bound, ...]
    profile: Profile | None = None   # the references of [pilot] kind = "profile"
    pool: Pool = Pool()              # the [pool.*] models and the profile of [scenario].profile

    @property
    def last_stage(self) -> int:
        """The stage the procedure ends in: 4 for the grasp procedure, 2 (holding the last point) for a profile."""
        return PROFILE_LAST_STAGE if self.pilot.kind == "profile" else 4

    @property
    def name(self) -> str:
        return self.info.name

    @property
    def floor_depth_m(self) -> float:
        return self.plant.get("floor_depth", robot_params.load().plant["floor_depth"].value)

    def with_seed(self, seed: int) -> "Scenario":
        return replace(self, info=replace(self.info, seed=seed))


SECTIONS = ("scenario", "run", "start", "object", "sensors", "pilot", "profile", "pool", "plant", "faults",
            "bounds")
PROFILE_LAST_STAGE = 2      # a profile pilot: stage 1 following the points, stage 2 from the last point on
#: The object of a profile scenario without [object]: a pebble in a corner of the floor, never in the way.
NO_OBJECT = {"name": "none", "mass_kg": 1e-6, "volume_m3": 1e-9, "x_m": 1.9, "y_m": 0.9}
LAST_STAGE_BOUND = "reached the last stage"
POSITIVE_PLANT = {"m", "volume", "Ixx", "Iyy", "Izz", "rho", "g", "height", "floor_depth", "floor_k", "K_f", "K_r"}


def key_reference() -> list[str]:
    """``bench list --keys``: every key of every section, with its type, unit, default and meaning."""
    from .pool import MODELS
    from .profile import ProfilePoint

    sections = {"scenario": Info, "run": Run, "start": Start, "object": Object, "sensors": Sensors, "pilot": Pilot,
                "profile": Profile}
    lines = []
    for section, cls in sections.items():
        lines += [f"[{section}]", *field_lines(cls)]
    lines += ["[profile.points (each point, or each row of the CSV)]",
              *field_lines(ProfilePoint, unset="(keeps the previous point's)")]
    lines += ["  [object] may be left out with [pilot] kind = \"profile\" (a 1 mg pebble in a corner of the floor)",
              "[plant]", "  any parameter of bench/udrobot.toml [plant], e.g. floor_depth = 1.8",
              "[[faults]]", "  kind, start_s, ... (the fault kinds: docs/reference/faults.md)"]
    for name, cls in sorted(MODELS.items()):
        lines += [f"[pool.{name}]   # {(cls.__doc__ or '').strip().splitlines()[0] if cls.__doc__ else ''}",
                  *field_lines(cls)]
    lines += ["[[bounds]]", "  name, metric, unit, max | min | range, and params = { the metric's parameters }",
              *metric_reference()]
    return lines


def field_lines(cls: type, unset: str = "(unset)") -> list[str]:
    """One line per declared key of the section class ``cls`` (a dataclass whose fields carry a ``rule``):
    ``  name = default   what it takes  # doc``; ``unset`` for a key whose default is None."""
    import dataclasses

    lines = []
    for f in dataclasses.fields(cls):
        r = f.metadata.get("rule")
        if r is None:
            continue
        default = ("(required)" if f.default is dataclasses.MISSING else unset if f.default is None
                   else f"= {toml_value(f.default, short=True)}")
        lines.append(f"  {f.name} {default}   {r.describe()}" + (f"  # {r.doc}" if r.doc else ""))
    return lines


def _plant_overrides(table: Any, path: Path, known: Mapping[str, Any]) -> Mapping[str, float]:
    if not isinstance(table, Mapping):
        raise ScenarioError(path, "[plant]", "a table of FMU parameter overrides", table)
    out = {}
    for name, value in table.items():
        if name not in known:
            raise ScenarioError(path, f"[plant].{name}", "a parameter of bench/udrobot.toml [plant] (unknown key)")
        unit = known[name].unit
        positive = name in POSITIVE_PLANT
        r = rule(float, unit, minimum=0.0 if positive else None, exclusive_minimum=positive)["rule"]
        out[name] = check_value(value, r, path, f"[plant].{name}")
    return MappingProxyType(out)


def read_document(path: str | Path) -> dict[str, Any]:
    """The parsed TOML of the file at ``path``, not validated (ScenarioError if unreadable)."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        from .resolve import did_you_mean
        raise ScenarioError(path, "(file)", "an existing scenario file" + did_you_mean(path)) from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError(path, "(file)", f"valid TOML ({exc})") from None
    except OSError as exc:
        raise ScenarioError(path, "(file)", f"a readable file ({exc.strerror})") from None


def load(path: str | Path, metric_units: Mapping[str, str] | None = None,
         overrides: Mapping[str, Any] | Iterable[tuple[str, Any]] = ()) -> Scenario:
    """Read, validate and return the scenario at ``path``.

    ``overrides`` set keys by dotted path before validation (``{"scenario.duration_s": 30}``,
    as ``bench run --set``); a wrong value is reported like one in the file.
    """
    doc = read_document(path)
    if not overrides:
        return from_document(doc, path, metric_units)
    items = list(overrides.items() if isinstance(overrides, Mapping) else overrides)
    try:
        return from_document(apply_overrides(doc, items, str(path)), path, metric_units)
    except ScenarioError as exc:
        raise blame_override(exc, items, path) from None


def from_document(doc: Mapping[str, Any], path: str | Path, metric_units: Mapping[str, str] | None = None) -> Scenario:
    """Validate a parsed scenario document; ``path`` names it in errors (and locates its relative files)."""
    path = Path(path)
    unknown = sorted(set(doc) - set(SECTIONS))
    if unknown:
        raise ScenarioError(path, f"[{unknown[0]}]",
                            "one of the sections " + ", ".join(SECTIONS) + " (unknown section)")
    metric_parameters = None
    if metric_units is None:
        from ..metrics import metric_units as registered_units, parameters as metric_parameters
        metric_units = registered_units()
    known = robot_params.load().plant
    pilot = parse(Pilot, doc.get("pilot", {}), path, "[pilot]")
    if pilot.kind == "profile" and "profile" not in doc:
        raise ScenarioError(path, "[profile]", 'a [profile] section with points or csv ([pilot] kind = "profile")')
    if pilot.kind != "profile" and "profile" in doc:
        raise ScenarioError(path, "[pilot].kind", '"profile" (the scenario has a [profile] section)', pilot.kind)
    _check_log_pilot(pilot, path)
    object_table = doc.get("object", NO_OBJECT if pilot.kind == "profile" else {})
    bounds = parse_list(Bound, doc.get("bounds"), path, "[[bounds]]",
                        build=lambda t, k: parse_bound(t, str(path), k, metric_units, metric_parameters))
    info = parse(Info, doc.get("scenario", {}), path, "[scenario]")
    if info.require_last_stage or (info.require_last_stage is None and pilot.kind == "profile"):
        last = PROFILE_LAST_STAGE if pilot.kind == "profile" else 4
        bounds += (parse_bound({"name": LAST_STAGE_BOUND, "metric": "stages_reached", "unit": "1", "min": last,
                                "doc": "built in: the procedure got to its last stage"},
                               str(path), "[scenario].require_last_stage", metric_units, metric_parameters),)
    scenario = Scenario(
        path=path,
        info=info,
        run=parse(Run, doc.get("run", {}), path, "[run]"),
        start=parse(Start, doc.get("start", {}), path, "[start]"),
        object=parse(Object, object_table, path, "[object]"),
        sensors=parse(Sensors, doc.get("sensors", {}), path, "[sensors]"),
        pilot=pilot,
        plant=_plant_overrides(doc.get("plant", {}), path, known),
        faults=parse_list(Fault, doc.get("faults"), path, "[[faults]]", build=lambda t, k: parse_fault(t, path, k)),
        bounds=bounds,
        profile=parse_profile(doc["profile"], path) if "profile" in doc else None,
        pool=parse_pool(doc.get("pool", {}), path, info.profile),
    )
    _check_consistency(scenario)
    return scenario


def _check_log_pilot(pilot: Pilot, path: Path) -> None:
    """``[pilot] kind = "log"`` names an existing log (and nodes file); the other kinds name none."""
    if pilot.kind != "log":
        for key in ("log", "nodes"):
            if getattr(pilot, key):
                raise ScenarioError(path, "[pilot].kind", f'"log" (the scenario sets [pilot].{key})', pilot.kind)
        return
    if not pilot.log:
        raise ScenarioError(path, "[pilot].log", 'the recorded run to replay ([pilot] kind = "log"): a CAN log or '
                            "a telemetry.csv, relative to the scenario file")
    for key in ("log", "nodes"):
        name = getattr(pilot, key)
        if name and not (path.parent / name).is_file():
            raise ScenarioError(path, f"[pilot].{key}", f"an existing file (relative to the scenario: "
                                f"{path.parent / name})", name)


def _inside_pool(path: Path, key: str, x: float, y: float) -> None:
    if abs(x) > POOL_LENGTH_M / 2:
        raise ScenarioError(path, f"{key}.x_m", f"a position inside the pool (|x| <= {POOL_LENGTH_M / 2:g} m)", x)
    if abs(y) > POOL_WIDTH_M / 2:
        raise ScenarioError(path, f"{key}.y_m", f"a position inside the pool (|y| <= {POOL_WIDTH_M / 2:g} m)", y)


def _check_consistency(s: Scenario) -> None:
    """Rules that span keys: positions inside the pool, depths above the floor, rates vs step."""
    p, floor = s.path, s.floor_depth_m
    _inside_pool(p, "[start]", s.start.x_m, s.start.y_m)
    _inside_pool(p, "[object]", s.object.x_m, s.object.y_m)
    _inside_pool(p, "[pilot].release", s.pilot.release_x_m, s.pilot.release_y_m)
    if s.start.depth_m >= floor:
        raise ScenarioError(p, "[start].depth_m", f"a depth above the floor (< {floor:g} m)", s.start.depth_m)
    if s.object.height_m >= floor:
        raise ScenarioError(p, "[object].height_m", f"an object that fits below the surface (< {floor:g} m)",
                            s.object.height_m)
    for i, depth in enumerate(s.pilot.carry_depths_m):
        if depth >= floor:
            raise ScenarioError(p, f"[pilot].carry_depths_m[{i}]", f"a depth above the floor (< {floor:g} m)", depth)
    for key in ("approach_depth_m", "release_depth_m"):
        if getattr(s.pilot, key) >= floor:
            raise ScenarioError(p, f"[pilot].{key}", f"a depth above the floor (< {floor:g} m)", getattr(s.pilot, key))
    for i, point in enumerate(s.profile.points if s.profile else ()):
        if point.depth_m is not None and point.depth_m >= floor:
            raise ScenarioError(p, f"[profile].points[{i}].depth_m", f"a depth above the floor (< {floor:g} m)",
                                point.depth_m)
    if not s.pilot.carry_depths_m:
        raise ScenarioError(p, "[pilot].carry_depths_m", "at least one depth for stage 3")
    step_rate = 1.0 / s.info.step_s
    for key in ("ahrs_rate_hz", "depth_rate_hz"):
        rate = getattr(s.sensors, key)
        if rate > step_rate + 1e-9:
            raise ScenarioError(p, f"[sensors].{key}", f"a rate <= the communication rate 1/step_s = {step_rate:g} Hz",
                                rate)
    for i, fault in enumerate(s.faults):
        if fault.start_s >= s.info.duration_s:
            raise ScenarioError(p, f"[[faults]][{i}].start_s",
                                f"a time before the end of the run ({s.info.duration_s:g} s)", fault.start_s)
    names = [b.name for b in s.bounds]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise ScenarioError(p, f"[[bounds]][{i}].name", "a name not used by another bound", name)
