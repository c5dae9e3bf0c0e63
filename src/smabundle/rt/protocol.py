"""The serial rig protocol: framed binary messages with a sequence number and a CRC-16.

Every frame, byte by byte (multi-byte fields little-endian; ``docs/rig-protocol.md``)::

    offset  size  field
    0       1     SYNC1 = 0xA5
    1       1     SYNC2 = 0x5A
    2       1     type  (ASCII letter, see FrameType)
    3       1     length N of the payload, 0..MAX_PAYLOAD
    4       2     seq   (uint16, wraps at 65536)
    6       N     payload
    6+N     2     CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) over bytes 2 .. 5+N

The host drives the exchange; per control tick it sends ``S`` (sample request, seq k),
waits for the rig's ``M`` (measurement, seq k), computes, and sends ``C`` (command, seq k).
``P`` (ping) is answered with ``I`` (ident: protocol version). The rig's ``M`` frame echoes
the sequence number of the last command it applied, so a lost command is seen by the host.

:class:`FrameDecoder` is a streaming parser that never raises on garbage: it scans for the
sync pair, checks type, length and CRC, and on any mismatch drops one byte and rescans, so
a valid frame after any amount of garbage is still found.
"""

from __future__ import annotations

import binascii
import struct
from dataclasses import dataclass

SYNC1 = 0xA5
SYNC2 = 0x5A
SYNC = bytes((SYNC1, SYNC2))
HEADER_SIZE = 6  # sync(2) type(1) length(1) seq(2)
CRC_SIZE = 2
MAX_PAYLOAD = 64
PROTOCOL_VERSION = 1


class FrameType:
    """Frame type bytes (ASCII letters)."""

    SAMPLE = 0x53  # 'S' host -> rig: sample request, empty payload
    COMMAND = 0x43  # 'C' host -> rig: bundle voltage command
    MEASUREMENT = 0x4D  # 'M' rig -> host: one sample of every sensor
    PING = 0x50  # 'P' host -> rig: are you there, empty payload
    IDENT = 0x49  # 'I' rig -> host: protocol version and rig name


#: Payload length of each frame type (IDENT: variable, at least 1 byte).
PAYLOAD_SIZES = {
    FrameType.SAMPLE: 0,
    FrameType.COMMAND: 4,
    FrameType.MEASUREMENT: 23,
    FrameType.PING: 0,
}
_KNOWN_TYPES = frozenset((*PAYLOAD_SIZES, FrameType.IDENT))

_HEADER = struct.Struct("<BBBBH")
_COMMAND = struct.Struct("<f")  # voltage_V
# rig_time_us (uint32), position_m, force_N, current_A, applied_V (float32),
# last_command_seq (uint16), status flags (uint8)
_MEASUREMENT = struct.Struct("<IffffHB")
assert _MEASUREMENT.size == PAYLOAD_SIZES[FrameType.MEASUREMENT]


