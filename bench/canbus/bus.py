"""Which CAN bus to use, as one line of text, and opening it with python-can.

A :class:`BusSpec` names a python-can interface, its channel and options.  Its
text form (``str(spec)``, read back by :meth:`BusSpec.parse`) is how the user
picks a bus on the command line or in a scenario and how the co-simulation
master hands the bus of a run to the processes it starts::

    udp_multicast                       a fresh default bus for this run (CAN FD frames)
    udp_multicast,fd=false              ... with classic 8-byte frames
    udp_multicast:[ff11::7a3c:1]:43000  the default kind of bus, group and port given
    socketcan:vcan0                     any python-can interface and channel ...
    pcan:PCAN_USBBUS1,bitrate=1000000   ... with options
    config  /  config:CONTEXT           python-can's own configuration (files,
                                        CAN_INTERFACE / CAN_CHANNEL / CAN_CONFIG)

The default bus is python-can's ``udp_multicast`` on an interface-local IPv6
group (ff11::/16) with ``hop_limit=0``: the kernel loops the datagrams back to
the sockets of this machine and never transmits them.  That rule is enforced
here (a spec asking for anything else needs ``allow_network=true``) and checked
on the opened socket itself.  On Linux that socket is the bench's own, not
python-can's: IPv6 only, bound to the group (no other host can reach it), with a
receive buffer sized for a run (:func:`receive_buffer_bytes`) and a count of what
the kernel dropped when it was full (:func:`kernel_drops`).  ``udp_multicast`` echoes a node's own frames back
to it; :class:`bench.canbus.node.Node` ignores them.

The default bus carries CAN FD frames (DroneCAN over CAN FD, as ArduPilot
speaks it on an FD bus): an ahrs.Solution is one frame instead of five.  Other
interfaces carry classic frames unless their spec says ``fd=true`` (python-can's
own option), so a classic-only ESC on ``socketcan:can0`` is spoken to as it expects.
Nodes follow the bus: :func:`carries_fd`.
"""
from __future__ import annotations

import contextlib
import ipaddress
import os
import socket
import stat
import struct
import sys
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Iterator, Mapping

import can
import numpy as np

DEFAULT_INTERFACE = "udp_multicast"
#: Option of the text form (not passed to python-can) that lifts the local-only rule.
ALLOW_NETWORK = "allow_network"
#: python-can interfaces whose channel is a serial port: one process owns it.
SERIAL_INTERFACES = frozenset({"slcan", "serial", "robotell", "seeedstudio"})
#: Receive buffer asked for the default bus's socket (bytes): about 5,000 datagrams, a quarter of a
#: second of a run's traffic (the kernel caps it at net.core.rmem_max; :func:`receive_buffer_bytes`).
RECEIVE_BUFFER_BYTES = 4 * 1024 * 1024
#: Linux socket options (not all in :mod:`socket`): receive time stamps (python-can asks for them),
#: socket memory counters, and the index of the drop counter in them (include/uapi/linux/sock_diag.h).
_SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)
_SO_MEMINFO = getattr(socket, "SO_MEMINFO", 55)
_SK_MEMINFO_DROPS = 8


