"""NodeMap: the roles' node ids, the bench's by default, another bus's from a --nodes TOML file."""
from __future__ import annotations

import pytest

from bench.canbus import ids
from bench.errors import BadInput
from bench.recorded.nodes import ROLES, NodeMap, NodesError


def test_the_default_is_the_benchs_node_ids():
    nodes = NodeMap.default().as_dict()
    assert set(nodes) == set(ROLES)
    for role, node in nodes.items():
        assert node == int(ids.node_by_name(role))


def test_a_file_maps_some_roles_the_others_keep_the_benchs(tmp_path):
    path = tmp_path / "nodes.toml"
    path.write_text("controller = 12\nesc1 = 31\n")
    nodes = NodeMap.load(path)
    assert (nodes.controller, nodes.esc1, nodes.esc2, nodes.ahrs) == (12, 31, int(ids.NodeId.ESC2),
                                                                      int(ids.NodeId.AHRS))
    assert nodes.escs[0] == 31 and nodes.role_of(12) == "controller" and nodes.role_of(99) is None


@pytest.mark.parametrize("text, key, expected", [
    ("ctrl = 12\n", "ctrl", "one of the roles"),
    ("esc1 = 200\n", "esc1", "an integer >= 1 <= 127"),
    ("esc1 = \"31\"\n", "esc1", "an integer"),
    ("ahrs = 21\n", "ahrs", "a node id no other role has"),
])
def test_a_bad_file_names_the_file_the_key_and_what_was_expected(tmp_path, text, key, expected):
    path = tmp_path / "nodes.toml"
    path.write_text(text)
    with pytest.raises(NodesError) as info:
        NodeMap.load(path)
    assert isinstance(info.value, BadInput)
    assert info.value.path == str(path) and info.value.key == key and expected in info.value.expected


def test_a_file_that_is_not_toml_or_missing_is_bad_input(tmp_path):
    path = tmp_path / "nodes.toml"
    path.write_text("controller = = 3\n")
    with pytest.raises(NodesError, match="cannot read it as TOML"):
        NodeMap.load(path)
    with pytest.raises(NodesError, match="no such file"):
        NodeMap.load(tmp_path / "absent.toml")
