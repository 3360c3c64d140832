"""The controller's configuration: gains design, filters, timing, node id, bus, robot model.

Defaults come from the robot parameters (bench/udrobot.toml via bench.params.load)
and the design values below; a TOML file (section [controller]) and ``--set KEY=VALUE``
options override them.  File layout (every key optional)::

    [controller]
    bus = "udp_multicast:[ff11::1234]:43000"   # bench.canbus.bus.BusSpec text (udp_multicast: hop_limit=0)
    node_id = 10                                # 1..127
    parameters = "udrobot.toml"                 # robot parameter file (default: the packaged one)
    sensor_timeout_s = 0.5                      # AHRS/depth silence before the failsafe (s)
    status_rate_hz = 10.0                       # udrobot.ControllerStatus rate (Hz of simulated time)
    buoyancy_feedforward = false                # add (B - W) to F_Z (the paper has none)
    line4_damping = "quadratic"                 # what Algorithm 1's line 4 subtracts: "quadratic" (as
                                                # printed, K_qi) or "linear" (K_l: exactly (omega_n, zeta))
    esc_warning_hold_s = 3.0                    # WARNING kept this long after an ESC error (s)

    [controller.depth]                          # and .roll, .pitch, .yaw
    omega_b = 1.5                               # closed-loop bandwidth (rad/s)
    zeta = 0.8                                  # relative damping
    acceleration_feedback = true                # the -K_m e'' term of (21)
    reference_omega = 2.0                       # reference model (rad/s); absent: steps
    damping_scale = 1.0                         # K_v times this after Algorithm 1 (a degraded controller)

    [controller.estimator]
    depth_rate_cutoff_hz = 1.0
    depth_rate_accel_aided = true
    linear_accel_cutoff_hz = 5.0
    angular_accel_cutoff_hz = 5.0

    [controller.model]                          # override what the controller believes
    Z_wdot = 7.8                                # of any [plant] parameter (model mismatch)

``--set`` keys are the same paths without the ``controller.`` prefix, values in TOML
syntax: ``--set depth.zeta=0.5``, ``--set model.Z_wdot=5``, ``--set bus='virtual:x'``.
"""
from __future__ import annotations

import dataclasses
import tomllib
import types
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from bench import params as robot_params
from bench.canbus.ids import CONTROLLER_STATUS_RATE_HZ, NodeId
from bench.controller.estimator import EstimatorSettings
from bench.controller.gains import AXES, Gains, Line4, algorithm1, axis_models
from bench.tables import Rule, TableError, check_value, parse, rules_from_hints


class ConfigError(TableError):
    """Bad controller configuration; the message names the file or option, key and expectation
    (a :class:`bench.tables.TableError`, as the scenario loader's errors)."""


@dataclass(frozen=True)
class AxisConfig:
    """Design of one subsystem: bandwidth omega_b (rad/s), damping zeta, options.

    ``damping_scale`` multiplies the K_v that Algorithm 1 gives, K_p and K_m unchanged: a
    degraded controller (0.5: the damping gain halved), not a design (the design is zeta).
    """

    omega_b: float
    zeta: float
    acceleration_feedback: bool = True
    reference_omega: float | None = None
    damping_scale: float = 1.0


#: Default designs, checked in closed loop with the default plant and the T200 limits.
DEFAULT_AXES: Mapping[str, AxisConfig] = types.MappingProxyType(
    {
        "depth": AxisConfig(omega_b=1.5, zeta=0.8),
        "roll": AxisConfig(omega_b=4.0, zeta=0.8),
        "pitch": AxisConfig(omega_b=4.0, zeta=0.8),
        "yaw": AxisConfig(omega_b=1.5, zeta=0.8),
    }
)


