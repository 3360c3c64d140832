"""The restbus on its own: what it publishes per step, what it does with commands, real-ESC mode."""
from __future__ import annotations

import numpy as np
import pytest

from bench import params
from bench.canbus import codec, ids
from bench.canbus.codec import Transfer
from bench.pilot import Setpoint
from bench.canbus.ids import is_answer
from bench.cosim.restbus import Restbus, build_nodes
from bench.fmu import OUTPUTS, INDEX
from bench.scenario import scenarios_dir
from bench.scenario.loader import load

D = ids.DataTypeId


class FakePort:
    """Records what the restbus publishes instead of sending frames."""

    def __init__(self):
        self.sent: list[tuple[int, int]] = []
        self.errors = {}
        self.frames_sent = self.frames_received = 0

    def publish(self, node_id, payload, priority) -> bool:
        self.sent.append((int(node_id), codec.get_dronecan_data_type(payload).default_dtid))
        return True


def outputs_at_rest(depth_m: float = 1.0) -> list[float]:
    y = [0.0] * len(OUTPUTS)
    y[INDEX["z"]] = depth_m
    y[INDEX["f_z"]] = -9.81
    y[INDEX["pressure"]] = 101325.0 + 998 * 9.81 * depth_m
    return y


def transfer(dtid, payload, source) -> Transfer:
    return Transfer(int(dtid), int(source), 0, 8, payload)


@pytest.fixture
def scenario():
    return load(scenarios_dir() / "ball.toml")


def make(scenario, port, *, real_esc=False, seed=0) -> Restbus:
    robot = params.load()
    emulate = set(ids.BENCH_NODES) - (set(ids.ESC_NODES) if real_esc else set())
    nodes = build_nodes(scenario, robot, np.random.default_rng(seed), emulate)
    return Restbus(nodes, port, {**robot.values("plant"), **scenario.plant})


def test_one_ahrs_sample_per_step_after_what_the_answer_needs_and_before_the_status_traffic(scenario):
    port = FakePort()
    rb = make(scenario, port)
    sp = Setpoint(1.0, 0.0, 0.0, 0.0, False)
    for k in range(100):                                     # 1 s at 10 ms
        port.sent.clear()
        assert rb.publish(k * 0.01, outputs_at_rest(), sp) == 1
        sample = port.sent.index((ids.NodeId.AHRS, D.AHRS_SOLUTION))
        before, after = port.sent[:sample], port.sent[sample + 1:]
        assert {dtid for _, dtid in before} <= {D.PILOT_SETPOINT, D.STATIC_PRESSURE, D.NODE_STATUS}
        assert all(node in (ids.NodeId.PILOT, ids.NodeId.DEPTH, ids.NodeId.AHRS) for node, _ in before)
        assert all(node not in (ids.NodeId.PILOT, ids.NodeId.DEPTH, ids.NodeId.AHRS) or dtid == D.NODE_STATUS
                   for node, dtid in after)                  # ESC, gripper and NodeStatus traffic: after the sample
        assert (D.STATIC_PRESSURE in {d for _, d in before}) == (k % 2 == 0)     # 50 Hz depth, before the sample
        if k == 0:
            published = {dtid for _, dtid in port.sent}
            assert {D.PILOT_SETPOINT, D.ESC_STATUS, D.HARDPOINT_STATUS, D.STATIC_PRESSURE, D.NODE_STATUS} <= published
    assert rb.samples_sent == 100


def test_raw_command_drives_the_escs_and_is_the_lockstep_barrier(scenario):
    rb = make(scenario, FakePort())
    cmd = transfer(D.ESC_RAW_COMMAND, codec.message(D.ESC_RAW_COMMAND, cmd=[4000, 4000, 4000, 4000]),
                   ids.NodeId.CONTROLLER)
    assert is_answer(cmd)
    rb.handle(cmd, 0.0)
    for k in range(40):
        rpm = rb.step(k * 0.01, 0.01)
    assert all(r > 1000 for r in rpm)                        # spun up after dead time and lag
    for k in range(40, 100):
        rpm = rb.step(k * 0.01, 0.01)
    assert all(abs(r) < 10 for r in rpm)                     # no command for 0.5 s: the ESCs stop (AP_Periph)
    status = transfer(D.CONTROLLER_STATUS, codec.message(D.CONTROLLER_STATUS, saturation=1, mode=1),
                      ids.NodeId.CONTROLLER)
    assert not is_answer(status)
    rb.handle(status, 1.0)
    assert rb.controller.saturation == 1 and rb.controller.mode == 1


def test_real_esc_mode_takes_the_rotor_speeds_from_esc_status(scenario):
    port = FakePort()
    rb = make(scenario, port, real_esc=True)
    assert not set(rb.node_ids) & set(ids.ESC_NODES)                  # the port claims no ESC id
    rb.publish(0.0, outputs_at_rest(), Setpoint(1.0, 0.0, 0.0, 0.0, False))
    assert not any(dtid == D.ESC_STATUS for _, dtid in port.sent)    # the bench does not emulate ESCs
    for index, rpm in enumerate((1200, -800, 300, 0)):
        status = codec.message(D.ESC_STATUS, rpm=rpm, esc_index=index)
        rb.handle(transfer(D.ESC_STATUS, status, ids.ESC_NODES[index]), 0.0)
    assert rb.step(0.0, 0.01) == [1200.0, -800.0, 300.0, 0.0]


def test_gripper_follows_hardpoint_commands(scenario):
    rb = make(scenario, FakePort())
    grip = codec.message(D.HARDPOINT_COMMAND, hardpoint_id=ids.GRIPPER_HARDPOINT_ID, command=ids.GRIPPER_GRIP)
    rb.handle(transfer(D.HARDPOINT_COMMAND, grip, ids.NodeId.CONTROLLER), 0.0)
    steps = int(round(rb.gripper.actuation_time_s / 0.01))
    for k in range(steps - 1):
        rb.step(k * 0.01, 0.01)
        assert not rb.gripper.closed
    rb.step(steps * 0.01, 0.01)
    assert rb.gripper.closed


def test_the_dispatch_map_sends_each_data_type_only_to_the_nodes_that_accept_it(scenario):
    rb = make(scenario, FakePort())
    assert [n.node_id for n in rb.dispatch[D.ESC_RAW_COMMAND] if hasattr(n, "node_id")] == list(ids.ESC_NODES)
    assert [n.node_id for n in rb.dispatch[D.HARDPOINT_COMMAND]] == [ids.NodeId.GRIPPER]
    assert D.NODE_STATUS not in rb.dispatch and D.AHRS_SOLUTION not in rb.dispatch
    assert [n.name for n in rb.nodes] == ["pilot", "depth", "ahrs", "esc1", "esc2", "esc3", "esc4", "gripper"]


def test_a_node_left_out_is_not_emulated_and_its_faults_find_no_node(scenario):
    nodes = build_nodes(scenario, params.load(), np.random.default_rng(0), set(ids.BENCH_NODES) - {ids.NodeId.ESC3})
    rb = Restbus(nodes, FakePort(), params.load().values("plant"))
    assert rb.node(ids.NodeId.ESC3) is None and ids.NodeId.ESC3 not in rb.node_ids
    status = codec.message(D.ESC_STATUS, rpm=777, esc_index=2)
    rb.handle(transfer(D.ESC_STATUS, status, ids.NodeId.ESC3), 0.0)
    assert rb.step(0.0, 0.01)[2] == 777.0                              # the real ESC3's speed drives thruster 3
