"""Sensor decoders, bytes to samples, on byte vectors built from the documented layouts
(derived from documentation, not captured from devices)."""

import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.sensors import dualshock, joycon, skeleton
from engine.sensors.framing import FrameError, Splitter, cobs_decode, cobs_encode, crc16_ccitt, crc32_ps
from engine.sensors.imu import decode_imf1, encode_imf1, format_mpu6050_line, parse_mpu6050_line
from tests.support.devices import DS4_CAL


# -- framing -------------------------------------------------------------------------
@given(st.binary(max_size=700))
@settings(max_examples=300, deadline=None)
def test_cobs_round_trips_any_bytes_and_leaves_no_zero(data):
    encoded = cobs_encode(data)
    assert 0 not in encoded
    assert cobs_decode(encoded) == data


def test_cobs_rejects_a_block_that_runs_past_the_frame():
    with pytest.raises(FrameError, match="runs past"):
        cobs_decode(b"\x05ab")


def test_crc16_check_value_of_the_standard():
    assert crc16_ccitt(b"123456789") == 0x29B1


@given(st.lists(st.binary(min_size=1, max_size=40), min_size=1, max_size=12), st.integers(1, 17))
@settings(max_examples=150, deadline=None)
def test_splitter_gives_the_same_frames_for_any_split_of_the_stream(frames, piece):
    wire = b"".join(cobs_encode(f) + b"\x00" for f in frames)
    splitter = Splitter(b"\x00", 1000)
    out = []
    for i in range(0, len(wire), piece):
        out += splitter.feed(wire[i:i + piece])
    assert [cobs_decode(f) for f in out] == frames


def test_splitter_drops_an_overlong_run_and_resynchronises():
    splitter = Splitter(b"\x00", 16)
    assert splitter.feed(b"\xff" * 40) == []
    assert splitter.overflows == 1
    assert splitter.feed(b"\x00" + cobs_encode(b"ok") + b"\x00") == [cobs_encode(b"ok")]


# -- SKF1 ------------------------------------------------------------------------------
def frame_of(layout, rng, confidence=True, frame=skeleton.NATIVE):
    n = skeleton.LAYOUTS[layout].joints
    pos = rng.uniform(-2.0, 2.0, (n, 3))
    conf = rng.integers(0, 4, n).astype(np.uint8) if confidence else None
    return skeleton.SkeletonFrame(layout, frame, 3, 65535, 123_456_789, np.arange(n), pos, conf)


@pytest.mark.parametrize("layout", sorted(skeleton.LAYOUTS))
@pytest.mark.parametrize("int16_mm", [True, False])
def test_skf1_binary_round_trip_per_layout(layout, int16_mm):
    f = frame_of(layout, np.random.default_rng(layout))
    back = skeleton.decode(skeleton.encode(f, int16_mm))
    assert (back.layout, back.body, back.seq, back.t_us) == (layout, 3, 65535, 123_456_789)
    tol = 0.0005 if int16_mm else 1e-6
    assert np.allclose(back.positions, f.positions, atol=tol)
    assert np.array_equal(back.confidence, f.confidence)


def test_skf1_sizes_match_the_note():
    # Kinect v2 int16 with confidence: 20 header + 25 x 7 + 2 CRC = 197 bytes (199 on the wire).
    f = frame_of(skeleton.KINECT_V2, np.random.default_rng(0))
    payload = skeleton.encode(f)
    assert len(payload) == 197
    assert len(cobs_encode(payload)) + 1 == 199


def test_skf1_custom_subset_carries_kinect_ids():
    ids = np.array([12, 15, 16, 19])
    pos = np.array([[0.1, 0.9, 2.0], [0.1, 0.05, 2.1], [-0.1, 0.9, 2.0], [-0.1, 0.05, 2.1]])
    f = skeleton.SkeletonFrame(skeleton.CUSTOM, skeleton.NATIVE, 0, 1, 10, ids, pos, None)
    back = skeleton.decode(skeleton.encode(f))
    assert back.ids.tolist() == ids.tolist()
    joints = skeleton.to_user_joints(back)
    assert np.allclose(joints[0], [0.0, 0.9, 2.0], atol=1e-3)  # no spine base: the hips' midpoint


@pytest.mark.parametrize("damage, message", [
    (lambda b: b[:-3] + bytes([b[-3] ^ 0x40]) + b[-2:], "CRC"),
    (lambda b: b[:30], "CRC"),
    (lambda b: b[:10], "shorter than a header"),
])
def test_skf1_damaged_frames_are_rejected_by_name(damage, message):
    payload = skeleton.encode(frame_of(skeleton.KINECT_V2, np.random.default_rng(1)))
    with pytest.raises(FrameError, match=message):
        skeleton.decode(damage(payload))


def _with_crc(body: bytes) -> bytes:
    return body + struct.pack("<H", crc16_ccitt(body))


