"""Byte framing shared by the serial formats: COBS packets split on 0x00, checksummed
text lines, and the CRCs the formats use.

COBS (Cheshire and Baker, 1999) removes every zero byte from a packet, so a 0x00 on the
wire always ends a frame and a reader resynchronises after noise at the next one.
"""

from __future__ import annotations

import binascii
import zlib

import numpy as np

from engine.ecs.jit import kernel


class FrameError(ValueError):
    """One frame that cannot be decoded; the stream goes on at the next frame."""


def cobs_encode(data: bytes) -> bytes:
    buf = np.frombuffer(data, np.uint8)
    out = np.empty(buf.shape[0] + buf.shape[0] // 254 + 2, np.uint8)
    return out[:_cobs_encode(buf, out)].tobytes()


def cobs_decode(data: bytes) -> bytes:
    buf = np.frombuffer(data, np.uint8)
    out = np.empty(buf.shape[0], np.uint8)
    n = _cobs_decode(buf, out)
    if n == -1:
        raise FrameError("COBS: zero byte inside a frame")
    if n == -2:
        raise FrameError("COBS: block runs past the frame")
    return out[:n].tobytes()


@kernel
def _cobs_encode(data, out):
    """COBS-encode data into out (room for len + len // 254 + 2); returns the length."""
    code_at, n, code = 0, 1, 1
    for byte in data:
        if byte == 0:
            out[code_at] = code
            code_at, code = n, 1
            n += 1
        else:
            out[n] = byte
            n += 1
            code += 1
            if code == 255:
                out[code_at] = code
                code_at, code = n, 1
                n += 1
    out[code_at] = code
    return n


@kernel
def _cobs_decode(data, out):
    """Decode into out; returns the length, -1 for a zero inside, -2 for a block too long."""
    i, n, size = 0, 0, data.shape[0]
    while i < size:
        code = data[i]
        if code == 0:
            return -1
        end = i + code
        if end > size:
            return -2
        for k in range(i + 1, end):
            out[n] = data[k]
            n += 1
        i = end
        if code != 255 and i < size:
            out[n] = 0
            n += 1
    return n


def crc16_ccitt(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF); of b"123456789" it is 0x29B1."""
    return binascii.crc_hqx(data, 0xFFFF)


def crc32_ps(report: bytes, seed: int = 0xA1) -> int:
    """The PlayStation Bluetooth input CRC: zlib CRC-32 over the seed byte and the report."""
    return zlib.crc32(bytes([seed]) + report) & 0xFFFFFFFF


def nmea_checksum(body: bytes) -> int:
    """XOR of the bytes between '$' and '*'."""
    x = 0
    for b in body:
        x ^= b
    return x


class Splitter:
    """Incremental splitter of a byte stream on a delimiter, with a cap on frame length:
    bytes are fed as they arrive (in any split), whole frames come out; an over-long run
    without a delimiter is garbage and is dropped (counted), never buffered forever."""

    def __init__(self, delimiter: bytes, max_frame: int):
        self.delimiter = delimiter
        self.max_frame = max_frame
        self._buf = bytearray()
        self.overflows = 0

    def feed(self, data: bytes) -> list[bytes]:
        self._buf += data
        parts = self._buf.split(self.delimiter)
        self._buf = bytearray(parts.pop())
        if len(self._buf) > self.max_frame:
            self._buf.clear()
            self.overflows += 1
        frames = []
        for part in parts:
            if len(part) > self.max_frame:
                self.overflows += 1
            elif part:
                frames.append(bytes(part))
        return frames