@dataclass(frozen=True)
class BusSpec:
    """A CAN bus: python-can ``interface``, ``channel`` and extra ``options``.

    For ``udp_multicast`` the channel is the IPv6 multicast group, ``options``
    holds ``port`` (required) and ``hop_limit`` (always 0 unless
    ``allow_network``).  Equal specs open the same bus.
    """

    interface: str
    channel: str
    options: Mapping[str, Any] = field(default_factory=dict)
    allow_network: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.interface, str) or not self.interface:
            raise ValueError(f"bus spec: interface must be a non-empty string, got {self.interface!r}")
        if self.interface not in can.interfaces.VALID_INTERFACES:
            raise ValueError(
                f"bus spec: unknown python-can interface {self.interface!r}; expected one of "
                f"{', '.join(sorted(can.interfaces.VALID_INTERFACES))}"
            )
        options = dict(self.options)
        channel = "" if self.channel is None else str(self.channel)
        if self.interface == DEFAULT_INTERFACE:
            channel, options = _check_multicast(channel, options, self.allow_network)
        for key, value in options.items():
            if not isinstance(value, (bool, int, float, str)) or (isinstance(value, str) and set(value) & set(",=")):
                raise ValueError(
                    f"bus spec: option {key}={value!r} cannot be written as text (expected a number, "
                    "true/false or a string without ',' and '=')"
                )
        object.__setattr__(self, "channel", channel)
        object.__setattr__(self, "options", MappingProxyType(dict(sorted(options.items()))))

    def __hash__(self) -> int:
        return hash((self.interface, self.channel, tuple(self.options.items()), self.allow_network))

    @property
    def carries_fd(self) -> bool:
        """Whether the bus carries CAN FD frames: udp_multicast unless ``fd=false``, others with ``fd=true``."""
        return bool(self.options.get("fd", self.interface == DEFAULT_INTERFACE))

    # ------------------------------------------------------------------ text form
    @classmethod
    def parse(cls, text: str) -> BusSpec:
        """Read a spec from its text form (see the module docstring)."""
        if not isinstance(text, str) or not text.strip():
            raise ValueError(f"bus spec: expected text such as 'udp_multicast' or 'socketcan:vcan0', got {text!r}")
        text = text.strip()
        head, *pairs = text.split(",")
        options = dict(_parse_option(pair, text) for pair in pairs)
        allow = bool(options.pop(ALLOW_NETWORK, False))
        interface, _, rest = head.partition(":")
        if interface == "config":
            return cls.from_config(rest or None, allow_network=allow, **options)
        if interface == DEFAULT_INTERFACE:
            if not rest:
                fd = options.pop("fd", True)
                if options or not isinstance(fd, bool):
                    raise ValueError(f"bus spec {text!r}: a fresh udp_multicast bus takes only fd=true/false; "
                                     "other options need a group and port: udp_multicast:[GROUP]:PORT,...")
                return cls.fresh_default(fd=fd)
            channel, port = _split_group_port(rest, text)
            options["port"] = port
            return cls(interface, channel, options, allow)
        return cls(interface, rest, options, allow)

    def __str__(self) -> str:
        options = dict(self.options)
        if self.interface == DEFAULT_INTERFACE:
            head = f"{self.interface}:[{self.channel}]:{options.pop('port')}"
            if options.get("hop_limit") == 0:
                del options["hop_limit"]
        else:
            head = f"{self.interface}:{self.channel}" if self.channel else self.interface
        if self.allow_network:
            options[ALLOW_NETWORK] = True
        return ",".join([head] + [f"{key}={_format_value(value)}" for key, value in options.items()])

    # ------------------------------------------------------------------ constructors
    @classmethod
    def fresh_default(cls, rng: np.random.Generator | None = None, *, fd: bool = True) -> BusSpec:
        """A default bus of its own for this run: a random ff11::/16 group and a free port
        (CAN FD frames, or classic ones with ``fd=False``).

        The group comes from ``rng`` (a fresh unseeded generator if None), the
        port from the kernel (a UDP port nobody on this machine has bound).
        Runs with different groups and ports never hear each other.
        """
        rng = np.random.default_rng() if rng is None else rng
        low = int(rng.integers(1, 2**63, dtype=np.int64))
        group = ipaddress.IPv6Address((0xFF11 << 112) | low).compressed
        options = {"port": _free_udp_port(), "hop_limit": 0}
        if not fd:
            options["fd"] = False
        return cls(DEFAULT_INTERFACE, group, options)

    @classmethod
    def from_config(cls, context: str | None = None, *, allow_network: bool = False, **overrides: Any) -> BusSpec:
        """The bus of python-can's own configuration (``can.util.load_config``)."""
        try:
            config = dict(can.util.load_config(context=context))
        except can.CanInterfaceNotImplementedError as exc:
            raise ValueError(
                "bus spec 'config': python-can's configuration names no usable interface "
                "(set CAN_INTERFACE/CAN_CHANNEL/CAN_CONFIG or write ~/.canrc / can.ini)"
            ) from exc
        config.update(overrides)
        interface = config.pop("interface")
        channel = config.pop("channel", "")
        if interface == DEFAULT_INTERFACE and "port" not in config:
            raise ValueError(
                "bus spec 'config': udp_multicast needs its own port (python-can's default port is shared by "
                "every run): add it, e.g. CAN_CONFIG='{\"port\": 43000}'"
            )
        return cls(interface, "" if channel is None else str(channel), config, allow_network)