def test_skf1_wrong_joint_count_unknown_layout_and_nan_are_rejected():
    good = skeleton.encode(frame_of(skeleton.KINECT_V2, np.random.default_rng(2)))[:-2]
    wrong_n = good[:10] + struct.pack("<H", 24) + good[12:]
    with pytest.raises(FrameError, match="25 joints"):
        skeleton.decode(_with_crc(wrong_n))
    with pytest.raises(FrameError, match="unknown layout"):
        skeleton.decode(_with_crc(good[:4] + b"\x09" + good[5:]))
    f = frame_of(skeleton.MEDIAPIPE_WORLD, np.random.default_rng(3), confidence=False)
    f.positions[5, 1] = np.nan
    with pytest.raises(FrameError, match="not finite"):
        skeleton.decode(skeleton.encode(f, int16_mm=False))


def test_skf1_text_twin_round_trip_and_checksum():
    f = frame_of(skeleton.AZURE_KINECT, np.random.default_rng(4))
    line = skeleton.encode_text(f)
    assert line.startswith(b"$SKF1,2,") and line.endswith(b"\r\n")
    back = skeleton.decode_text(line)
    assert np.allclose(back.positions, f.positions, atol=0.0005)
    flipped = line.replace(b",", b";", 1)
    with pytest.raises(FrameError, match="checksum"):
        skeleton.decode_text(flipped)


def test_azure_millimetres_and_y_down_become_metres_y_up():
    n = skeleton.LAYOUTS[skeleton.AZURE_KINECT].joints
    mm = np.zeros((n, 3))
    mm[0] = [100.0, -900.0, 2000.0]            # pelvis, 0.9 m above the camera's axis
    mm[25] = [150.0, 0.0, 1900.0]              # right foot
    f = skeleton.SkeletonFrame(skeleton.AZURE_KINECT, skeleton.NATIVE, 0, 0, 0, np.arange(n), mm / 1000.0, None)
    back = skeleton.decode(skeleton.encode(f, int16_mm=False))   # float32 frames are in the native mm
    joints = skeleton.to_user_joints(back)
    assert np.allclose(joints[0], [0.1, 0.9, -2.0], atol=1e-6)
    assert np.allclose(joints[4], [0.15, 0.0, -1.9], atol=1e-6)


def test_untracked_joint_is_refused():
    f = frame_of(skeleton.KINECT_V2, np.random.default_rng(5))
    f.confidence[:] = 2
    f.confidence[19] = 0                        # FootR not tracked
    with pytest.raises(FrameError, match="joint 19"):
        skeleton.to_user_joints(f, min_confidence=1)


# -- Joy-Con ---------------------------------------------------------------------------
def test_joycon_calibration_and_kernel_identities():
    # Typical factory values (spi_flash_notes.md): origin 0, coefficient 0x4000 gives the
    # kernel's 4096 LSB/g at +-8 g; the gyro coefficient 0x343B with no offset gives
    # 13371 / 936 = 14.29 LSB per deg/s (the kernel's nominal 14.247).
    spi = np.array([0, 0, 0, 0x4000, 0x4000, 0x4000, 0, 0, 0, 0x343B, 0x343B, 0x343B], "<i2").tobytes()
    cal = joycon.Calibration.parse(spi)
    raw = np.array([[4096, 0, -4096, 1337, 0, -1337]] * 3)
    _, s = joycon.decode_full_report(joycon.encode_full_report(7, raw), cal, 8, 0.0)
    assert np.allclose(s.accel[0], [1.0, 0.0, -1.0])
    assert np.allclose(s.gyro[0], [1337 * 936 / 13371, 0.0, -1337 * 936 / 13371])
    assert np.allclose(s.t, [0.0, 0.005, 0.010])
    _, s16 = joycon.decode_full_report(joycon.encode_full_report(7, raw), cal, 16, 0.0)
    assert np.allclose(s16.accel[0], [2.0, 0.0, -2.0])   # +-16 g: twice the g per count


def test_joycon_subcommand_packet_and_reply():
    packet = joycon.subcommand(17, joycon.SPI_READ, joycon.spi_read_args(0x6020, 0x18))
    assert packet[:2] == b"\x01\x01" and packet[2:10] == joycon.RUMBLE_NEUTRAL
    assert packet[10] == 0x10 and packet[11:16] == b"\x20\x60\x00\x00\x18"
    reply = bytes(13) + b"\x90\x10" + b"\x20\x60\x00\x00\x18" + b"cal"
    assert joycon.reply_data(b"\x21" + reply[1:], 0x10)[5:] == b"cal"
    assert joycon.reply_data(b"\x30" + reply[1:], 0x10) is None
    with pytest.raises(FrameError, match="refused"):
        joycon.reply_data(b"\x21" + bytes(12) + b"\x00\x10", 0x10)


