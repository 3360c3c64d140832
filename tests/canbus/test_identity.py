"""NodeIdentity, shared by Node and BenchPort: transfer ids per (source, data type, destination), own frames."""
from __future__ import annotations

import can

from bench.canbus.identity import NodeIdentity


def frame(source: int, data: bytes, dtid: int = 1030) -> can.Message:
    return can.Message(arbitration_id=(16 << 24) | (dtid << 8) | source, data=data, is_extended_id=True)


def test_transfer_ids_count_mod_32_per_source_data_type_and_destination():
    identity = NodeIdentity([21, 22])
    assert [identity.next_transfer_id(21, 1034) for _ in range(33)] == [*range(32), 0]
    assert identity.next_transfer_id(22, 1034) == 0                  # another source
    assert identity.next_transfer_id(21, 341) == 0                   # another data type
    assert [identity.next_transfer_id(21, 1, 10), identity.next_transfer_id(21, 1, 10)] == [0, 1]
    assert identity.next_transfer_id(21, 1, 30) == 0                 # another destination
    assert identity.next_transfer_id(21, 1) == 0                     # a message of id 1 is not the service


def test_own_frames_are_echoes_in_order_and_a_lost_echo_is_passed():
    identity = NodeIdentity([40])
    sent = [frame(40, bytes([i])) for i in range(5)]
    for f in sent:
        identity.sent(f)
    assert identity.claims(sent[0]) and not identity.claims(frame(10, b"\x00"))
    assert not identity.claims(can.Message(arbitration_id=40, data=b"", is_extended_id=False))
    assert identity.is_echo(frame(40, bytes([0])))
    assert identity.is_echo(frame(40, bytes([2])))                  # the echo of frame 1 was lost: passed
    assert (identity.echoed, len(identity.echoes)) == (3, 2)
    assert not identity.is_echo(frame(40, b"\x63"))                  # same id, not sent: a conflict
    assert not identity.is_echo(frame(40, bytes([1])))               # passed, so no longer ours
    assert identity.is_echo(frame(40, bytes([3]))) and identity.is_echo(frame(40, bytes([4])))
    assert (identity.echoed, len(identity.echoes)) == (5, 0)


def test_an_echo_beyond_the_look_ahead_is_not_taken_as_ours():
    identity = NodeIdentity([40])
    for i in range(NodeIdentity.LOOK_AHEAD + 2):
        identity.sent(frame(40, i.to_bytes(2, "big")))
    last = frame(40, (NodeIdentity.LOOK_AHEAD + 1).to_bytes(2, "big"))
    assert not identity.is_echo(last) and identity.echoed == 0
    assert identity.is_echo(frame(40, NodeIdentity.LOOK_AHEAD.to_bytes(2, "big")))   # within reach
