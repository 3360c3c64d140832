"""The bench's own attack surface: which sockets a run opens, where frames can go, what of a
scenario file is ever executed.  Sockets are read from /proc (Linux).
"""
from __future__ import annotations

import ast
import json
import re
import shlex
import socket
import sys
from pathlib import Path

import can
import msgpack
import pytest

from bench.canbus.bus import BusSpec, multicast_hop_limit, open_bus
from bench.cli import main
from bench.scenario.loader import Run, load
from support.processes import BenchProcess, children, quiet_scenario
from support.paths import ROOT

BENCH = ROOT / "bench"
pytestmark = pytest.mark.skipif(not Path("/proc/net/udp6").exists(), reason="reads /proc (Linux)")
TCP_LISTEN = "0A"


def socket_inodes(pid: int) -> set[int]:
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = fd.readlink().as_posix()
        except (FileNotFoundError, OSError):
            continue
        if m := re.fullmatch(r"socket:\[(\d+)\]", target):
            inodes.add(int(m.group(1)))
    return inodes


def proc_net(kind: str) -> list[dict]:
    """Rows of /proc/net/{kind} and {kind}6: local address (hex), port, state, inode."""
    rows = []
    for table in (f"/proc/net/{kind}", f"/proc/net/{kind}6"):
        for line in Path(table).read_text().splitlines()[1:]:
            f = line.split()
            address, port = f[1].rsplit(":", 1)
            rows.append({"table": table, "address": address, "port": int(port, 16), "state": f[3], "inode": int(f[9])})
    return rows


def loopback(address_hex: str) -> bool:
    return address_hex in ("0100007F", "00000000000000000000000001000000")


@pytest.fixture
def running_bench(tmp_path):
    b = BenchProcess(quiet_scenario(tmp_path, 120.0), tmp_path / "run")
    b.wait_stepping(rows=100)
    yield b
    b.proc.terminate()
    b.wait()


# ---------------------------------------------------------------------- sockets
def test_a_run_opens_no_tcp_socket_and_only_its_bus_port_over_udp(running_bench):
    b = running_bench
    pids = [b.proc.pid, *children(b.proc.pid)]
    assert len(pids) == 2                                    # the bench and its controller
    port = int(re.search(r"\]:(\d+)", (b.out / "controller.log").read_text()).group(1))
    ours = set().union(*(socket_inodes(p) for p in pids))
    assert not [r for r in proc_net("tcp") if r["inode"] in ours]                     # no TCP at all
    assert not [r for r in proc_net("tcp") if r["inode"] in ours and r["state"] == TCP_LISTEN]
    udp = [r for r in proc_net("udp") if r["inode"] in ours]
    assert len(udp) == 2 and {r["port"] for r in udp} == {port}                        # one bus socket each
    assert {r["table"] for r in udp} == {"/proc/net/udp6"}


def test_the_bus_socket_takes_no_unicast_datagram():
    spec = BusSpec.fresh_default()
    with open_bus(spec) as bus:
        frame = {"timestamp": 0.0, "arbitration_id": 0x123, "is_extended_id": True, "is_remote_frame": False,
                 "is_error_frame": False, "channel": None, "dlc": 1, "data": b"\x01", "is_fd": False,
                 "bitrate_switch": False, "error_state_indicator": False}
        # python-can binds [::]:port; bench.canbus.bus attaches a socket filter that keeps only
        # datagrams addressed to the run's interface-local group
        for family, address in ((socket.AF_INET6, "::1"), (socket.AF_INET, "127.0.0.1")):
            with socket.socket(family, socket.SOCK_DGRAM) as sender:
                sender.sendto(msgpack.packb(frame, use_bin_type=True), (address, spec.options["port"]))
        received = bus.recv(0.5)
        assert received is None, f"a unicast datagram became the frame {received}"
        with open_bus(spec) as member:                      # while the group's frames still arrive
            member.send(can.Message(arbitration_id=0x456, is_extended_id=True, data=b"\x02"))
        assert bus.recv(1.0).arbitration_id == 0x456