def open_bus(spec: BusSpec) -> can.BusABC:
    """Open the bus of ``spec`` with python-can (CAN FD on udp_multicast unless ``fd=false``).

    Everything is in the spec: python-can's configuration files are not merged
    in again (``config`` specs have read them already), so every process given
    the same spec text opens the same bus.  Other interfaces are opened with
    ``receive_own_messages=True`` (unless the spec says otherwise), so every
    node sees its own frames as on udp_multicast and a logger on one node
    records the whole bus.
    """
    kwargs = dict(spec.options)
    if spec.interface == DEFAULT_INTERFACE:
        kwargs.setdefault("fd", True)
    else:
        kwargs.setdefault("receive_own_messages", True)
    if spec.interface == "slcan":               # python-can's, reading the port a line at a time (canbus.slcan)
        from .slcan import SlcanBus

        bus = SlcanBus(channel=spec.channel, **kwargs)
    else:
        bus = can.Bus(channel=spec.channel or None, interface=spec.interface, ignore_config=True, **kwargs)
    if spec.interface == DEFAULT_INTERFACE:
        try:
            _harden_multicast(bus, spec)
        except BaseException:
            bus.shutdown()
            raise
    return bus


@contextlib.contextmanager
def opened(spec: BusSpec) -> Iterator[can.BusABC]:
    """:func:`open_bus` as a context manager whose exit survives a bus that failed: a serial adapter
    unplugged in the middle of a run cannot take slcan's closing command, and its port is closed
    anyway (the error that ended the run stays the one reported)."""
    bus = open_bus(spec)
    try:
        yield bus
    finally:
        try:
            bus.shutdown()
        except can.CanError:
            port = getattr(bus, "serialPortOrig", None)
            if port is not None:
                port.close()


def carries_fd(bus: can.BusABC) -> bool:
    """Whether nodes on ``bus`` send CAN FD frames (the bus was opened for CAN FD)."""
    return bus.protocol in (can.CanProtocol.CAN_FD, can.CanProtocol.CAN_FD_NON_ISO)


def multicast_hop_limit(bus: can.BusABC) -> int:
    """The IPv6 multicast hop limit set on the socket of an opened udp_multicast bus."""
    with socket.fromfd(bus.fileno(), socket.AF_INET6, socket.SOCK_DGRAM) as sock:
        return struct.unpack("@i", sock.getsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_HOPS, 4))[0]


# ---------------------------------------------------------------------- helpers
def _check_multicast(channel: str, options: dict[str, Any], allow_network: bool) -> tuple[str, dict[str, Any]]:
    where = f"bus spec udp_multicast:[{channel}]"
    try:
        group = ipaddress.ip_address(channel.strip("[]"))
    except ValueError as exc:
        raise ValueError(f"{where}: the channel must be a multicast group address such as ff11::1") from exc
    if not group.is_multicast:
        raise ValueError(f"{where}: {group} is not a multicast address")
    if not allow_network and (group.version != 6 or (group.packed[1] & 0x0F) != 1):
        raise ValueError(
            f"{where}: frames must not leave the machine: expected an interface-local IPv6 group "
            "(ff11::/16), or add allow_network=true"
        )
    options.setdefault("hop_limit", 0)
    for key, kind, expected in (("hop_limit", int, "an integer"), ("fd", bool, "true or false")):
        value = options.get(key, kind())
        if isinstance(value, bool) is not (kind is bool) or not isinstance(value, kind):
            raise ValueError(f"{where}: {key}={value!r}, expected {expected}")
    if options["hop_limit"] != 0 and not allow_network:
        raise ValueError(f"{where}: hop_limit={options['hop_limit']!r}, expected 0 (or add allow_network=true)")
    port = options.get("port")
    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise ValueError(f"{where}: expected a UDP port 1..65535, got {port!r}")
    return group.compressed, options


