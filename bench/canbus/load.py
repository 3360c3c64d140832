"""Bus load: what a run's traffic takes of a CAN bus's bit time, classic or CAN FD.

The traffic is a list of :class:`Stream` (one message of one node, its frames as
the bus carries them in :data:`DRY_RUN_S` of simulated time): :func:`bench.cosim.traffic.traffic`
records it from a run's own restbus and the shipped controller, not from a table of rates.

Bits on the wire per frame (29-bit ids; ISO 11898-1), :func:`frame_bits`:

* classic CAN: 67 + 8 n bits of frame and interframe space for n data bytes, plus
  stuff bits: at worst floor((53 + 8 n) / 4) (one per 4 bits after the first of the 54 + 8 n
  stuffed ones), exactly :func:`stuff_bits` for a given frame (its CRC-15 computed);
* CAN FD with bit rate switch: 36 bits of arbitration (SOF to BRS) and 13 of CRC
  delimiter, ACK, EOF and interframe space at the nominal rate; ESI, DLC, the data, the
  stuff count (4) and the CRC (17 bits up to 16 data bytes, 21 above) with its fixed
  stuff bits (6, 7) at the data rate; dynamic stuff bits at worst one per 4 bits of
  each phase.

The load is the bus time of one second of traffic (worst-case stuffing; for classic
CAN also the frames' own stuffing, "expected").  A real bus (any interface but the
virtual ``udp_multicast``) above :data:`REFUSE_PCT` cannot carry the run: refused;
above :data:`WARN_PCT` it is said.  The bit rates are the spec's ``bitrate`` and
``data_bitrate`` (python-can's options); a spec without them is taken at
:data:`DEFAULT_BITRATE` / :data:`DEFAULT_DATA_BITRATE`, and says so.
"""
from __future__ import annotations

import collections
from dataclasses import dataclass, field
from typing import Iterable


#: Simulated time a traffic is recorded over (s): a whole number of every period of the bus.
DRY_RUN_S = 1.0
DEFAULT_BITRATE = 1_000_000          # bit/s: DroneCAN's usual classic CAN rate
DEFAULT_DATA_BITRATE = 5_000_000     # bit/s: a CAN FD data phase
WARN_PCT = 50.0
REFUSE_PCT = 100.0
#: Interfaces that are no wire: no bit rate bounds them (the load is what a wire would carry).
VIRTUAL_INTERFACES = frozenset({"udp_multicast", "virtual"})

_CRC15_POLY = 0x4599
_FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)


# ---------------------------------------------------------------------- bits of one frame
def fd_length(n: int) -> int:
    """The data length a CAN FD frame carries for ``n`` bytes (the next valid DLC length)."""
    return next(length for length in _FD_LENGTHS if length >= n)


def _classic_bits(arbitration_id: int, data: bytes) -> list[int]:
    """SOF to the end of the data field of a classic extended frame (the bits the CRC covers)."""
    def bits(value: int, width: int) -> list[int]:
        return [(value >> i) & 1 for i in range(width - 1, -1, -1)]
    return ([0] + bits(arbitration_id >> 18, 11) + [1, 1] + bits(arbitration_id & 0x3FFFF, 18) + [0, 0, 0]
            + bits(len(data), 4) + [b for byte in data for b in bits(byte, 8)])


def _crc15(bits: list[int]) -> list[int]:
    crc = 0
    for bit in bits:
        feedback = bit ^ ((crc >> 14) & 1)
        crc = (crc << 1) & 0x7FFF
        if feedback:
            crc ^= _CRC15_POLY
    return [(crc >> i) & 1 for i in range(14, -1, -1)]


def stuff_bits(arbitration_id: int, data: bytes) -> int:
    """The stuff bits of a classic extended frame as it goes on the wire (SOF to the CRC)."""
    stream = _classic_bits(arbitration_id, data)
    stream += _crc15(stream)
    count, run, last = 0, 0, None
    for bit in stream:
        run = run + 1 if bit == last else 1
        last = bit
        if run == 5:                      # a complement goes in, and starts the next run
            count += 1
            last, run = 1 - bit, 1
    return count