@dataclass(frozen=True)
class ControllerConfig:
    """Everything the controller needs.  ``plant``/``esc``: the robot parameters (SI)
    the controller's model uses; ``bus``: BusSpec text or None."""

    plant: Mapping[str, float]
    esc: Mapping[str, float]
    axes: Mapping[str, AxisConfig] = field(default_factory=lambda: DEFAULT_AXES)
    estimator: EstimatorSettings = EstimatorSettings()
    sensor_timeout_s: float = 0.5
    status_rate_hz: float = CONTROLLER_STATUS_RATE_HZ
    node_id: int = int(NodeId.CONTROLLER)
    bus: str | None = None
    parameters: str | None = None
    buoyancy_feedforward: bool = False
    esc_warning_hold_s: float = 3.0
    line4_damping: str = Line4.QUADRATIC.value
    model: Mapping[str, float] = field(default_factory=dict)

    def gains(self) -> dict[str, Gains]:
        """Algorithm 1 gains of the four subsystems for the configured designs."""
        models = axis_models(self.plant)
        try:
            designed = {axis: algorithm1(self.axes[axis].omega_b, self.axes[axis].zeta, models[axis],
                                         Line4(self.line4_damping)) for axis in AXES}
        except ValueError as exc:
            raise ConfigError(f"controller gains: {exc}") from None
        return {axis: dataclasses.replace(g, K_v=g.K_v * self.axes[axis].damping_scale) for axis, g in designed.items()}

    def replace(self, **changes: Any) -> "ControllerConfig":
        return dataclasses.replace(self, **changes)

    def with_axis(self, axis: str, **changes: Any) -> "ControllerConfig":
        """A copy with one subsystem's design changed, e.g. ``with_axis("depth", zeta=0.5)``."""
        axes = dict(self.axes)
        axes[axis] = dataclasses.replace(axes[axis], **changes)
        return self.replace(axes=types.MappingProxyType(axes))


_POSITIVE = {"minimum": 0.0, "exclusive_minimum": True}
#: How each key of [controller], [controller.<axis>] and [controller.estimator] is read: the type of
#: its field, and the unit and range given here (bench.tables; a new field gets the rule of its type).
SCALAR_RULES = rules_from_hints(ControllerConfig, skip=("plant", "esc", "axes", "estimator", "model"),
                                sensor_timeout_s={"unit": "s", **_POSITIVE}, status_rate_hz={"unit": "Hz", **_POSITIVE},
                                node_id={"minimum": 1, "maximum": 127}, esc_warning_hold_s={"unit": "s", **_POSITIVE},
                                line4_damping={"choices": tuple(v.value for v in Line4)})
AXIS_RULES = rules_from_hints(AxisConfig, omega_b={"unit": "rad/s", **_POSITIVE}, zeta={"unit": "1", **_POSITIVE},
                              reference_omega={"unit": "rad/s", **_POSITIVE},
                              damping_scale={"unit": "1", **_POSITIVE})
ESTIMATOR_RULES = rules_from_hints(EstimatorSettings, **{name: {"unit": "Hz", **_POSITIVE} for name in (
    "depth_rate_cutoff_hz", "linear_accel_cutoff_hz", "angular_accel_cutoff_hz")})
#: A value of [controller.model]: a robot parameter in the unit of bench/udrobot.toml.
MODEL_RULE = Rule(float)


def default_config(parameters: str | Path | None = None) -> ControllerConfig:
    """The default configuration for the robot parameter file (packaged one by default)."""
    robot = robot_params.load(parameters)
    return ControllerConfig(plant=robot.values("plant"), esc=robot.values("esc"),
                            parameters=None if parameters is None else str(parameters))


def load_config(path: str | Path | None = None, overrides: Sequence[str] = ()) -> ControllerConfig:
    """Configuration from the [controller] section of ``path`` (optional) and ``KEY=VALUE`` overrides."""
    table: dict[str, Any] = {}
    origin = "defaults"
    if path is not None:
        origin = str(path)
        try:
            with open(path, "rb") as f:
                doc = tomllib.load(f)
        except FileNotFoundError:
            raise ConfigError(f"{path}: no such controller configuration file") from None
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise ConfigError(f"{path}: cannot read the controller configuration: {exc}") from None
        table = doc.get("controller", {})
        if not isinstance(table, dict):
            raise ConfigError(f"{path}: [controller]: expected a table")
    sources: dict[str, str] = {}
    for item in overrides:
        key, value = _parse_override(item)
        _set_path(table, key, value, f"--set {item}")
        sources[key] = f"--set {item}"
    return _build(table, origin, sources)


