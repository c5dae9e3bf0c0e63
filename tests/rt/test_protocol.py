"""The rig protocol: CRC against its published check value and a bitwise second
implementation; the streaming decoder against garbage, splits and corruption (hypothesis)."""

import math
import struct

from hypothesis import given
from hypothesis import strategies as st

from smabundle.rt import protocol as p


def crc16_bitwise(data: bytes) -> int:
    """CRC-16/CCITT-FALSE, bit by bit (the textbook definition, no table)."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def test_crc_check_value():
    # The catalogue check value of CRC-16/CCITT-FALSE (Greg Cook's CRC catalogue).
    assert p.crc16(b"123456789") == 0x29B1
    assert crc16_bitwise(b"123456789") == 0x29B1


@given(st.binary(max_size=80))
def test_crc_matches_bitwise(data):
    assert p.crc16(data) == crc16_bitwise(data)


def test_frame_bytes_layout():
    frame = p.encode_command(0x1234, 12.5)
    assert frame[:2] == b"\xa5\x5a"
    assert frame[2] == ord("C") and frame[3] == 4
    assert frame[4:6] == b"\x34\x12"  # seq little-endian
    assert struct.unpack("<f", frame[6:10])[0] == 12.5
    assert int.from_bytes(frame[10:12], "little") == crc16_bitwise(frame[2:10])
    assert len(frame) == 12


def test_roundtrip_measurement():
    raw = p.encode_measurement(7, 123456, 0.0021, 48.9, 2.5, 29.5, 6, p.Status.WATCHDOG)
    (frame,) = p.FrameDecoder().feed(raw)
    m = p.decode_measurement(frame)
    assert (m.seq, m.rig_time_us, m.last_command_seq, m.status) == (7, 123456, 6, p.Status.WATCHDOG)
    assert math.isclose(m.position_m, 0.0021, rel_tol=1e-6)
    assert math.isclose(m.force_N, 48.9, rel_tol=1e-6)
    assert math.isclose(m.applied_V, 29.5, rel_tol=1e-6)


def test_nan_survives_the_wire():
    (frame,) = p.FrameDecoder().feed(p.encode_measurement(1, 0, math.nan, 1.0, 0.0, 0.0, 0))
    assert math.isnan(p.decode_measurement(frame).position_m)


def test_ident_and_seq_wrap():
    d = p.FrameDecoder()
    (f,) = d.feed(p.encode_ident(70000, "rig"))
    assert f.seq == 70000 % 65536
    assert p.decode_ident(f) == (p.PROTOCOL_VERSION, "rig")


frames_st = st.lists(
    st.one_of(
        st.builds(p.encode_sample, st.integers(0, 65535)),
        st.builds(p.encode_command, st.integers(0, 65535), st.floats(-100, 100, width=32)),
        st.builds(
            p.encode_measurement,
            st.integers(0, 65535),
            st.integers(0, 2**32 - 1),
            st.floats(-1, 1, width=32),
            st.floats(-500, 500, width=32),
            st.floats(-5, 5, width=32),
            st.floats(0, 30, width=32),
            st.integers(0, 65535),
            st.integers(0, 255),
        ),
    ),
    max_size=6,
)


@given(st.binary(max_size=400))
def test_garbage_never_raises(data):
    d = p.FrameDecoder()
    for f in d.feed(data):  # a chance match must still be a well-formed frame
        assert f.type in (p.FrameType.SAMPLE, p.FrameType.COMMAND, p.FrameType.MEASUREMENT,
                          p.FrameType.PING, p.FrameType.IDENT)
    assert len(d._buf) <= p.HEADER_SIZE + p.MAX_PAYLOAD + p.CRC_SIZE


@given(frames_st, st.lists(st.binary(max_size=30), min_size=7, max_size=7), st.data())
def test_frames_found_in_garbage_and_any_split(frames, garbage, data):
    stream = b"".join(g + f for g, f in zip(garbage, frames)) + garbage[-1]
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=8)))
    d = p.FrameDecoder()
    got = []
    last = 0
    for c in cuts + [len(stream)]:
        got += d.feed(stream[last:c])
        last = c
    wanted = [p.FrameDecoder().feed(f)[0] for f in frames]
    # every sent frame is recovered, in order (garbage may at worst add chance frames)
    it = iter(got)
    assert all(any(g == w for g in it) for w in wanted)


@given(frames_st, st.data())
def test_corrupted_byte_is_rejected(frames, data):
    if not frames:
        return
    i = data.draw(st.integers(0, len(frames) - 1))
    victim = bytearray(frames[i])
    pos = data.draw(st.integers(2, len(victim) - 1))  # type .. crc
    victim[pos] ^= data.draw(st.integers(1, 255))
    stream = b"".join(frames[:i]) + bytes(victim) + b"".join(frames[i + 1:])
    d = p.FrameDecoder()
    got = d.feed(stream)
    # CRC-16 detects every single-byte error: exactly the other frames come out
    assert got == [p.FrameDecoder().feed(f)[0] for j, f in enumerate(frames) if j != i]