def test_joycon_short_or_foreign_report_is_rejected():
    cal = joycon.Calibration.parse(np.array([0] * 3 + [16384] * 3 + [0] * 3 + [13371] * 3, "<i2").tobytes())
    with pytest.raises(FrameError, match="not a 0x30"):
        joycon.decode_full_report(b"\x30" + bytes(20), cal, 8, 0.0)


# -- DualShock 4 / DualSense ------------------------------------------------------------
# The note's typical DS4 values: pitch +0x22FE / -0xDCF4, speed 540, acc x +0x20D3 / -0xDF07.


@pytest.mark.parametrize("key", sorted(dualshock.LAYOUTS))
def test_pad_report_round_trip_with_typical_calibration(key):
    layout = dualshock.LAYOUTS[key]
    cal = dualshock.Calibration.parse(DS4_CAL.encode(layout), layout)
    assert np.allclose(cal.gyro_plus, DS4_CAL.gyro_plus) and np.allclose(cal.gyro_minus, DS4_CAL.gyro_minus)
    lsb_dps = (0x22FE + (0x10000 - 0xDCF4)) / 1080.0                      # about 16.6 counts per deg/s
    lsb_g = (0x20D3 + (0x10000 - 0xDF07)) / 2.0                            # about 8400 counts per g
    report = dualshock.encode_report(layout, 1234, [lsb_dps * 100, 0, -lsb_dps * 50],
                                     [0x20D3 - lsb_g, 0x20D3 - lsb_g * 2, 0x20D3 - lsb_g * 0.5])
    stamp, s = dualshock.decode_report(report, layout, cal)
    assert stamp == 1234
    assert np.allclose(s.gyro[0], [100.0, 0.0, -50.0], atol=0.05)
    assert np.allclose(s.accel[0], [0.0, -1.0, 0.5], atol=1e-3)


def test_bluetooth_crc_is_checked_and_short_reports_are_not_samples():
    layout = dualshock.LAYOUTS[("ds4", True)]
    report = bytearray(dualshock.encode_report(layout, 5, [1, 2, 3], [4, 5, 6]))
    assert dualshock.check_crc(bytes(report))
    assert struct.unpack_from("<I", report, 74)[0] == crc32_ps(bytes(report[:74]))
    report[20] ^= 0x01
    with pytest.raises(FrameError, match="CRC"):
        dualshock.decode_report(bytes(report), layout, DS4_CAL)
    assert dualshock.decode_report(bytes([0x01] + [0x80] * 9), layout, DS4_CAL) is None


def test_interleaved_pairs_of_ds4_bluetooth():
    layout = dualshock.LAYOUTS[("ds4", True)]
    values = np.arange(1, 18, dtype="<i2")
    cal = dualshock.Calibration.parse(bytes([0x05]) + values.tobytes() + bytes(6), layout)
    assert cal.gyro_plus.tolist() == [4, 5, 6] and cal.gyro_minus.tolist() == [7, 8, 9]
    usb = dualshock.Calibration.parse(bytes([0x02]) + values.tobytes() + bytes(2), dualshock.LAYOUTS[("ds4", False)])
    assert usb.gyro_plus.tolist() == [4, 6, 8] and usb.gyro_minus.tolist() == [5, 7, 9]


# -- serial IMU formats -------------------------------------------------------------------
def test_imf1_round_trip_and_spacing():
    raw = np.array([[2048, 0, 0, 164, 0, 0], [0, 2048, 0, 0, 328, 0]])
    sensor, seq, s = decode_imf1(encode_imf1(2, 70000, 1_000_000, 2048, 164, raw), 200.0)
    assert (sensor, seq) == (2, 70000 & 0xFFFF)
    assert np.allclose(s.t, [1.0, 1.005])
    assert np.allclose(s.accel, [[1, 0, 0], [0, 1, 0]]) and np.allclose(s.gyro, [[1, 0, 0], [0, 2, 0]])
    with pytest.raises(FrameError, match="12-byte"):
        decode_imf1(_with_crc(encode_imf1(2, 1, 0, 2048, 164, raw)[:-4]), 200.0)


def test_mpu6050_lines_banners_and_damage():
    assert parse_mpu6050_line(format_mpu6050_line([1, -2, 3, 4, 5, -6])).tolist() == [1, -2, 3, 4, 5, -6]
    assert parse_mpu6050_line(b"Initializing I2C devices...\r\n") is None
    assert parse_mpu6050_line(b"ypr\t1.0\t2.0\t3.0\r\n") is None
    with pytest.raises(FrameError, match="6"):
        parse_mpu6050_line(b"a/g:\t1\t2\t3\r\n")
    with pytest.raises(FrameError, match="int16"):
        parse_mpu6050_line(b"a/g:\t1\t2\t3\t4\t5\t99999\r\n")
