"""Which node on a recorded bus plays which role: the controller, the ESCs, the gripper, the sensors, the pilot.

A log from the pool need not use the bench's node ids (:mod:`bench.canbus.ids`): a ``--nodes`` TOML file
maps roles to the ids of that bus, one key per role, e.g. ``controller = 12`` and ``esc1 = 31``; the roles it
does not name keep the bench's ids.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path

from ..canbus import ids
from ..tables import Rule, TableError, check_value

#: The roles, in the order of :class:`NodeMap`'s fields.
ROLES = ("controller", "esc1", "esc2", "esc3", "esc4", "gripper", "ahrs", "depth", "pilot")

_ID = Rule(int, minimum=1, maximum=127, doc="a DroneCAN node id")


class NodesError(TableError):
    """A ``--nodes`` file that cannot be used (names the file, the key and what was expected)."""


@dataclass(frozen=True)
class NodeMap:
    """The node id of each role (1..127)."""

    controller: int = int(ids.NodeId.CONTROLLER)
    esc1: int = int(ids.NodeId.ESC1)
    esc2: int = int(ids.NodeId.ESC2)
    esc3: int = int(ids.NodeId.ESC3)
    esc4: int = int(ids.NodeId.ESC4)
    gripper: int = int(ids.NodeId.GRIPPER)
    ahrs: int = int(ids.NodeId.AHRS)
    depth: int = int(ids.NodeId.DEPTH)
    pilot: int = int(ids.NodeId.PILOT)

    @classmethod
    def default(cls) -> "NodeMap":
        """The bench's own node ids (:class:`bench.canbus.ids.NodeId`)."""
        return cls()

    @classmethod
    def load(cls, path: str | Path) -> "NodeMap":
        """A ``--nodes`` TOML file: ``role = id`` for some of :data:`ROLES`; raises :class:`NodesError`."""
        path = Path(path)
        try:
            table = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise NodesError(f"{path}: no such file (expected a TOML file of role = node id)") from None
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise NodesError(f"{path}: cannot read it as TOML: {exc}") from None
        return cls.from_table(table, path)

    @classmethod
    def from_table(cls, table: dict, path: str | Path = "<nodes>") -> "NodeMap":
        unknown = sorted(set(table) - set(ROLES))
        if unknown:
            raise NodesError(path, unknown[0], "one of the roles " + ", ".join(ROLES) + " (unknown key)")
        values = {role: check_value(table[role], _ID, path, role, NodesError) for role in ROLES if role in table}
        nodes = replace(cls(), **values)
        for role in (r for r in ROLES if r in table):        # a key of the file that takes another role's id
            other = next((o for o in ROLES if o != role and getattr(nodes, o) == getattr(nodes, role)), None)
            if other is not None:
                raise NodesError(path, role, f"a node id no other role has ({other} is node {getattr(nodes, role)} "
                                 "too)", getattr(nodes, role))
        return nodes

    @property
    def escs(self) -> tuple[int, int, int, int]:
        """The node ids of ESC 1-4 (thrusters 1-4, esc_index 0-3)."""
        return (self.esc1, self.esc2, self.esc3, self.esc4)

    def role_of(self, node_id: int) -> str | None:
        """The role of a node id, None for a node that plays none (other traffic)."""
        for f in fields(self):
            if getattr(self, f.name) == node_id:
                return f.name
        return None

    def as_dict(self) -> dict[str, int]:
        return {role: getattr(self, role) for role in ROLES}
