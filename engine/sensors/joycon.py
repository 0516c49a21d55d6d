"""Nintendo Joy-Con over HID: the subcommand protocol, the SPI calibration and the 0x30
full-mode IMU reports (dekuNukem/Nintendo_Switch_Reverse_Engineering; Linux hid-nintendo).

Output 0x01: [0x01, counter 0-15, 8 bytes neutral rumble, subcommand, arguments].
Input 0x21 answers it: byte 13 ACK (MSB set), byte 14 the subcommand, data from 15
(an SPI read echoes address and size in 15-19, data from 20).
Input 0x30: three IMU samples 5 ms apart at bytes 13, 25, 37, each
accel x, y, z, gyro 1, 2, 3 as int16 LE.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from engine.sensors.framing import FrameError
from engine.sensors.imu import ImuSamples

VENDOR = 0x057E
PRODUCTS = {0x2006: "L", 0x2007: "R"}
RUMBLE_NEUTRAL = bytes([0x00, 0x01, 0x40, 0x40, 0x00, 0x01, 0x40, 0x40])
SPI_READ, ENABLE_IMU, IMU_SENSITIVITY, REPORT_MODE = 0x10, 0x40, 0x41, 0x03
FULL_MODE = 0x30
FACTORY_CALIBRATION, USER_CALIBRATION_MAGIC, USER_CALIBRATION = 0x6020, 0x8026, 0x8028
REPORT_BYTES = 49
SAMPLE_SECONDS = 0.005             # three samples per 15 ms report
ACC_RANGE_CODES = {8: 0x00, 4: 0x01, 2: 0x02, 16: 0x03}
GYRO_RANGE_CODES = {250: 0x00, 500: 0x01, 1000: 0x02, 2000: 0x03}


def subcommand(counter: int, command: int, args: bytes = b"") -> bytes:
    return bytes([0x01, counter & 0x0F]) + RUMBLE_NEUTRAL + bytes([command]) + args


def spi_read_args(address: int, size: int) -> bytes:
    return struct.pack("<IB", address, size)


def reply_data(report: bytes, command: int) -> bytes | None:
    """The data of a 0x21 reply to `command`, or None if `report` is something else."""
    if len(report) < 15 or report[0] != 0x21 or report[14] != command:
        return None
    if not report[13] & 0x80:
        raise FrameError(f"Joy-Con: subcommand {command:#04x} was refused (NACK {report[13]:#04x})")
    return bytes(report[15:])


@dataclass(frozen=True)
class Calibration:
    acc_origin: np.ndarray     # (3,) counts
    acc_coeff: np.ndarray
    gyro_offset: np.ndarray
    gyro_coeff: np.ndarray

    @classmethod
    def parse(cls, spi: bytes) -> Calibration:
        """The 24 bytes at 0x6020 (factory) or 0x8028 (user): 4 groups of 3 int16 LE."""
        if len(spi) < 24:
            raise FrameError(f"Joy-Con: calibration of {len(spi)} bytes, expected 24")
        v = np.frombuffer(spi[:24], "<i2").astype(np.float64).reshape(4, 3)
        if np.any(v[1] == v[0]) or np.any(v[3] == v[2]):
            raise FrameError("Joy-Con: calibration coefficients equal their offsets")
        return cls(v[0], v[1], v[2], v[3])

    def encode(self) -> bytes:
        return np.concatenate([self.acc_origin, self.acc_coeff, self.gyro_offset,
                               self.gyro_coeff]).astype("<i2").tobytes()


def decode_full_report(report: bytes, cal: Calibration, acc_range_g: float, t0: float) -> tuple[int, ImuSamples]:
    """(timer byte, three samples from t0) of one 0x30 report, with the calibration formulas
    acc_g = raw * 4 / (coeff - origin) (for +-8 g, scaled to the range set) and
    gyro_dps = (raw - offset) * 936 / (coeff - offset)."""
    if len(report) < REPORT_BYTES or report[0] != FULL_MODE:
        raise FrameError(f"Joy-Con: not a 0x30 report ({len(report)} bytes)")
    raw = np.frombuffer(bytes(report[13:49]), "<i2").astype(np.float64).reshape(3, 6)
    acc = raw[:, :3] * 4.0 / (cal.acc_coeff - cal.acc_origin) * (acc_range_g / 8.0)
    gyro = (raw[:, 3:] - cal.gyro_offset) * 936.0 / (cal.gyro_coeff - cal.gyro_offset)
    clipped = np.any(np.abs(raw) >= 32767, axis=1)
    t = t0 + np.arange(3) * SAMPLE_SECONDS
    return report[1], ImuSamples(t, acc, gyro, clipped)


def encode_full_report(timer: int, raw: np.ndarray) -> bytes:
    """A 0x30 report carrying raw (3, 6) counts (for fake devices and tests)."""
    head = bytes([FULL_MODE, timer & 0xFF, 0x8E, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x0C])
    return head + np.clip(np.round(raw), -32768, 32767).astype("<i2").tobytes()


def init_sequence(acc_range_g: int, gyro_range_dps: int) -> list[tuple[int, bytes]]:
    """Subcommands after the calibration reads: IMU on, sensitivity, full mode. Never SPI
    write or erase (0x11, 0x12): they can destroy the factory calibration."""
    sensitivity = bytes([GYRO_RANGE_CODES[gyro_range_dps], ACC_RANGE_CODES[acc_range_g], 0x01, 0x01])
    return [(ENABLE_IMU, b"\x01"), (IMU_SENSITIVITY, sensitivity), (REPORT_MODE, bytes([FULL_MODE]))]