def _split_group_port(rest: str, text: str) -> tuple[str, int]:
    if not rest.startswith("["):
        raise ValueError(f"bus spec {text!r}: expected udp_multicast:[GROUP]:PORT, e.g. udp_multicast:[ff11::1]:43000")
    group, _, port = rest[1:].partition("]")
    if not port.startswith(":") or not port[1:].isdigit():
        raise ValueError(f"bus spec {text!r}: expected a port after the group: udp_multicast:[{group}]:PORT")
    return group, int(port[1:])


def _parse_option(pair: str, text: str) -> tuple[str, Any]:
    key, sep, value = pair.partition("=")
    if not sep or not key.strip():
        raise ValueError(f"bus spec {text!r}: expected key=value after a comma, got {pair!r}")
    value = value.strip()
    lowered = value.lower()
    if lowered in ("true", "false"):
        return key.strip(), lowered == "true"
    for convert in (int, float):
        try:
            return key.strip(), convert(value)
        except ValueError:
            pass
    return key.strip(), value


def _format_value(value: Any) -> str:
    return ("true" if value else "false") if isinstance(value, bool) else str(value)


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET6, socket.SOCK_DGRAM) as sock:
        sock.bind(("::", 0))
        return sock.getsockname()[1]


def _harden_multicast(bus: can.BusABC, spec: BusSpec) -> None:
    """Give a local-only bus a socket of its own (see :func:`_group_socket`); check its hop limit."""
    if spec.allow_network:
        return
    if sys.platform.startswith("linux"):
        _rebind_to_group(bus, spec)
    if multicast_hop_limit(bus) != 0:
        raise can.CanInitializationError(
            f"{spec}: the opened socket has IPV6_MULTICAST_HOPS != 0; refusing to send frames off the machine"
        )


def _rebind_to_group(bus: can.BusABC, spec: BusSpec) -> None:
    """Swap python-can's socket (bound to ``[::]:port``, IPv4 and IPv6 of every interface) for
    :func:`_group_socket`, under the same file descriptor (python-can's bus keeps using it)."""
    fd = bus.fileno()
    with socket.socket(fileno=os.dup(fd)) as current:
        timestamps = current.getsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS)   # python-can's recv expects them
    interface = _loopback_interface(spec.channel)
    with _group_socket(spec.channel, spec.options["port"], interface, bool(timestamps)) as sock:
        os.dup2(sock.fileno(), fd, inheritable=False)


def _group_socket(group: str, port: int, interface: int, timestamps: bool) -> socket.socket:
    """A UDP socket that hears only datagrams sent to ``[group]:port`` on this machine.

    IPv6 only (IPV6_V6ONLY: no IPv4 datagram reaches it), bound to the group
    address on ``interface`` (a datagram to another group, or a unicast one to the
    port, finds no socket), hop limit 0 and the same interface for sending.  The
    kernel drops interface-local (ff11::/16) multicast that arrives from a wire, so
    only processes of this machine can reach it.  The receive buffer is asked for
    :data:`RECEIVE_BUFFER_BYTES`.  (No SO_RXQ_OVFL: python-can's recv refuses any
    ancillary data but the time stamp; :func:`kernel_drops` reads the count instead.)
    """
    sock = socket.socket(socket.AF_INET6, socket.SOCK_DGRAM)
    try:
        sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
        sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_HOPS, 0)
        sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_IF, interface)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if hasattr(socket, "SO_REUSEPORT"):
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        if timestamps:
            sock.setsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS, 1)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
        sock.bind((group, port, 0, interface))
        sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_JOIN_GROUP,
                        socket.inet_pton(socket.AF_INET6, group) + struct.pack("@I", interface))
    except OSError as exc:
        sock.close()
        raise can.CanInitializationError(f"cannot bind a socket to [{group}]:{port}: {exc}") from exc
    return sock


