"""The capture format: what a transport delivered, timestamped, for replay and for tests.

    b"FVCAP1\\n", one JSON line {"sensor": spec, "transport": kind, ...},
    then records: f64 seconds since the capture began, u8 kind, u32 byte count, bytes.
Kinds: 0 data read (a device's set-up replies among them), 2 a feature report (its id is
the first byte). Written and flushed as it goes, so a capture cut off
by a crash keeps everything before the cut.
"""

from __future__ import annotations

import json
import os
import struct
from dataclasses import dataclass

from engine.ecs.errors import RecordingError
from engine.ecs.inputs import read_headed

MAGIC = b"FVCAP1\n"
RECORD = struct.Struct("<dBI")
DATA, FEATURE = 0, 2


@dataclass(frozen=True)
class Chunk:
    t: float
    kind: int
    data: bytes


class CaptureWriter:
    """`header` is called when the first record is written (or at close): a HID device's
    product and bus are known only once it is open."""

    def __init__(self, path, header):
        self.path = os.fspath(path)
        self._header = header
        self._f = open(self.path, "wb")
        self._headed = False
        self.chunks = 0

    def _head(self) -> None:
        if not self._headed:
            self._f.write(MAGIC + json.dumps(self._header(), sort_keys=True).encode() + b"\n")
            self._headed = True

    def write(self, t: float, kind: int, data: bytes) -> None:
        self._head()
        self._f.write(RECORD.pack(t, kind, len(data)) + data)
        self._f.flush()
        self.chunks += 1

    def close(self) -> None:
        if not self._f.closed:
            self._head()
            self._f.close()


def is_capture(path) -> bool:
    """Whether a file is a sensor capture, by its content (its magic), not its name."""
    try:
        with open(path, "rb") as f:
            return f.read(len(MAGIC)) == MAGIC
    except OSError:
        return False


def read_capture(path) -> tuple[dict, list[Chunk]]:
    where, header, data, body = read_headed(path, MAGIC, "a sensor capture")
    _check_header(where, header)
    chunks, pos, last = [], body, 0.0
    while pos < len(data):
        if pos + RECORD.size > len(data):
            raise RecordingError(f"{where}: truncated record at byte {pos}")
        t, kind, n = RECORD.unpack_from(data, pos)
        if kind not in (DATA, FEATURE) or not t >= last:
            raise RecordingError(f"{where}: bad record at byte {pos} (kind {kind}, time {t})")
        if pos + RECORD.size + n > len(data):
            raise RecordingError(f"{where}: truncated record at byte {pos}: the capture is cut off")
        pos += RECORD.size
        chunks.append(Chunk(t, kind, data[pos:pos + n]))
        pos, last = pos + n, t
    return header, chunks


TRANSPORTS = ("serial", "udp", "hid", "camera")


def _check_header(where: str, header: dict) -> None:
    """A capture header field by field: what a replay needs, of the types it needs."""
    expected: dict[str, type | tuple[type, ...]] = {"sensor": str, "transport": str, "product_id": (int, type(None)),
                                                   "bluetooth": bool}
    for key, kind in expected.items():
        value = header.get(key, ...)
        if value is ... or not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            raise RecordingError(f"{where}: bad header ({key}: {value if value is not ... else 'missing'!r})")
    if header["transport"] not in TRANSPORTS:
        raise RecordingError(f"{where}: bad header (transport {header['transport']!r}, expected one of "
                             f"{', '.join(TRANSPORTS)})")
