"""IMU samples and the serial IMU formats: the IMF1 binary frame (the SKF1 framing with
magic "IMF1") and the text lines of the common MPU6050 Arduino sketch.

IMF1, little-endian, COBS-framed like SKF1:
    0 "IMF1"  4 u8 sensor id  5 u16 sequence  7 u64 time of the first sample (us)
    15 u16 LSB per g  17 u16 LSB per deg/s  19 n x (ax, ay, az, gx, gy, gz int16)
    -2 u16 CRC-16/CCITT-FALSE
The samples of one frame are 1/rate apart; the rate is the source's (data/sensors.toml).

MPU6050_raw (i2cdevlib) prints "a/g:\\t<ax>\\t<ay>\\t<az>\\t<gx>\\t<gy>\\t<gz>\\r\\n" in raw LSB;
banners and other sentences are not samples and are skipped.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from engine.sensors.framing import FrameError, crc16_ccitt

IMF1_MAGIC = b"IMF1"
IMF1_HEADER = struct.Struct("<4sBHQHH")
INT16_FULL_SCALE = 32767


@dataclass(frozen=True)
class ImuSamples:
    """Consecutive samples of one IMU in physical units, sensor axes."""
    t: np.ndarray        # (n,) seconds, on the device's clock where it has one
    accel: np.ndarray    # (n, 3) g
    gyro: np.ndarray     # (n, 3) deg/s
    clipped: np.ndarray  # (n,) bool: a raw value at full scale


def from_raw(t, raw: np.ndarray, lsb_per_g, lsb_per_dps, bias_dps=0.0) -> ImuSamples:
    """raw (n, 6) int counts [ax, ay, az, gx, gy, gz] to physical units."""
    raw = np.asarray(raw, np.float64).reshape(-1, 6)
    clipped = np.any(np.abs(raw) >= INT16_FULL_SCALE, axis=1)
    return ImuSamples(np.asarray(t, np.float64), raw[:, :3] / lsb_per_g, raw[:, 3:] / lsb_per_dps - bias_dps,
                      clipped)


def encode_imf1(sensor: int, seq: int, t_us: int, lsb_per_g: int, lsb_per_dps: int, raw: np.ndarray) -> bytes:
    raw = np.clip(np.round(np.asarray(raw)), -32768, 32767).astype("<i2")
    out = IMF1_HEADER.pack(IMF1_MAGIC, sensor, seq & 0xFFFF, t_us, lsb_per_g, lsb_per_dps) + raw.tobytes()
    return out + struct.pack("<H", crc16_ccitt(out))


def decode_imf1(payload: bytes, rate_hz: float) -> tuple[int, int, ImuSamples]:
    """(sensor id, sequence, samples) of one IMF1 frame with COBS already removed."""
    if len(payload) < IMF1_HEADER.size + 2:
        raise FrameError(f"IMF1: frame of {len(payload)} bytes is shorter than a header")
    if crc16_ccitt(payload[:-2]) != struct.unpack_from("<H", payload, len(payload) - 2)[0]:
        raise FrameError("IMF1: CRC mismatch")
    magic, sensor, seq, t_us, lsb_g, lsb_dps = IMF1_HEADER.unpack_from(payload)
    if magic != IMF1_MAGIC:
        raise FrameError(f"IMF1: bad magic {magic!r}")
    body = len(payload) - 2 - IMF1_HEADER.size
    if body <= 0 or body % 12:
        raise FrameError(f"IMF1: {body} bytes of samples is not a whole number of 12-byte samples")
    if lsb_g == 0 or lsb_dps == 0:
        raise FrameError("IMF1: zero scale")
    raw = np.frombuffer(payload, "<i2", body // 2, IMF1_HEADER.size).reshape(-1, 6)
    t = t_us * 1e-6 + np.arange(raw.shape[0]) / rate_hz
    return sensor, seq, from_raw(t, raw, lsb_g, lsb_dps)


def format_mpu6050_line(raw) -> bytes:
    return ("a/g:\t" + "\t".join(str(int(v)) for v in raw) + "\r\n").encode()


def parse_mpu6050_line(line: bytes) -> np.ndarray | None:
    """Raw counts (6,) of an 'a/g:' line; None for banners and other sentences; FrameError
    for an 'a/g:' line that is damaged."""
    text = line.strip()
    if not text.startswith(b"a/g:"):
        return None
    fields = text[4:].split()
    if len(fields) != 6:
        raise FrameError(f"MPU6050: 'a/g:' line with {len(fields)} values, expected 6")
    try:
        raw = np.array([int(f) for f in fields], np.float64)
    except (ValueError, OverflowError):  # a line-noise run of digits overflows a float
        raise FrameError("MPU6050: a value is not an integer of a sensible size") from None
    if np.any(np.abs(raw) > 32768):
        raise FrameError("MPU6050: value outside int16")
    return raw