def frame_bits(n: int, *, fd: bool = False, brs: bool = True, worst: bool = True) -> tuple[int, int]:
    """(bits at the nominal rate, bits at the data rate) of one 29-bit-id frame of ``n`` data bytes,
    with worst-case stuffing (``worst``) or none; classic frames have no data-rate bits."""
    if not fd:
        return 67 + 8 * n + ((53 + 8 * n) // 4 if worst else 0), 0
    n = fd_length(n)
    arbitration, tail = 36, 13
    data_field = 5 + 8 * n
    crc = (4 + 17 + 6) if n <= 16 else (4 + 21 + 7)
    stuffed = ((arbitration - 1) // 4, data_field // 4) if worst else (0, 0)
    nominal, fast = arbitration + stuffed[0] + tail, data_field + stuffed[1] + crc
    return (nominal + fast, 0) if not brs else (nominal, fast)


# ---------------------------------------------------------------------- the traffic of a run
@dataclass
class Stream:
    """One message of one node on the bus: transfers and frames per second, and the frames' sizes."""

    node_id: int
    type_name: str
    transfers_per_s: float = 0.0
    frames: list[tuple[int, bytes]] = field(default_factory=list)    # (arbitration id, data) in DRY_RUN_S

    @property
    def frames_per_s(self) -> float:
        return len(self.frames) / DRY_RUN_S


# ---------------------------------------------------------------------- the load
@dataclass(frozen=True)
class Load:
    """The load of a run's traffic on one bus (see the module docstring)."""

    bus: str
    real: bool                        # a wire (the rate bounds it), not the virtual bus
    fd: bool
    bitrate: int
    data_bitrate: int | None
    assumed: bool                     # the rates are not in the spec
    streams: tuple[Stream, ...]
    worst_s: tuple[float, ...]        # bus time per second of each stream, worst-case stuffing
    expected_s: tuple[float, ...] | None     # classic CAN: the frames' own stuffing

    @property
    def frames_per_s(self) -> float:
        return sum(s.frames_per_s for s in self.streams)

    @property
    def worst_pct(self) -> float:
        return 100.0 * sum(self.worst_s)

    @property
    def expected_pct(self) -> float | None:
        return None if self.expected_s is None else 100.0 * sum(self.expected_s)

    @property
    def rate_text(self) -> str:
        text = f"{self.bitrate / 1e6:g} Mbit/s" + (f" / {self.data_bitrate / 1e6:g} Mbit/s data, CAN FD" if self.fd
                                                    else " classic CAN")
        return text + (" (assumed: the spec gives no bitrate)" if self.assumed else "")

    def problem(self) -> str | None:
        """Why the run cannot go on this bus (a real bus over :data:`REFUSE_PCT`), None if it can."""
        if self.real and self.worst_pct > REFUSE_PCT:
            return (f"{self.bus}: the run's traffic needs {self.worst_pct:.0f} % of {self.rate_text} "
                    f"({self.frames_per_s:.0f} frames/s, worst-case bit stuffing): it cannot fit; use a faster bus "
                    f"(bitrate=1000000) or fewer messages")
        return None

    def lines(self) -> list[str]:
        """What a run prints at its start: the load, a warning above :data:`WARN_PCT`."""
        expected = f", {self.expected_pct:.1f} % with the frames' own stuffing" if self.expected_s else ""
        where = "" if self.real else " if it were a wire (the virtual bus has no bit rate)"
        out = [f"bus load: {self.worst_pct:.1f} % of {self.rate_text}{where} (worst-case bit stuffing{expected}; "
               f"{self.frames_per_s:.0f} frames/s)"]
        if self.worst_pct > WARN_PCT:
            out.append(f"warning: the bus load is above {WARN_PCT:g} %: frames of lower priority wait, the "
                       "controller's answers may come late (summary.json bus_load gives it by message)")
        return out

    def summary(self) -> dict:
        """summary.json's ``counters.bus_load``."""
        return {
            "bitrate": self.bitrate, "data_bitrate": self.data_bitrate, "fd": self.fd, "assumed": self.assumed,
            "real_bus": self.real, "frames_per_s": round(self.frames_per_s, 1),
            "load_worst_pct": round(self.worst_pct, 2),
            "load_expected_pct": None if self.expected_s is None else round(self.expected_pct, 2),
            "messages": [{"node_id": s.node_id, "type": s.type_name, "transfers_per_s": round(s.transfers_per_s, 2),
                          "frames_per_s": round(s.frames_per_s, 2), "load_worst_pct": round(100 * w, 3)}
                         for s, w in zip(self.streams, self.worst_s)],
        }


def _frame_time_s(data: bytes, fd: bool, bitrate: int, data_bitrate: int | None) -> float:
    nominal, fast = frame_bits(len(data), fd=fd)
    return nominal / bitrate + (fast / data_bitrate if fast else 0.0)


def bus_load(streams: Iterable[Stream], spec) -> Load:
    """The load of the traffic ``streams`` on the bus of ``spec`` (a :class:`bench.canbus.bus.BusSpec`)."""
    fd = spec.carries_fd
    given = spec.options.get("bitrate")
    bitrate = int(given or DEFAULT_BITRATE)
    data_bitrate = int(spec.options.get("data_bitrate") or DEFAULT_DATA_BITRATE) if fd else None
    assumed = given is None or (fd and spec.options.get("data_bitrate") is None)
    streams = list(streams)
    worst = tuple(sum(_frame_time_s(d, fd, bitrate, data_bitrate) for _, d in s.frames) / DRY_RUN_S for s in streams)
    expected = None if fd else tuple(
        sum(frame_bits(len(d), worst=False)[0] + stuff_bits(a, d) for a, d in s.frames) / bitrate / DRY_RUN_S
        for s in streams)
    return Load(str(spec), spec.interface not in VIRTUAL_INTERFACES, fd, bitrate, data_bitrate, assumed,
                tuple(streams), worst, expected)


def by_type(load: Load) -> dict[str, float]:
    """Frames per second of each message type (all nodes)."""
    out: dict[str, float] = collections.defaultdict(float)
    for s in load.streams:
        out[s.type_name] += s.frames_per_s
    return dict(out)