class Status:
    """Bits of the measurement frame's status byte."""

    WATCHDOG = 0x01  # the rig zeroed the output because no command came in time
    NO_COMMAND_YET = 0x02  # no command received since power-up / reset
    FAULT_INJECTED = 0x80  # (simulator only) a fault is being injected


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE of ``data`` (poly 0x1021, init 0xFFFF, no reflection, no xor-out).

    Check value: ``crc16(b"123456789") == 0x29B1``.
    """
    return binascii.crc_hqx(data, 0xFFFF)


def encode(frame_type: int, seq: int, payload: bytes = b"") -> bytes:
    """One frame, ready for the wire."""
    if not 0 <= len(payload) <= MAX_PAYLOAD:
        raise ValueError(f"payload of {len(payload)} bytes, expected at most {MAX_PAYLOAD}")
    body = _HEADER.pack(SYNC1, SYNC2, frame_type & 0xFF, len(payload), seq & 0xFFFF) + payload
    return body + crc16(body[2:]).to_bytes(2, "little")


def encode_sample(seq: int) -> bytes:
    return encode(FrameType.SAMPLE, seq)


def encode_ping(seq: int) -> bytes:
    return encode(FrameType.PING, seq)


def encode_command(seq: int, voltage_V: float) -> bytes:
    return encode(FrameType.COMMAND, seq, _COMMAND.pack(voltage_V))


def encode_ident(seq: int, name: str = "smabundle-rig-sim") -> bytes:
    raw = name.encode("ascii", "replace")[: MAX_PAYLOAD - 1]
    return encode(FrameType.IDENT, seq, bytes((PROTOCOL_VERSION,)) + raw)


def encode_measurement(
    seq: int,
    rig_time_us: int,
    position_m: float,
    force_N: float,
    current_A: float,
    applied_V: float,
    last_command_seq: int,
    status: int = 0,
) -> bytes:
    payload = _MEASUREMENT.pack(
        rig_time_us & 0xFFFFFFFF,
        position_m,
        force_N,
        current_A,
        applied_V,
        last_command_seq & 0xFFFF,
        status & 0xFF,
    )
    return encode(FrameType.MEASUREMENT, seq, payload)


@dataclass(frozen=True, slots=True)
class Frame:
    """A decoded frame whose CRC checked."""

    type: int
    seq: int
    payload: bytes


@dataclass(frozen=True, slots=True)
class Measurement:
    """Payload of an ``M`` frame (SI units)."""

    seq: int
    rig_time_us: int
    position_m: float
    force_N: float
    current_A: float
    applied_V: float
    last_command_seq: int
    status: int


def decode_measurement(frame: Frame) -> Measurement:
    t, pos, force, cur, volt, last, status = _MEASUREMENT.unpack(frame.payload)
    return Measurement(frame.seq, t, pos, force, cur, volt, last, status)


def decode_command(frame: Frame) -> float:
    return _COMMAND.unpack(frame.payload)[0]


def decode_ident(frame: Frame) -> tuple[int, str]:
    return frame.payload[0], frame.payload[1:].decode("ascii", "replace")


def _length_ok(frame_type: int, length: int) -> bool:
    if frame_type == FrameType.IDENT:
        return 1 <= length <= MAX_PAYLOAD
    return PAYLOAD_SIZES.get(frame_type, -1) == length


class FrameDecoder:
    """Streaming frame parser, robust to garbage, split frames and corrupt checksums.

    ``feed(data)`` returns the frames completed by ``data``, in order. It never raises on
    input bytes. Counters: ``crc_errors`` (a well-formed header whose CRC failed),
    ``dropped_bytes`` (bytes discarded while resynchronizing) and ``frames``.
    The internal buffer is bounded (one maximal frame).
    """

    def __init__(self) -> None:
        self._buf = bytearray()
        self.crc_errors = 0
        self.dropped_bytes = 0
        self.frames = 0

    def reset(self) -> None:
        self._buf.clear()

    def feed(self, data: bytes) -> list[Frame]:
        buf = self._buf
        buf += data
        out: list[Frame] = []
        while True:
            start = buf.find(SYNC)
            if start < 0:
                # keep a trailing SYNC1 that may begin a frame in the next chunk
                keep = 1 if buf and buf[-1] == SYNC1 else 0
                self.dropped_bytes += len(buf) - keep
                del buf[: len(buf) - keep]
                break
            if start:
                self.dropped_bytes += start
                del buf[:start]
            if len(buf) < HEADER_SIZE:
                break
            frame_type = buf[2]
            length = buf[3]
            if frame_type not in _KNOWN_TYPES or not _length_ok(frame_type, length):
                self.dropped_bytes += 1
                del buf[:1]
                continue
            end = HEADER_SIZE + length + CRC_SIZE
            if len(buf) < end:
                break
            crc_rx = buf[end - 2] | (buf[end - 1] << 8)
            if crc16(bytes(buf[2 : end - 2])) != crc_rx:
                self.crc_errors += 1
                self.dropped_bytes += 1
                del buf[:1]
                continue
            seq = buf[4] | (buf[5] << 8)
            out.append(Frame(frame_type, seq, bytes(buf[HEADER_SIZE : end - 2])))
            self.frames += 1
            del buf[:end]
        return out
