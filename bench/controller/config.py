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
import math
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from bench import params as robot_params
from bench.errors import BadInput
from bench.canbus.ids import NodeId
from bench.controller.estimator import EstimatorSettings
from bench.controller.gains import AXES, Gains, algorithm1, axis_models


class ConfigError(BadInput, ValueError):
    """Bad controller configuration; the message names the file or option, key and expectation."""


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
    status_rate_hz: float = 10.0
    node_id: int = int(NodeId.CONTROLLER)
    bus: str | None = None
    parameters: str | None = None
    buoyancy_feedforward: bool = False
    esc_warning_hold_s: float = 3.0
    model: Mapping[str, float] = field(default_factory=dict)

    def gains(self) -> dict[str, Gains]:
        """Algorithm 1 gains of the four subsystems for the configured designs."""
        models = axis_models(self.plant)
        try:
            designed = {axis: algorithm1(self.axes[axis].omega_b, self.axes[axis].zeta, models[axis]) for axis in AXES}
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
    def where(key: str) -> str:
        return f"{sources.get(key, origin)}: [controller] {key}"

    table = dict(table)
    parameters = table.get("parameters")
    if parameters is not None and not isinstance(parameters, str):
        raise ConfigError(f"{where('parameters')}: expected a file path (string), got {parameters!r}")
    try:
        robot = robot_params.load(parameters)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{where('parameters')}: cannot load the robot parameters: {exc}") from None
    plant = robot.values("plant")
    model = _section(table.pop("model", {}), "model", where)
    for name, value in model.items():
        if name not in plant:
            raise ConfigError(f"{where('model.' + name)}: unknown robot parameter; "
                              f"expected one of [plant] {sorted(plant)}")
        plant[name] = _convert(value, float, where("model." + name))
    axes = dict(DEFAULT_AXES)
    for axis in AXES:
        overrides = _section(table.pop(axis, {}), axis, where)
        axes[axis] = _dataclass_from(AxisConfig, overrides, axis, where, dataclasses.asdict(DEFAULT_AXES[axis]))
    estimator = _dataclass_from(EstimatorSettings, _section(table.pop("estimator", {}), "estimator", where),
                                "estimator", where, dataclasses.asdict(EstimatorSettings()))
    scalar_defaults = {f.name: f.default for f in dataclasses.fields(ControllerConfig)
                       if f.name not in ("plant", "esc", "axes", "estimator", "model")}
    scalars = _dataclass_fields(ControllerConfig, table, "", where, scalar_defaults)
    config = ControllerConfig(plant=types.MappingProxyType(plant), esc=types.MappingProxyType(robot.values("esc")),
                              axes=types.MappingProxyType(axes), estimator=estimator,
                              model=types.MappingProxyType(model), **scalars)
    _check(config, where)
    models = axis_models(plant)
    for axis, design in axes.items():
        try:
            algorithm1(design.omega_b, design.zeta, models[axis])
        except ValueError as exc:
            source = sources.get(f"{axis}.omega_b") or sources.get(f"{axis}.zeta") or origin
            raise ConfigError(f"{source}: [controller] {exc}") from None
    return config


def _section(value: Any, name: str, where) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ConfigError(f"{where(name)}: expected a table [controller.{name}]")
    return value


def _dataclass_from(cls, table, prefix, where, defaults):
    return cls(**_dataclass_fields(cls, table, prefix, where, defaults))


def _dataclass_fields(cls, table: Mapping[str, Any], prefix: str, where, defaults: Mapping[str, Any]) -> dict[str, Any]:
    """Convert ``table`` to the annotated field types of ``cls`` (only the keys of ``defaults``)."""
    hints = typing.get_type_hints(cls)
    unknown = sorted(set(table) - set(defaults))
    if unknown:
        key = f"{prefix}.{unknown[0]}" if prefix else unknown[0]
        raise ConfigError(f"{where(key)}: unknown key; expected one of {sorted(defaults)}")
    values = dict(defaults)
    for name, raw in table.items():
        key = f"{prefix}.{name}" if prefix else name
        values[name] = _convert(raw, hints[name], where(key))
    return values


def _convert(raw: Any, kind: Any, where: str) -> Any:
    optional = typing.get_origin(kind) in (typing.Union, types.UnionType) and type(None) in typing.get_args(kind)
    if optional:
        if raw is None or (isinstance(raw, str) and raw.lower() in ("none", "off", "")):
            return None
        kind = next(a for a in typing.get_args(kind) if a is not type(None))
    if kind is bool:
        if isinstance(raw, bool):
            return raw
        raise ConfigError(f"{where}: expected true or false, got {raw!r}")
    if kind is float and isinstance(raw, (int, float)) and not isinstance(raw, bool) and math.isfinite(raw):
        return float(raw)
    if kind is int and isinstance(raw, int) and not isinstance(raw, bool):
        return raw
    if kind is str and isinstance(raw, str):
        return raw
    names = {float: "a finite number", int: "an integer", str: "a string"}
    raise ConfigError(f"{where}: expected {names.get(kind, kind)}{' or none' if optional else ''}, got {raw!r}")


def _check(config: ControllerConfig, where) -> None:
    """Range checks that the types alone do not express."""
    positive = {"sensor_timeout_s": config.sensor_timeout_s, "status_rate_hz": config.status_rate_hz,
                "esc_warning_hold_s": config.esc_warning_hold_s}
    for axis, design in config.axes.items():
        positive[f"{axis}.omega_b"] = design.omega_b
        positive[f"{axis}.zeta"] = design.zeta
        positive[f"{axis}.damping_scale"] = design.damping_scale
        if design.reference_omega is not None:
            positive[f"{axis}.reference_omega"] = design.reference_omega
    for name in ("depth_rate_cutoff_hz", "linear_accel_cutoff_hz", "angular_accel_cutoff_hz"):
        value = getattr(config.estimator, name)
        if value is not None:
            positive[f"estimator.{name}"] = value
    for key, value in positive.items():
        if not value > 0.0:
            raise ConfigError(f"{where(key)}: expected a value > 0, got {value!r}")
    if not 1 <= config.node_id <= 127:
        raise ConfigError(f"{where('node_id')}: expected a node id in 1..127, got {config.node_id!r}")
