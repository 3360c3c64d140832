"""python-can's ``slcan`` bus, reading the serial port as fast as the adapter fills it.

python-can 4.6's :class:`can.interfaces.slcan.slcanBus` reads its port one byte per call (a ``select``
and a ``read`` each): a classic DroneCAN frame is a line of about 27 characters, so the bench paid about
240 us of CPU per frame received through a CANable, a fifth of a core at the 770 frames/s of a run with
four real ESCs, and fell behind real time on a loaded machine.  :class:`SlcanBus` reads every byte the
port holds in one call and keeps the rest for the next line (python-can has merged the same change for a
later release); everything else (opening, bitrates, sending, parsing a line) is python-can's.
"""
from __future__ import annotations

import serial
from can.exceptions import error_check
from can.interfaces.slcan import slcanBus

#: The characters that end an slcan line: a frame or an acknowledgement (CR), an error (BEL).
_TERMINATORS = (slcanBus._OK, slcanBus._ERROR)


class SlcanBus(slcanBus):
    """:class:`slcanBus` whose reads take whatever the serial port holds at once."""

    def _read(self, timeout: float | None) -> str | None:
        deadline = serial.Timeout(timeout)
        port = self.serialPortOrig
        with error_check("Could not read from serial device"):
            while True:
                line = self._next_line()
                if line is not None:
                    return line
                chunk = port.read(port.in_waiting or 1)     # one byte waits up to the port's timeout
                if chunk:
                    self._buffer.extend(chunk)
                elif deadline.expired():
                    return None

    def _next_line(self) -> str | None:
        """The first whole line of the buffer, terminator included, taken out of it; None without one."""
        ends = [i for i in (self._buffer.find(t) for t in _TERMINATORS) if i >= 0]
        if not ends:
            return None
        end = min(ends) + 1
        line = self._buffer[:end].decode()
        del self._buffer[:end]
        return line