def _parse_override(item: str) -> tuple[str, Any]:
    key, sep, text = item.partition("=")
    if not sep or not key.strip():
        raise ConfigError(f"--set {item!r}: expected KEY=VALUE, e.g. depth.zeta=0.5")
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text                       # a bare word: take it as a string
    return key.strip().removeprefix("controller."), value


def _set_path(table: dict[str, Any], key: str, value: Any, where: str) -> None:
    *parents, leaf = key.split(".")
    for part in parents:
        child = table.setdefault(part, {})
        if not isinstance(child, dict):
            raise ConfigError(f"{where}: {part!r} is not a table")
        table = child
    table[leaf] = value


def _build(table: dict[str, Any], origin: str, sources: Mapping[str, str]) -> ControllerConfig:
    """The configuration from the [controller] table, each key checked by its rule (bench.tables);
    ``sources`` names the option that set a key (by its path below [controller]), else ``origin``."""
    def within(prefix: str) -> dict[str, str]:
        return {k.removeprefix(prefix): v for k, v in sources.items() if k.startswith(prefix) and "." not in
                k.removeprefix(prefix)}

    table = dict(table)
    sub = {name: _section(table.pop(name, {}), name, sources.get(name, origin))
           for name in ("model", "estimator", *AXES)}
    parameters = check_value(table.get("parameters"), SCALAR_RULES["parameters"], sources.get("parameters", origin),
                             "[controller].parameters", ConfigError)
    try:
        robot = robot_params.load(parameters)
    except (OSError, ValueError) as exc:
        raise ConfigError(sources.get("parameters", origin), "[controller].parameters",
                          f"a robot parameter file that loads ({exc})", parameters) from None
    plant = robot.values("plant")
    model = {}
    for name, value in sub["model"].items():
        where, key = sources.get(f"model.{name}", origin), f"[controller.model].{name}"
        if name not in plant:
            raise ConfigError(where, key, f"one of the [plant] parameters {', '.join(sorted(plant))} "
                              "(unknown robot parameter)")
        model[name] = plant[name] = check_value(value, MODEL_RULE, where, key, ConfigError)
    axes = {axis: parse(AxisConfig, sub[axis], origin, f"[controller.{axis}]", error=ConfigError, rules=AXIS_RULES,
                        values=dataclasses.asdict(DEFAULT_AXES[axis]), sources=within(f"{axis}.")) for axis in AXES}
    estimator = parse(EstimatorSettings, sub["estimator"], origin, "[controller.estimator]", error=ConfigError,
                      rules=ESTIMATOR_RULES, sources=within("estimator."))
    nested = {"plant": types.MappingProxyType(plant), "esc": types.MappingProxyType(robot.values("esc")),
              "axes": types.MappingProxyType(axes), "estimator": estimator, "model": types.MappingProxyType(model)}
    config = parse(ControllerConfig, table, origin, "[controller]", error=ConfigError, rules=SCALAR_RULES,
                   values=nested, sources=within(""))
    models = axis_models(plant)
    for axis, design in axes.items():
        try:
            algorithm1(design.omega_b, design.zeta, models[axis], Line4(config.line4_damping))
        except ValueError as exc:
            source = (sources.get(f"{axis}.omega_b") or sources.get(f"{axis}.zeta") or sources.get("line4_damping")
                      or origin)
            raise ConfigError(f"{source}: [controller] {exc}") from None
    return config


def _section(value: Any, name: str, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ConfigError(where, f"[controller].{name}", f"a table [controller.{name}]", value)
    return value