def test_every_default_bus_has_hop_limit_zero(running_bench):
    assert Run().bus == "udp_multicast"
    of_the_run = re.search(r"node 10 on (\S+);", (running_bench.out / "controller.log").read_text()).group(1)
    for spec in (BusSpec.parse("udp_multicast"), BusSpec.fresh_default(),
                 BusSpec.parse("udp_multicast:[ff11::77]:47123"), BusSpec.parse(of_the_run)):
        assert spec.options["hop_limit"] == 0 and spec.channel.startswith("ff11:")
        with open_bus(spec) as bus:
            assert multicast_hop_limit(bus) == 0
    for text in ("udp_multicast:[ff11::77]:47123,hop_limit=1", "udp_multicast:[ff02::1]:47123",
                 "udp_multicast:[239.0.0.1]:47123"):
        with pytest.raises(ValueError, match="allow_network"):
            BusSpec.parse(text)


# ---------------------------------------------------------------------- nothing from a scenario is executed
def test_the_controller_command_line_runs_without_a_shell(tmp_path):
    record, canary = tmp_path / "argv.json", tmp_path / "canary"
    writer = f"import json, sys; open({str(record)!r}, 'w').write(json.dumps(sys.argv[1:]))"
    command = (f"{shlex.quote(sys.executable)} -c {shlex.quote(writer)} ; touch {canary} $(touch {canary}) "
               f"`touch {canary}` | touch {canary} && touch {canary}")
    scenario = tmp_path / "shell.toml"
    scenario.write_text(quiet_scenario(tmp_path, 10.0).read_text().replace(
        "[run]\n", "[run]\ncontroller = '''" + command + "'''\nstartup_timeout_s = 5.0\n", 1))
    assert load(scenario).run.controller == command
    status = main(["run", str(scenario), "--out", str(tmp_path / "run"), "-q"])
    assert status == 3                                          # it exited before speaking on the bus
    argv = json.loads(record.read_text())
    assert argv[:3] == [";", "touch", str(canary)] and "$(touch" in argv and "|" in argv and "&&" in argv
    assert not canary.exists()                                  # no shell ever saw the line


def calls(tree: ast.AST) -> set[str]:
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
                names.add(f"{f.value.id}.{f.attr}")
            elif isinstance(f, ast.Name):
                names.add(f.id)
            for kw in node.keywords:
                if kw.arg == "shell" and not (isinstance(kw.value, ast.Constant) and kw.value.value is False):
                    names.add("shell=")
    return names


def test_the_package_starts_processes_in_known_places_and_never_through_a_shell_or_eval():
    starters = {}
    for path in sorted(BENCH.rglob("*.py")):
        found = calls(ast.parse(path.read_text())) & {
            "subprocess.Popen", "subprocess.run", "subprocess.call", "subprocess.check_call", "subprocess.check_output",
            "os.system", "os.popen", "os.execv", "os.execvp", "os.spawnv", "eval", "exec", "shell=", "pickle.loads"}
        if found:
            starters[path.relative_to(BENCH).as_posix()] = found
    assert starters == {
        "cosim/process.py": {"subprocess.Popen"},            # the controller command line, argv, no shell
        "fmu/build.py": {"subprocess.run"},                  # the C compiler, argv built by the bench
        "benchmarks/bus.py": {"subprocess.Popen"},           # benchmark peers: sys.executable -m ...
        "benchmarks/reaction.py": {"subprocess.Popen"},      # bench run as a user starts it: sys.executable -m ...
        "benchmarks/pingpong.py": {"subprocess.Popen", "subprocess.run"},   # the floor's two sides: sys.executable
        "benchmarks/startup.py": {"subprocess.run"},         # bench run and bare interpreters: sys.executable ...
        "canbus/compiled.py": {"exec"},                      # code generated from DSDL definitions, as
    }                                                        # dataclasses do; never from bus data
