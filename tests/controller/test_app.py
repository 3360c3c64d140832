"""The process shell in-process: dispatch, message order, rates, failsafe replies."""
from dronecan.transport import get_dronecan_data_type

from bench import params
from bench.canbus import codec, ids
from bench.canbus.codec import Transfer
from bench.canbus.ids import DataTypeId
from bench.controller.app import ControllerNode
from bench.controller.config import default_config
from bench.controller.core import Controller

PLANT = params.load().values("plant")


class RecordingNode:
    """Stands in for bench.canbus.node.Node: records what is published."""

    node_id = int(ids.NodeId.CONTROLLER)

    def __init__(self):
        self.sent = []

    def publish(self, payload, *, priority=ids.PRIORITY_MEDIUM, transfer_id=None):
        self.sent.append((get_dronecan_data_type(payload).default_dtid, payload))


def transfer(dtid, source, **fields):
    return Transfer(int(dtid), int(source), 0, 16, codec.message(dtid, **fields))


def setpoint(t, gripper=0, armed=True):
    return transfer(DataTypeId.PILOT_SETPOINT, ids.NodeId.PILOT, timestamp={"usec": round(t * 1e6)}, depth=1.0,
                    roll=0.0, pitch=0.0, yaw=0.0, gripper=gripper, armed=armed)


def pressure(depth=0.9):
    return transfer(DataTypeId.STATIC_PRESSURE, ids.NodeId.DEPTH,
                    static_pressure=PLANT["p_atm"] + PLANT["rho"] * PLANT["g"] * (depth + PLANT["sensor_z"]))


def ahrs(t):
    return transfer(DataTypeId.AHRS_SOLUTION, ids.NodeId.AHRS, timestamp={"usec": round(t * 1e6)},
                    orientation_xyzw=[0, 0, 0, 1], angular_velocity=[0, 0, 0], linear_acceleration=[0, 0, -PLANT["g"]])


def make():
    node = RecordingNode()
    return node, ControllerNode(node, Controller(default_config()))


def step(app, node, t, gripper=0, with_ahrs=True):
    node.sent.clear()
    app.handle(setpoint(t, gripper))
    app.handle(pressure())
    if with_ahrs:
        app.handle(ahrs(t))
    for esc_node, index in zip(ids.ESC_NODES, range(4)):
        app.handle(transfer(DataTypeId.NODE_STATUS, esc_node, uptime_sec=int(t), health=0, mode=0))
        app.handle(transfer(DataTypeId.ESC_STATUS, esc_node, esc_index=index, error_count=0))
    return [dtid for dtid, _ in node.sent], list(node.sent)


def test_order_and_rates_over_two_seconds():
    node, app = make()
    counts = {}
    for k in range(200):
        t = k * 0.01
        kinds, _ = step(app, node, t, gripper=1 if k >= 150 else 0)
        assert kinds.count(DataTypeId.ESC_RAW_COMMAND) == 1 and kinds[-1] == DataTypeId.ESC_RAW_COMMAND
        order = [DataTypeId.HARDPOINT_COMMAND, DataTypeId.CONTROLLER_STATUS, DataTypeId.NODE_STATUS,
                 DataTypeId.ESC_RAW_COMMAND]
        assert kinds == [d for d in order if d in kinds]
        for d in kinds:
            counts.setdefault(d, []).append(k)
    assert len(counts[DataTypeId.CONTROLLER_STATUS]) == 20              # 10 Hz
    assert counts[DataTypeId.NODE_STATUS] == [0, 100]                   # 1 Hz of simulated time
    assert counts[DataTypeId.HARDPOINT_COMMAND] == [0, 100, 150]        # on change, repeated each second


def test_gripper_command_values():
    node, app = make()
    _, sent = step(app, node, 0.0, gripper=1)
    command = next(p for d, p in sent if d == DataTypeId.HARDPOINT_COMMAND)
    assert command.hardpoint_id == ids.GRIPPER_HARDPOINT_ID and command.command == ids.GRIPPER_GRIP
    _, sent = step(app, node, 0.01, gripper=0)
    command = next(p for d, p in sent if d == DataTypeId.HARDPOINT_COMMAND)
    assert command.command == ids.GRIPPER_RELEASE


