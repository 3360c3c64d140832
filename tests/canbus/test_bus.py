"""Bus specs and opened buses: local only, one bus per run, python-can configuration honoured."""
from __future__ import annotations

import os
import socket
from pathlib import Path

import can
import numpy as np
import pytest

from bench.canbus.bus import BusSpec, carries_fd, multicast_hop_limit, open_bus


def frame(n: int) -> can.Message:
    return can.Message(arbitration_id=0x1000 + n, is_extended_id=True, data=bytes([n, 0xC0]))


def received(bus: can.BusABC, timeout: float = 0.3) -> list[int]:
    out = []
    while (msg := bus.recv(timeout)) is not None:
        out.append(msg.arbitration_id - 0x1000)
        timeout = 0.05
    return out


# ---------------------------------------------------------------------- text form
@pytest.mark.parametrize("text", [
    "udp_multicast:[ff11::abcd]:43000",
    "udp_multicast:[ff11::1:2:3]:5000,max_buffer=8192",
    "socketcan:vcan0",
    "socketcan:can0",
    "virtual:foo",
    "virtual",
    "pcan:PCAN_USBBUS1,bitrate=1000000,fd=false",
    "slcan:/dev/ttyACM0,bitrate=500000",
    "udp_multicast:[ff15::1]:4000,hop_limit=1,allow_network=true",
])
def test_text_form_reads_back_identically(text):
    spec = BusSpec.parse(text)
    assert str(spec) == text
    assert BusSpec.parse(str(spec)) == spec
    assert hash(BusSpec.parse(text)) == hash(spec)


def test_parse_fields():
    spec = BusSpec.parse("pcan:PCAN_USBBUS1,bitrate=1000000,fd=true,name=x")
    assert (spec.interface, spec.channel, dict(spec.options)) == (
        "pcan", "PCAN_USBBUS1", {"bitrate": 1000000, "fd": True, "name": "x"})
    spec = BusSpec.parse("udp_multicast:[FF11:0::ABCD]:43000")
    assert (spec.channel, dict(spec.options)) == ("ff11::abcd", {"port": 43000, "hop_limit": 0})


@pytest.mark.parametrize("text, message", [
    ("udp_multicast:[ff15::1]:4000", "must not leave the machine"),
    ("udp_multicast:[239.1.2.3]:4000", "must not leave the machine"),
    ("udp_multicast:[ff11::1]:4000,hop_limit=1", "hop_limit=1, expected 0"),
    ("udp_multicast:[fe80::1]:4000", "not a multicast address"),
    ("udp_multicast:[ff11::1]", "expected a port"),
    ("udp_multicast:[ff11::1]:0", "expected a UDP port"),
    ("udp_multicast:ff11::1:4000", r"expected udp_multicast:\[GROUP\]:PORT"),
    ("udp_multicast,port=1", "need a group and port"),
    ("nosuchbus:x", "unknown python-can interface 'nosuchbus'"),
    ("virtual:x,bitrate", "expected key=value"),
    ("", "expected text"),
])
def test_bad_specs_say_what_is_wrong(text, message):
    with pytest.raises(ValueError, match=message):
        BusSpec.parse(text)


def test_fresh_default_is_local_and_its_own():
    a = BusSpec.fresh_default(np.random.default_rng(5))
    b = BusSpec.fresh_default(np.random.default_rng(5))
    c = BusSpec.fresh_default(np.random.default_rng(6))
    assert a.channel == b.channel != c.channel                       # group from the seeded generator
    assert a.channel.startswith("ff11:")
    assert a.interface == "udp_multicast" and a.options["hop_limit"] == 0
    assert BusSpec.parse(str(a)) == a
    fresh = BusSpec.parse("udp_multicast")
    assert fresh.channel.startswith("ff11:") and fresh.options["hop_limit"] == 0
    assert fresh != BusSpec.parse("udp_multicast")


# ---------------------------------------------------------------------- python-can configuration
@pytest.fixture
def clean_can_config(monkeypatch, tmp_path: Path):
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    for name in ("CAN_INTERFACE", "CAN_CHANNEL", "CAN_CONFIG", "CAN_BITRATE"):
        monkeypatch.delenv(name, raising=False)
    return tmp_path


def test_config_spec_reads_the_environment(clean_can_config, monkeypatch):
    monkeypatch.setenv("CAN_INTERFACE", "virtual")
    monkeypatch.setenv("CAN_CHANNEL", "bench_env")
    monkeypatch.setenv("CAN_CONFIG", '{"bitrate": 500000}')
    spec = BusSpec.parse("config")
    assert (spec.interface, spec.channel, dict(spec.options)) == ("virtual", "bench_env", {"bitrate": 500000})
    assert BusSpec.parse(str(spec)) == spec                          # children get the resolved bus


