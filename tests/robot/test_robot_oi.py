"""The OI codec against byte strings worked out by hand from the Create 2 OI specification."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sins.robot import oi

# A full frame of the default stream, worked out byte by byte:
#   header 19, N = 19 ids + 30 data bytes = 49, then id/data pairs, big-endian:
#   7: 0x03 both bumps       9: 0  10: 1 (cliff front left)  11: 0  12: 0
#   21: 2 (full charging)    22: 15600 mV = 0x3C 0xF0        25: 2500 mAh = 0x09 0xC4
#   26: 2696 mAh = 0x0A 0x88 35: 2 (Safe)                    43: 65535 = 0xFF 0xFF
#   44: 256 = 0x01 0x00      45: 0b100001 (left, right)      46: 4095 = 0x0F 0xFF
#   47: 0   48: 100 = 0x00 0x64   49: 1000 = 0x03 0xE8   50: 5   51: 300 = 0x01 0x2C
#   sum of those 51 bytes = 2527 = 9·256 + 223, so the checksum is 256 - 223 = 33.
FULL_FRAME = bytes(
    [19, 49, 7, 3, 9, 0, 10, 1, 11, 0, 12, 0, 21, 2, 22, 60, 240, 25, 9, 196, 26, 10, 136,
     35, 2, 43, 255, 255, 44, 1, 0, 45, 33, 46, 15, 255, 47, 0, 0, 48, 0, 100, 49, 3, 232,
     50, 0, 5, 51, 1, 44, 33]
)  # fmt: skip

FULL_VALUES = {
    7: 3, 9: 0, 10: 1, 11: 0, 12: 0, 21: 2, 22: 15600, 25: 2500, 26: 2696, 35: 2,
    43: 65535, 44: 256, 45: 33, 46: 4095, 47: 0, 48: 100, 49: 1000, 50: 5, 51: 300,
}  # fmt: skip

# The OI specification's own stream example: 148 2 29 13 streams packet 29 (cliff front
# left signal, 2 bytes) and 13 (virtual wall, 1 byte) as 19 5 29 2 25 13 0 163:
# 29 = 0x0219 = 537, 13 = 0, and 19+5+29+2+25+13+0 = 93, 256 - 93 = 163.
OI_EXAMPLE = bytes([19, 5, 29, 2, 25, 13, 0, 163])


class TestCommands:
    def test_mode_commands_are_single_opcodes(self) -> None:
        assert oi.start() == b"\x80"  # 128
        assert oi.safe() == b"\x83"  # 131
        assert oi.full() == b"\x84"  # 132
        assert oi.stop_oi() == b"\xad"  # 173

    def test_drive_direct_is_right_wheel_first_signed_big_endian(self) -> None:
        # right -200 mm/s = 0xFF38, left 500 mm/s = 0x01F4
        assert oi.drive_direct(right_mm_s=-200, left_mm_s=500) == bytes([145, 255, 56, 1, 244])
        # right 100 = 0x0064, left -100 = 0xFF9C
        assert oi.drive_direct(100, -100) == bytes([145, 0, 100, 255, 156])

    def test_drive_direct_clamps_to_500(self) -> None:
        # 500 = 0x01F4, -500 = 0xFE0C
        assert oi.drive_direct(900, -900) == bytes([145, 1, 244, 254, 12])
        assert oi.drive_direct(0.4, -0.6) == bytes([145, 0, 0, 255, 255])  # rounds to 0, -1

    def test_stop_wheels(self) -> None:
        assert oi.STOP_WHEELS == bytes([145, 0, 0, 0, 0])
        assert oi.drive_direct(0, 0) == oi.STOP_WHEELS

    def test_sensor_query_stream_and_pause(self) -> None:
        assert oi.sensors(35) == bytes([142, 35])
        assert oi.stream([29, 13]) == bytes([148, 2, 29, 13])
        assert oi.pause_resume_stream(False) == bytes([150, 0])
        assert oi.pause_resume_stream(True) == bytes([150, 1])

    def test_default_stream_request(self) -> None:
        ids = [7, 9, 10, 11, 12, 21, 22, 25, 26, 35, 43, 44, 45, 46, 47, 48, 49, 50, 51]
        assert oi.stream() == bytes([148, 19, *ids])

    def test_unknown_packet_is_refused(self) -> None:
        with pytest.raises(ValueError):
            oi.sensors(99)


class TestPackets:
    def test_table_sizes_and_signedness(self) -> None:
        two_byte_unsigned = [22, 25, 26, 43, 44, 46, 47, 48, 49, 50, 51]
        assert all(oi.PACKETS[p].size == 2 and not oi.PACKETS[p].signed for p in two_byte_unsigned)
        assert all(oi.PACKETS[p].size == 1 for p in (7, 9, 10, 11, 12, 21, 35, 45))
        assert oi.PACKETS[19].signed and oi.PACKETS[20].signed and oi.PACKETS[23].signed

    def test_decode(self) -> None:
        assert oi.decode_packet(43, b"\xff\xff") == 65535  # encoder counts are unsigned
        assert oi.decode_packet(23, b"\xff\x38") == -200  # current is signed
        assert oi.decode_packet(24, b"\xe7") == -25  # temperature is a signed byte
        assert oi.decode_packet(22, b"\x3c\xf0") == 15600

    def test_encode_wraps_unsigned_and_checks_signed(self) -> None:
        assert oi.encode_packet(43, 65536 + 5) == b"\x00\x05"
        assert oi.encode_packet(19, -1) == b"\xff\xff"
        with pytest.raises(ValueError):
            oi.encode_packet(19, 40000)

    def test_frame_length(self) -> None:
        assert oi.frame_data_length(oi.STREAM_PACKET_IDS) == 49
        assert oi.StreamParser().frame_length == 52


class TestFrames:
    def test_encode_spec_example(self) -> None:
        assert oi.encode_frame({29: 537, 13: 0}, (29, 13)) == OI_EXAMPLE

    def test_parse_spec_example(self) -> None:
        parser = oi.StreamParser((29, 13))
        assert parser.feed(OI_EXAMPLE) == [{29: 537, 13: 0}]

    def test_encode_full_frame(self) -> None:
        assert oi.encode_frame(FULL_VALUES) == FULL_FRAME
        assert sum(FULL_FRAME) % 256 == 0

    def test_decode_full_frame(self) -> None:
        (frame,) = oi.StreamParser().feed_frames(FULL_FRAME)
        assert frame.bump_left and frame.bump_right
        assert not frame.wheel_dropped
        assert frame.cliffs == (False, True, False, False)
        assert frame.charging_state == 2
        assert frame.voltage_mv == 15600
        assert (frame.charge_mah, frame.capacity_mah) == (2500, 2696)
        assert frame.oi_mode == oi.OIMode.SAFE
        assert (frame.left_encoder, frame.right_encoder) == (65535, 256)
        assert frame.light_bumper == (True, False, False, False, False, True)
        assert frame.light_signals == (4095, 0, 100, 1000, 5, 300)
        assert frame.to_values() == FULL_VALUES

    def test_bits_of_packet_7(self) -> None:
        values = dict(FULL_VALUES)
        values[7] = 0b1101  # bump right (bit 0), wheel drop right (2) and left (3)
        frame = oi.SensorFrame.from_values(values)
        assert frame.bump_right and not frame.bump_left
        assert frame.wheel_drop_left and frame.wheel_drop_right


def _frames(n: int) -> list[bytes]:
    out = []
    for i in range(n):
        v = dict(FULL_VALUES)
        v[43] = (1000 * i) % 65536
        out.append(oi.encode_frame(v))
    return out


class TestParserResync:
    def test_garbage_between_frames(self) -> None:
        f = _frames(3)
        garbage = bytes([0, 19, 7, 255, 19, 49, 19, 49, 3, 128, 19])  # stray headers
        parser = oi.StreamParser()
        got = parser.feed(garbage + f[0] + garbage + f[1] + garbage[:3] + f[2])
        assert [g[43] for g in got] == [0, 1000, 2000]
        assert parser.stats.frames == 3
        assert parser.stats.skipped_bytes > 0

    def test_firmware_text(self) -> None:
        text = b"bl-start\r\nRoomba by iRobot!\r\nbattery-current-zero 258\r\n"
        f = _frames(2)
        parser = oi.StreamParser()
        got = parser.feed(f[0] + text + f[1])
        assert [g[43] for g in got] == [0, 1000]
        assert parser.stats.bad_frames == 0

    def test_bad_checksum_is_counted_and_skipped(self) -> None:
        f = _frames(3)
        bad = bytearray(f[1])
        bad[19] ^= 0x5A  # a data byte (low byte of packet 25)
        parser = oi.StreamParser()
        got = parser.feed(f[0] + bytes(bad) + f[2])
        assert [g[43] for g in got] == [0, 2000]
        assert parser.stats.bad_checksum == 1

    def test_dropped_bytes_truncated_frame(self) -> None:
        f = _frames(3)
        parser = oi.StreamParser()
        got = parser.feed(f[0] + f[1][:26] + f[2])
        assert [g[43] for g in got] == [0, 2000]
        assert parser.stats.bad_frames == 1

    def test_stall_byte_by_byte_and_empty_chunks(self) -> None:
        f = _frames(2)
        parser = oi.StreamParser()
        got: list[dict[int, int]] = []
        for b in f[0][:10]:
            got += parser.feed(bytes([b]))
        for _ in range(100):  # the stream stalls mid-frame
            got += parser.feed(b"")
        got += parser.feed(f[0][10:] + f[1])
        assert [g[43] for g in got] == [0, 1000]

    @settings(max_examples=60, deadline=None)
    @given(
        junk=st.lists(st.binary(max_size=80), min_size=4, max_size=4),
        cuts=st.lists(st.integers(1, 300), max_size=6),
    )
    def test_every_frame_survives_any_junk_and_chunking(
        self, junk: list[bytes], cuts: list[int]
    ) -> None:
        f = _frames(3)
        data = junk[0] + f[0] + junk[1] + f[1] + junk[2] + f[2] + junk[3]
        parser = oi.StreamParser()
        got: list[dict[int, int]] = []
        pos = 0
        for c in sorted(cuts):
            got += parser.feed(data[pos:c])
            pos = max(pos, c)
        got += parser.feed(data[pos:])
        assert [g[43] for g in got] == [0, 1000, 2000]


class TestCommandParser:
    def test_split(self) -> None:
        data = bytes([128, 131, 145, 0, 100, 255, 156, 148, 2, 29, 13, 150, 0, 142, 35, 173])
        assert oi.split_commands(data) == [
            bytes([128]),
            bytes([131]),
            bytes([145, 0, 100, 255, 156]),
            bytes([148, 2, 29, 13]),
            bytes([150, 0]),
            bytes([142, 35]),
            bytes([173]),
        ]

    def test_incremental(self) -> None:
        p = oi.CommandParser()
        assert p.feed(bytes([145, 0])) == []
        assert p.pending == bytes([145, 0])
        assert p.feed(bytes([0, 0, 0, 128])) == [oi.STOP_WHEELS, bytes([128])]