def test_failsafe_replies_to_setpoints_with_zero_thrust_and_error_health():
    node, app = make()
    for k in range(100):
        step(app, node, k * 0.01)
    replies = []
    for k in range(100, 200):               # the AHRS falls silent at t = 1.0 s
        kinds, sent = step(app, node, k * 0.01, with_ahrs=False)
        replies.append((k, sent))
    quiet = [sent for k, sent in replies if k * 0.01 - 0.99 <= 0.5]
    loud = [sent for k, sent in replies if k * 0.01 - 0.99 > 0.5 + 1e-9]
    assert all(not sent for sent in quiet)
    for sent in loud:
        assert sent[-1][0] == DataTypeId.ESC_RAW_COMMAND and list(sent[-1][1].cmd) == [0, 0, 0, 0]
    statuses = [p for sent in loud for d, p in sent if d == DataTypeId.NODE_STATUS]
    assert statuses and all(s.health == 2 for s in statuses)           # HEALTH_ERROR
    modes = {p.mode for sent in loud for d, p in sent if d == DataTypeId.CONTROLLER_STATUS}
    failsafe = next(c.value for c in codec.data_type(DataTypeId.CONTROLLER_STATUS).constants
                    if c.name == "MODE_FAILSAFE")
    assert modes == {failsafe}


def test_unrelated_transfers_are_ignored():
    node, app = make()
    app.handle(transfer(DataTypeId.ESC_RAW_COMMAND, ids.NodeId.BENCH, cmd=[1, 2, 3, 4]))
    assert node.sent == []


def test_benchmark_runs_and_reports(capsys):
    from bench.controller import benchmark
    result = benchmark.run(samples=50)
    assert result["core_us"] > 0 and result["shell_us"] > 0
    # one RawCommand frame per sample at least, plus the slower messages
    assert result["frames_out_per_sample"] >= 1.0
    assert "us per sample" in capsys.readouterr().out


def test_setpoint_after_ahrs_gives_exactly_one_raw_command_per_step_through_an_outage():
    """The contract's recommended order within a step: StaticPressure, ahrs.Solution, PilotSetpoint."""
    node, app = make()
    for k in range(300):
        t = k * 0.01
        outage = 100 <= k < 200                     # 1 s without AHRS: failsafe after 0.5 s, then recovery
        node.sent.clear()
        app.handle(pressure())
        if not outage:
            app.handle(ahrs(t))
        app.handle(setpoint(t))
        raws = [p for d, p in node.sent if d == DataTypeId.ESC_RAW_COMMAND]
        expected = 0 if outage and t - 0.99 <= 0.5 + 1e-9 else 1
        assert len(raws) == expected, (k, len(raws))
        if raws:
            assert node.sent[-1][0] == DataTypeId.ESC_RAW_COMMAND


def test_setpoint_first_order_also_gives_one_raw_command_per_step():
    """The bench's order (PilotSetpoint, StaticPressure, ahrs.Solution): in the step that ends
    an outage the setpoint gets the failsafe reply and the AHRS sample of the same instant
    sends nothing more, so the barrier stays one RawCommand per step."""
    node, app = make()
    for k in range(300):
        t = k * 0.01
        outage = 100 <= k < 200
        node.sent.clear()
        app.handle(setpoint(t))
        app.handle(pressure())
        if not outage:
            app.handle(ahrs(t))
        raws = [p for d, p in node.sent if d == DataTypeId.ESC_RAW_COMMAND]
        expected = 0 if outage and t - 0.99 <= 0.5 + 1e-9 else 1
        assert len(raws) == expected, (k, len(raws))
        if raws:
            assert node.sent[-1][0] == DataTypeId.ESC_RAW_COMMAND
    assert list(raws[0].cmd) != [0, 0, 0, 0]          # active again after the outage


def test_announces_itself_before_the_simulation_starts():
    node, app = make()
    app.announce()
    (dtid, status), = node.sent
    assert dtid == DataTypeId.NODE_STATUS and status.uptime_sec == 0 and status.mode == 1   # MODE_INITIALIZATION