def _loopback_interface(group: str, timeout_s: float = 1.0) -> int:
    """The index of the interface on which the kernel loops a datagram to ``group`` back.

    It is the interface of the multicast route, the one python-can's own sockets
    send on and join; learnt by sending one empty datagram (hop limit 0) to the
    group on a port of a probe socket and reading its IPV6_PKTINFO.
    """
    target = socket.inet_pton(socket.AF_INET6, group)
    with socket.socket(socket.AF_INET6, socket.SOCK_DGRAM) as probe:
        try:
            probe.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
            probe.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_HOPS, 0)
            probe.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_RECVPKTINFO, 1)
            probe.bind(("::", 0))
            probe.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_JOIN_GROUP, target + struct.pack("@I", 0))
            probe.settimeout(timeout_s)
            probe.sendto(b"", (group, probe.getsockname()[1]))
            while True:                                  # skip anything else sent to the probe's port
                _, ancillary, _, _ = probe.recvmsg(1, socket.CMSG_SPACE(20))
                for level, kind, data in ancillary:
                    if (level, kind) == (socket.IPPROTO_IPV6, socket.IPV6_PKTINFO) and data[:16] == target:
                        return struct.unpack_from("@I", data, 16)[0]
        except OSError as exc:                           # socket.timeout included
            raise can.CanInitializationError(
                f"multicast to {group} (hop limit 0) does not loop back on this machine: {exc}") from exc


def _socket_of(bus: can.BusABC) -> socket.socket | None:
    """A duplicate of the bus's socket (close it after use), None if the bus has none (an interface
    without a descriptor, or one whose descriptor is not a socket: slcan's serial port)."""
    try:
        fd = bus.fileno()
    except (NotImplementedError, can.CanOperationError):
        return None
    if fd < 0 or not stat.S_ISSOCK(os.fstat(fd).st_mode):
        return None
    return socket.socket(fileno=os.dup(fd))


def serial_pending(bus: can.BusABC) -> bool:
    """Whether the serial port of a serial-line bus (python-can's ``slcan``) holds bytes not read yet: there,
    ``recv(0)`` returns None for a line that is no frame (the adapter's acknowledgement of a frame sent)
    although frames may follow it.  False for every other bus."""
    port = getattr(bus, "serialPortOrig", None)
    return port is not None and port.in_waiting > 0


def receive_buffer_bytes(bus: can.BusABC) -> int | None:
    """The receive buffer the kernel granted to the bus's socket (bytes, SO_RCVBUF), None if unknown."""
    sock = _socket_of(bus)
    if sock is None:
        return None
    with sock:
        return sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)


def kernel_drops(bus: can.BusABC) -> int | None:
    """Datagrams (frames) the kernel dropped on the bus's socket since it was opened: its receive
    buffer was full, the bus is overloaded (Linux SO_MEMINFO, ``sk_drops``); None where unknown."""
    sock = _socket_of(bus) if sys.platform.startswith("linux") else None
    if sock is None:
        return None
    with sock:
        try:
            info = sock.getsockopt(socket.SOL_SOCKET, _SO_MEMINFO, 4 * (_SK_MEMINFO_DROPS + 1))
        except OSError:
            return None
    return struct.unpack_from("@I", info, 4 * _SK_MEMINFO_DROPS)[0] if len(info) > 4 * _SK_MEMINFO_DROPS else None
