"""The one input queue: every outside input enters here, stamped with its tick.

Sensor frames and keys are pushed with the tick at which they take effect; the
schedule drains one tick's worth before running it. Recording the queue to a file and
loading that file later reproduces a run exactly, because the simulation sees nothing
else from outside.

Recording format (little-endian, streamable, flushed as it goes):
    b"FVINPUT1\\n", then one JSON line {"channels": {name: [dtype, shape]}},
    then records: int64 tick, uint16 channel number, uint32 byte count, payload.
"""

from __future__ import annotations

import json
import os
import struct

import numpy as np

from engine.ecs.errors import RecordingError, SchemaError

MAGIC = b"FVINPUT1\n"
_RECORD = struct.Struct("<qHI")


def read_headed(path, magic: bytes, what: str) -> tuple[str, dict, bytes, int]:
    """A file of our binary formats: magic, one JSON header line, records. Returns (its
    name, the header, all its bytes, where the records start); RecordingError otherwise."""
    where = os.fspath(path)
    try:
        with open(where, "rb") as f:
            data = f.read()
    except OSError as exc:
        raise RecordingError(f"{where}: cannot read ({exc.strerror})") from None
    if not data.startswith(magic):
        raise RecordingError(f"{where}: not {what} (bad magic)")
    end = data.find(b"\n", len(magic))
    try:
        header = json.loads(data[len(magic):end])
        if not isinstance(header, dict):
            raise ValueError("not a JSON object")
    except ValueError as exc:
        raise RecordingError(f"{where}: bad header ({exc})") from None
    return where, header, data, end + 1


class InputQueue:
    def __init__(self, channels: dict[str, tuple]):
        """channels: name -> (dtype, per-record shape)."""
        self.channels = {name: (np.dtype(dt), tuple(shape)) for name, (dt, shape) in sorted(channels.items())}
        self._names = list(self.channels)
        self._pending: dict[int, list[tuple[int, np.ndarray]]] = {}
        self._empty = {n: np.zeros((0,) + shape, dt) for n, (dt, shape) in self.channels.items()}
        self._recording = None
        self.next_tick = 0  # the tick a live push lands on; the game loop keeps it current

    def push(self, channel: str, data, tick: int | None = None) -> None:
        dtype, shape = self._channel(channel)
        arr = np.asarray(data, dtype)
        if arr.shape != shape:
            raise SchemaError(f"input {channel!r} takes records of shape {shape}, got {arr.shape}")
        tick = self.next_tick if tick is None else int(tick)
        number = self._names.index(channel)
        self._pending.setdefault(tick, []).append((number, arr))

    def drain(self, tick: int) -> dict[str, np.ndarray]:
        """All records stamped `tick`, per channel, in arrival order; later ticks stay queued.
        A recording receives exactly what is drained: what entered the simulation."""
        records = self._pending.pop(tick, None)
        if not records:
            return self._empty
        if self._recording is not None:
            for number, arr in records:
                payload = arr.tobytes()
                self._recording.write(_RECORD.pack(tick, number, len(payload)) + payload)
            self._recording.flush()
        out = {}
        for number, name in enumerate(self._names):
            rows = [arr for n, arr in records if n == number]
            out[name] = np.stack(rows) if rows else self._empty[name]
        return out

    def pending_ticks(self) -> list[int]:
        return sorted(self._pending)

    def _channel(self, channel: str):
        try:
            return self.channels[channel]
        except KeyError:
            raise SchemaError(f"no input channel {channel!r}; the channels are {', '.join(self._names)}") from None

    # -- recording and replay ------------------------------------------------------
    def record_to(self, path: str | os.PathLike) -> None:
        """From now on, append every drained record to `path` (a new file)."""
        f = open(path, "wb")
        header = {"channels": {n: [dt.str, list(shape)] for n, (dt, shape) in self.channels.items()}}
        f.write(MAGIC + json.dumps(header, sort_keys=True).encode() + b"\n")
        self._recording = f

    def close(self) -> None:
        if self._recording is not None:
            self._recording.close()
            self._recording = None

    def load(self, path: str | os.PathLike, from_tick: int = 0) -> int:
        """Queue every record of a recording stamped `from_tick` or later; returns how many."""
        where, header, data, body = read_headed(path, MAGIC, "an input recording")
        try:
            saved = {n: (np.dtype(dt), tuple(shape)) for n, (dt, shape) in header["channels"].items()}
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            raise RecordingError(f"{where}: bad header ({exc})") from None
        for name, layout in saved.items():  # older recordings may hold fewer channels
            if self.channels.get(name) != layout:
                raise RecordingError(f"{where}: recorded channel {name!r} {layout} is not one of {self._names}")
        names = sorted(saved)
        pos, count = body, 0
        while pos < len(data):
            if pos + _RECORD.size > len(data):
                raise RecordingError(f"{where}: truncated record header at byte {pos}")
            tick, number, nbytes = _RECORD.unpack_from(data, pos)
            pos += _RECORD.size
            if number >= len(names):
                raise RecordingError(f"{where}: record at byte {pos - _RECORD.size} names channel {number}")
            dtype, shape = saved[names[number]]
            if nbytes != dtype.itemsize * int(np.prod(shape)) or pos + nbytes > len(data):
                raise RecordingError(f"{where}: record at byte {pos - _RECORD.size} has a bad length {nbytes}")
            if tick >= from_tick:
                arr = np.frombuffer(data, dtype, int(np.prod(shape)), pos).reshape(shape).copy()
                self._pending.setdefault(tick, []).append((self._names.index(names[number]), arr))
                count += 1
            pos += nbytes
        return count