def test_config_spec_reads_the_config_file_and_context(clean_can_config):
    (clean_can_config / ".canrc").write_text(
        "[default]\ninterface = virtual\nchannel = from_file\n\n[hil]\ninterface = socketcan\nchannel = can0\n")
    assert str(BusSpec.parse("config")) == "virtual:from_file"
    assert str(BusSpec.parse("config:hil")) == "socketcan:can0"


def test_config_spec_without_configuration_is_a_clear_error(clean_can_config):
    with pytest.raises(ValueError, match="names no usable interface"):
        BusSpec.parse("config")


def test_config_spec_obeys_the_local_only_rule(clean_can_config, monkeypatch):
    monkeypatch.setenv("CAN_INTERFACE", "udp_multicast")
    monkeypatch.setenv("CAN_CHANNEL", "ff15:7079:7468:6f6e:6465:6d6f:6d63:6173")  # python-can's default group
    monkeypatch.setenv("CAN_CONFIG", '{"port": 43000}')
    with pytest.raises(ValueError, match="must not leave the machine"):
        BusSpec.parse("config")
    monkeypatch.setenv("CAN_CHANNEL", "ff11::77")
    assert str(BusSpec.parse("config")) == "udp_multicast:[ff11::77]:43000"
    monkeypatch.delenv("CAN_CONFIG")
    with pytest.raises(ValueError, match="needs its own port"):
        BusSpec.parse("config")


# ---------------------------------------------------------------------- opened buses
def test_every_default_bus_has_hop_limit_zero_on_its_socket():
    specs = [
        BusSpec.parse("udp_multicast"),
        BusSpec.fresh_default(np.random.default_rng(1)),
        BusSpec("udp_multicast", "ff11::42", {"port": BusSpec.fresh_default().options["port"]}),
    ]
    for spec in specs:
        bus = open_bus(spec)
        try:
            assert spec.options["hop_limit"] == 0
            assert multicast_hop_limit(bus) == 0                      # the kernel's word, not ours
            with socket.fromfd(bus.fileno(), socket.AF_INET6, socket.SOCK_DGRAM) as sock:
                assert sock.getsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_HOPS) == 0
            assert bus.protocol == can.CanProtocol.CAN_FD              # DroneCAN over CAN FD by default
        finally:
            bus.shutdown()


def test_a_fresh_default_bus_can_carry_classic_frames():
    spec = BusSpec.parse("udp_multicast,fd=false")
    assert spec.options["fd"] is False and spec.options["hop_limit"] == 0
    assert BusSpec.parse(str(spec)) == spec                           # the controller gets the same bus
    with open_bus(spec) as bus:
        assert bus.protocol == can.CanProtocol.CAN_20
        assert not carries_fd(bus)
        assert multicast_hop_limit(bus) == 0
    with open_bus(BusSpec.parse("udp_multicast")) as bus:
        assert carries_fd(bus)
    with pytest.raises(ValueError, match="takes only fd"):
        BusSpec.parse("udp_multicast,port=43000")


def test_two_concurrent_runs_do_not_cross_talk():
    spec_a, spec_b = BusSpec.fresh_default(), BusSpec.fresh_default()
    assert spec_a != spec_b
    # a third run that happens to get the same port as the first, on its own group
    spec_c = BusSpec("udp_multicast", BusSpec.fresh_default().channel, {"port": spec_a.options["port"]})
    buses = {name: (open_bus(spec), open_bus(spec)) for name, spec in (("a", spec_a), ("b", spec_b), ("c", spec_c))}
    try:
        for n, name in enumerate(buses):
            buses[name][0].send(frame(n))
        for n, (name, (tx, rx)) in enumerate(buses.items()):
            assert received(rx) == [n], name
            assert received(tx) == [n], name                          # own echo only
    finally:
        for pair in buses.values():
            for bus in pair:
                bus.shutdown()


def test_virtual_bus_echoes_own_frames_like_udp_multicast():
    tx, rx = open_bus(BusSpec.parse("virtual:bench_test_echo")), open_bus(BusSpec.parse("virtual:bench_test_echo"))
    try:
        tx.send(frame(3))
        assert received(rx, 0.2) == [3] and received(tx, 0.2) == [3]
    finally:
        tx.shutdown()
        rx.shutdown()


@pytest.mark.socketcan
@pytest.mark.skipif(not os.path.exists("/sys/class/net/vcan0"), reason="no vcan0 on this machine")
def test_socketcan_vcan0():
    tx, rx = open_bus(BusSpec.parse("socketcan:vcan0")), open_bus(BusSpec.parse("socketcan:vcan0"))
    try:
        tx.send(frame(7))
        assert received(rx) == [7] and received(tx) == [7]
    finally:
        tx.shutdown()
        rx.shutdown()
