"""Sony DualShock 4 and DualSense over HID (Linux hid-playstation.c; psdevwiki DS4-USB).

Input reports as hidapi returns them (report id at byte 0), gyro then accel as int16 LE:

    pad        transport  id    bytes  timestamp          gyro   accel  CRC32
    DS4        USB        0x01  64     10 (u16, 16/3 us)  13     19     -
    DS4        Bluetooth  0x11  78     12                 15     21     74
    DualSense  USB        0x01  64     28 (u32, 1/3 us)   16     22     -
    DualSense  Bluetooth  0x31  78     29                 17     23     74

Over Bluetooth a pad sends short reports until the host reads feature report 0x05; the
Bluetooth CRC is zlib's CRC-32 over 0xA1 and the report without its last 4 bytes.
Calibration (feature 0x02 on DS4 USB, 0x05 otherwise): gyro bias, the plus/minus pairs
(p+ p- y+ y- r+ r- on USB and DualSense; p+ y+ r+ p- y- r- on DS4 Bluetooth), gyro speed
+/-, then accel x+ x- y+ y- z+ z-, all int16 LE from byte 1.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from engine.sensors.framing import FrameError, crc32_ps
from engine.sensors.imu import ImuSamples

VENDOR = 0x054C
DS4_PRODUCTS = {0x05C4: "DualShock 4", 0x09CC: "DualShock 4 v2", 0x0BA0: "DualShock 4 dongle"}
DUALSENSE_PRODUCTS = {0x0CE6: "DualSense", 0x0DF2: "DualSense Edge"}


@dataclass(frozen=True)
class Layout:
    pad: str
    bluetooth: bool
    report_id: int
    size: int
    timestamp: int
    timestamp_bytes: int
    timestamp_seconds: float      # per count
    gyro: int
    accel: int
    calibration_id: int
    calibration_size: int
    interleaved_pairs: bool       # p+ y+ r+ p- y- r- (DS4 Bluetooth)


LAYOUTS = {
    ("ds4", False): Layout("ds4", False, 0x01, 64, 10, 2, 16.0 / 3.0 * 1e-6, 13, 19, 0x02, 37, False),
    ("ds4", True): Layout("ds4", True, 0x11, 78, 12, 2, 16.0 / 3.0 * 1e-6, 15, 21, 0x05, 41, True),
    ("dualsense", False): Layout("dualsense", False, 0x01, 64, 28, 4, 1.0 / 3.0 * 1e-6, 16, 22, 0x05, 41, False),
    ("dualsense", True): Layout("dualsense", True, 0x31, 78, 29, 4, 1.0 / 3.0 * 1e-6, 17, 23, 0x05, 41, False),
}


@dataclass(frozen=True)
class Calibration:
    gyro_bias: np.ndarray    # (3,) counts
    gyro_plus: np.ndarray
    gyro_minus: np.ndarray
    speed_plus: float
    speed_minus: float
    acc_plus: np.ndarray
    acc_minus: np.ndarray

    @classmethod
    def parse(cls, report: bytes, layout: Layout) -> Calibration:
        if len(report) < 35 or report[0] != layout.calibration_id:
            raise FrameError(f"{layout.pad}: calibration report {report[:1].hex()} of {len(report)} bytes")
        v = np.frombuffer(bytes(report[1:35]), "<i2").astype(np.float64)
        bias, pairs, speed, acc = v[0:3], v[3:9], v[9:11], v[11:17]
        plus, minus = (pairs[:3], pairs[3:]) if layout.interleaved_pairs else (pairs[0::2], pairs[1::2])
        cal = cls(bias, plus, minus, float(speed[0]), float(speed[1]), acc[0::2], acc[1::2])
        if np.any(plus == minus) or np.any(cal.acc_plus == cal.acc_minus) or speed[0] + speed[1] == 0:
            raise FrameError(f"{layout.pad}: calibration with a zero range")
        return cal

    def encode(self, layout: Layout) -> bytes:
        pairs = (np.concatenate([self.gyro_plus, self.gyro_minus]) if layout.interleaved_pairs
                 else np.column_stack([self.gyro_plus, self.gyro_minus]).ravel())
        acc = np.column_stack([self.acc_plus, self.acc_minus]).ravel()
        body = np.concatenate([self.gyro_bias, pairs, [self.speed_plus, self.speed_minus], acc]).astype("<i2")
        return bytes([layout.calibration_id]) + body.tobytes() + bytes(layout.calibration_size - 35)

    def gyro_dps(self, raw: np.ndarray) -> np.ndarray:
        # The kernel's form: bias removed, range from |plus - bias| + |minus - bias|.
        span = np.abs(self.gyro_plus - self.gyro_bias) + np.abs(self.gyro_minus - self.gyro_bias)
        return (raw - self.gyro_bias) * (self.speed_plus + self.speed_minus) / span

    def accel_g(self, raw: np.ndarray) -> np.ndarray:
        span = self.acc_plus - self.acc_minus
        return (raw - (self.acc_plus - span / 2)) * 2.0 / span


def check_crc(report: bytes) -> bool:
    return crc32_ps(bytes(report[:-4])) == struct.unpack_from("<I", bytes(report), len(report) - 4)[0]


def decode_report(report: bytes, layout: Layout, cal: Calibration) -> tuple[int, ImuSamples] | None:
    """(timestamp counter, one sample) of a full input report; None for a short Bluetooth
    report (before the calibration read); FrameError for a damaged one."""
    if not report or report[0] != layout.report_id or (layout.bluetooth and len(report) < layout.size):
        return None
    if len(report) < layout.size:
        raise FrameError(f"{layout.pad}: report of {len(report)} bytes, expected {layout.size}")
    report = bytes(report[:layout.size])
    if layout.bluetooth and not check_crc(report):
        raise FrameError(f"{layout.pad}: Bluetooth CRC mismatch")
    fmt = "<H" if layout.timestamp_bytes == 2 else "<I"
    stamp = struct.unpack_from(fmt, report, layout.timestamp)[0]
    gyro = np.frombuffer(report, "<i2", 3, layout.gyro).astype(np.float64)
    acc = np.frombuffer(report, "<i2", 3, layout.accel).astype(np.float64)
    clipped = bool(np.any(np.abs(np.concatenate([gyro, acc])) >= 32767))
    return stamp, ImuSamples(np.zeros(1), cal.accel_g(acc)[None], cal.gyro_dps(gyro)[None], np.array([clipped]))


def encode_report(layout: Layout, stamp: int, gyro_raw, acc_raw) -> bytes:
    """A full input report (for fake devices and tests), with its CRC over Bluetooth."""
    out = bytearray(layout.size)
    out[0] = layout.report_id
    fmt = "<H" if layout.timestamp_bytes == 2 else "<I"
    struct.pack_into(fmt, out, layout.timestamp, stamp & (0xFFFF if layout.timestamp_bytes == 2 else 0xFFFFFFFF))
    out[layout.gyro:layout.gyro + 6] = np.clip(np.round(gyro_raw), -32768, 32767).astype("<i2").tobytes()
    out[layout.accel:layout.accel + 6] = np.clip(np.round(acc_raw), -32768, 32767).astype("<i2").tobytes()
    if layout.bluetooth:
        struct.pack_into("<I", out, layout.size - 4, crc32_ps(bytes(out[:-4])))
    return bytes(out)
