"""The serial rig backend: the protocol of :mod:`smabundle.rt.protocol` over pyserial.

Per tick: ``read()`` sends ``S`` (seq k) and waits, at most ``timeout_s``, for ``M`` (seq k);
``write(v)`` sends ``C`` (seq k, v). Link faults (``docs/rig-protocol.md``, "Safety policy"):

* the wait is ``timeout_s`` from the deadline: a tick that began late waits that much less
  (``tick_started``), down to 20 % of ``timeout_s``;
* a lost or late reply gives a *stale* sample (the previous one, flagged in the log);
  ``max_missed`` stale ticks in a row are a ``timeout`` fault;
* ``crc_burst`` frames with a bad CRC within the last ``crc_window`` ticks are a
  ``checksum`` fault;
* the port vanishing or an OS error is a ``disconnect`` fault;
* a rig that reports a different last command than the one sent ``max_missed`` ticks in
  a row is a ``protocol`` fault (commands are being lost).
"""

from __future__ import annotations

import math
import select
import time
from collections import deque

from ...errors import ConfigError
from .. import protocol as pr
from ..safety import FaultError
from .base import Backend, Sample


class SerialBackend(Backend):
    """A microcontroller rig (or ``smabundle rig-sim``) on a serial port.

    Parameters
    ----------
    port : str
        Device path (``/dev/ttyACM0``, a pty slave printed by ``smabundle rig-sim``).
    baud : int
        Baud rate (ignored by ptys and USB CDC devices).
    timeout_s : float
        Longest wait for a measurement each tick, s (default 60 % of a 200 Hz period).
    max_missed : int
        Stale ticks in a row that make a ``timeout`` fault.
    crc_burst, crc_window : int
        ``crc_burst`` bad CRCs within ``crc_window`` ticks make a ``checksum`` fault.
    connect_timeout_s : float
        Wait for the ident reply at ``open()``, s.
    poll : bool
        Busy-poll for the reply instead of sleeping in ``select``: no wake-up latency of the
        OS (milliseconds, at times, on a loaded virtual machine), at the price of one core
        busy for the round trip of every tick.
    """

    name = "serial"

    def __init__(
        self,
        port: str,
        baud: int = 115200,
        timeout_s: float = 0.003,
        max_missed: int = 3,
        crc_burst: int = 3,
        crc_window: int = 50,
        connect_timeout_s: float = 2.0,
        poll: bool = False,
    ) -> None:
        if not port:
            raise ConfigError("the serial backend needs a port: --backend serial:PORT")
        if not isinstance(baud, int) or baud <= 0:
            raise ConfigError(f"--baud {baud!r} must be a positive whole number")
        if not (math.isfinite(timeout_s) and 0 < timeout_s <= 1.0):
            raise ConfigError(f"serial timeout_s={timeout_s!r} must be in (0, 1] s")
        for name, v in (("max_missed", max_missed), ("crc_burst", crc_burst), ("crc_window", crc_window)):
            if not isinstance(v, int) or v < 1:
                raise ConfigError(f"serial {name}={v!r} must be a whole number >= 1")
        self.port = port
        self.baud = baud
        self.timeout_s = float(timeout_s)
        self.max_missed = max_missed
        self.crc_burst = crc_burst
        self.crc_window = crc_window
        self.connect_timeout_s = connect_timeout_s
        self.poll = bool(poll)
        self.decoder = pr.FrameDecoder()
        self.ser = None
        self.seq = 0
        self.ident: tuple[int, str] | None = None
        # counters (reported in the log's metadata at the end)
        self.stale = 0
        self.missed_in_a_row = 0
        self.mismatch_in_a_row = 0
        self.watchdog_seen = 0
        self._crc_ticks: deque[int] = deque()
        self._last: Sample | None = None
        self._ticks = 0
        self._sent_command = False
        self._wait_s = self.timeout_s

    # ------------------------------------------------------------------ helpers
    def _fault(self, kind: str, message: str, **values) -> FaultError:
        return FaultError(kind, message, port=self.port, **values)

    def _receive(self, want_type: int, want_seq: int, timeout_s: float):
        """Wait for a frame of a type and seq; returns it or None (timeout or CRC loss).

        Reads with ``select`` and non-blocking reads only: no ``in_waiting`` (its TIOCINQ
        ioctl takes the tty's termios lock for writing, so it can wait on the kernel worker
        that moves pty data, which runs at normal priority).
        """
        ser = self.ser
        fd = ser.fileno()
        end = time.perf_counter() + timeout_s
        crc_before = self.decoder.crc_errors
        while True:
            try:
                data = ser.read(4096)  # timeout=0: what is there now; EIO/hang-up raise
            except Exception as exc:  # SerialException, OSError: the device is gone
                raise self._fault("disconnect", f"serial port {self.port} disconnected: {exc}") from exc
            if data:
                for frame in self.decoder.feed(data):
                    if frame.type == want_type and frame.seq == want_seq:
                        return frame
                if self.decoder.crc_errors != crc_before and not self.decoder._buf:
                    return None  # our reply arrived corrupted: do not wait it out
            remaining = end - time.perf_counter()
            if remaining <= 0:
                return None
            if self.poll:
                continue  # busy-poll: no wake-up latency, one core busy during the round trip
            try:
                select.select([fd], [], [], remaining)
            except (OSError, ValueError) as exc:
                raise self._fault("disconnect", f"serial port {self.port} failed: {exc}") from exc

    def _send(self, data: bytes) -> None:
        try:
            n = self.ser.write(data)
        except Exception as exc:
            raise self._fault("disconnect", f"serial port {self.port} failed on write: {exc}") from exc
        if n is not None and n != len(data):
            raise self._fault("timeout", f"serial port {self.port} accepted {n} of {len(data)} bytes: "
                                         "the rig is not reading")

    # ------------------------------------------------------------------ interface
    def open(self) -> None:
        try:
            import serial  # pyserial, imported only when this backend is chosen
        except ImportError:
            raise ConfigError("the serial backend needs pyserial: python -m pip install pyserial") from None
        try:
            # non-blocking both ways: a read returns what is there, a write hands the frame to
            # the driver and returns (a frame is at most 72 bytes; a short write is a fault)
            self.ser = serial.Serial(self.port, self.baud, timeout=0, write_timeout=0, exclusive=True)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise ConfigError(f"cannot open serial port {self.port!r}: {exc}") from None
        self.ser.reset_input_buffer()
        self.seq = 0
        self._send(pr.encode_ping(self.seq))
        frame = self._receive(pr.FrameType.IDENT, self.seq, self.connect_timeout_s)
        if frame is None:
            self.ser.close()
            raise self._fault("timeout", f"no ident reply on {self.port} within {self.connect_timeout_s:g} s")
        self.ident = pr.decode_ident(frame)
        if self.ident[0] != pr.PROTOCOL_VERSION:
            self.ser.close()
            raise self._fault(
                "protocol",
                f"rig on {self.port} speaks protocol version {self.ident[0]}, expected {pr.PROTOCOL_VERSION}",
            )
        # one sample round trip with the long timeout: the whole path works before tick 0
        self.seq = 1
        self._send(pr.encode_sample(self.seq))
        frame = self._receive(pr.FrameType.MEASUREMENT, self.seq, self.connect_timeout_s)
        if frame is None:
            self.ser.close()
            raise self._fault("timeout", f"no measurement from the rig on {self.port} within "
                                         f"{self.connect_timeout_s:g} s of connecting")
        m = pr.decode_measurement(frame)  # what a stale first tick repeats
        self._last = Sample(m.position_m, m.force_N, m.current_A, m.applied_V, m.rig_time_us * 1e-6, False)

    def tick_started(self, late_s: float) -> None:
        """The loop's hint: this tick began ``late_s`` after its deadline. The wait for the
        reply is shortened by as much (to no less than 20 % of ``timeout_s``), so a late tick
        still ends before the next deadline."""
        self._wait_s = max(self.timeout_s - late_s, 0.2 * self.timeout_s)

    def read(self) -> Sample:
        wait_s, self._wait_s = self._wait_s, self.timeout_s
        self.seq = (self.seq + 1) & 0xFFFF
        seq = self.seq
        tick = self._ticks
        self._ticks += 1
        self._send(pr.encode_sample(seq))
        crc_before = self.decoder.crc_errors
        frame = self._receive(pr.FrameType.MEASUREMENT, seq, wait_s)
        if self.decoder.crc_errors != crc_before:
            for _ in range(self.decoder.crc_errors - crc_before):
                self._crc_ticks.append(tick)
        while self._crc_ticks and self._crc_ticks[0] <= tick - self.crc_window:
            self._crc_ticks.popleft()
        if len(self._crc_ticks) >= self.crc_burst:
            raise self._fault(
                "checksum",
                f"{len(self._crc_ticks)} frames with a bad CRC within {self.crc_window} ticks on {self.port}",
                crc_errors=self.decoder.crc_errors,
            )
        if frame is None:
            self.missed_in_a_row += 1
            self.stale += 1
            if self.missed_in_a_row >= self.max_missed:
                raise self._fault(
                    "timeout",
                    f"no measurement from the rig on {self.port} for {self.missed_in_a_row} tick(s) "
                    f"({self.timeout_s * 1e3:.2f} ms timeout each)",
                    missed=self.missed_in_a_row,
                )
            s = self._last
            return Sample(s.position_m, s.force_N, s.current_A, s.applied_V, s.rig_time_s, True)
        self.missed_in_a_row = 0
        m = pr.decode_measurement(frame)
        if m.status & pr.Status.WATCHDOG:
            self.watchdog_seen += 1
        if self._sent_command:
            if m.last_command_seq != ((seq - 1) & 0xFFFF):
                self.mismatch_in_a_row += 1
                if self.mismatch_in_a_row >= self.max_missed:
                    raise self._fault(
                        "protocol",
                        f"the rig applied command {m.last_command_seq}, expected {(seq - 1) & 0xFFFF}, "
                        f"{self.mismatch_in_a_row} ticks in a row (commands lost)",
                    )
            else:
                self.mismatch_in_a_row = 0
        s = Sample(m.position_m, m.force_N, m.current_A, m.applied_V, m.rig_time_us * 1e-6, False)
        self._last = s
        return s

    def write(self, voltage_V: float) -> None:
        self._send(pr.encode_command(self.seq, voltage_V))
        self._sent_command = True

    def close(self) -> None:
        ser, self.ser = self.ser, None
        if ser is None:
            return
        try:
            if ser.is_open:
                ser.write(pr.encode_command(self.seq, 0.0))
                ser.flush()
        except Exception:  # the link is gone; the rig's watchdog zeroes the output
            pass
        try:
            ser.close()
        except Exception:
            pass

    def describe(self) -> dict:
        return {
            "backend": self.name,
            "port": self.port,
            "baud": self.baud,
            "timeout_s": self.timeout_s,
            "rig": self.ident[1] if self.ident else None,
            "protocol_version": pr.PROTOCOL_VERSION,
        }

    def counters(self) -> dict:
        return {
            "stale_ticks": self.stale,
            "crc_errors": self.decoder.crc_errors,
            "dropped_bytes": self.decoder.dropped_bytes,
            "watchdog_seen": self.watchdog_seen,
        }
