"""The one input queue: every outside input enters here, stamped with its tick.

Sensor frames and keys are pushed with the tick at which they take effect; the
schedule drains one tick's worth before running it. Recording the queue to a file and
loading that file later reproduces a run exactly, because the simulation sees nothing
else from outside. A channel is declared as an `Input` schema (engine.ecs.schema): its
records are packed numpy records with named fields.

Recording format (little-endian, streamable, flushed as it goes):
    b"FVINPUT2\\n", then one JSON line {"channels": {name: [[field, dtype, shape], ...]}},
    then records: int64 tick, uint16 channel number (channels sorted by name), uint32 byte
    count, the packed record.
"""

from __future__ import annotations

import json
import os
import struct
from typing import Any, BinaryIO

import numpy as np

from engine.ecs.errors import RecordingError, SchemaError
from engine.ecs.schema import Input

MAGIC = b"FVINPUT2\n"
_OLDER = b"FVINPUT1\n"
_RECORD = struct.Struct("<qHI")
MAX_HEADER_BYTES = 1 << 16  # a recording's or capture's JSON header line, at most


def read_headed(path: str | os.PathLike[str], magic: bytes, what: str) -> tuple[str, dict[str, Any], bytes, int]:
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
    if end < 0 or end - len(magic) > MAX_HEADER_BYTES:
        raise RecordingError(f"{where}: bad header (no header line of at most {MAX_HEADER_BYTES} bytes)")
    try:
        header = json.loads(data[len(magic):end])
        if not isinstance(header, dict):
            raise ValueError("not a JSON object")
    except (ValueError, RecursionError) as exc:  # RecursionError: JSON nested deeper than Python recurses
        raise RecordingError(f"{where}: bad header ({type(exc).__name__}: {str(exc)[:80]})") from None
    return where, header, data, end + 1


class InputQueue:
    def __init__(self, channels: tuple[type[Input], ...]):
        self.channels = tuple(sorted(channels, key=lambda c: c.__name__))
        self._number = {c: i for i, c in enumerate(self.channels)}
        self._by_name = {c.__name__: c for c in self.channels}
        self._pending: dict[int, list[tuple[int, np.ndarray]]] = {}
        self._empty = {c: np.zeros(0, c.record_dtype()) for c in self.channels}
        self._layouts = [(tuple(f.name for f in c.fields), tuple(f.shape for f in c.fields), c.record_dtype())
                         for c in self.channels]
        self._recording: BinaryIO | None = None
        self.next_tick = 0  # the tick a live push lands on; the game loop keeps it current
        self.about: dict[str, Any] = {}   # the last loaded recording's `about` (record_to)

    def push(self, channel: type[Input], tick: int | None = None, **values: Any) -> None:
        """Queue one record of `channel`, its fields given by name, for `tick` (default:
        next_tick); a field with a default may be left out. A missing, unknown or misshapen
        field is a SchemaError."""
        number = self._channel(channel)
        names, shapes, dtype = self._layouts[number]
        defaults = {f.name: f.default for f in channel.fields if f.default is not None and f.name not in values}
        if len(values) + len(defaults) != len(names) or not all(n in values or n in defaults for n in names):
            raise SchemaError(f"input {channel.__name__} takes {list(names)}, got {sorted(values)}")
        record = np.zeros((), dtype)
        for name, shape in zip(names, shapes):
            value = values[name] if name in values else defaults[name]
            if _shape(value) != shape:  # exactly the declared shape: nothing is broadcast
                raise SchemaError(f"input {channel.__name__}.{name} has shape {shape}, got {_shape(value)}")
            try:
                record[name] = value
            except (ValueError, TypeError) as exc:
                raise SchemaError(f"input {channel.__name__}.{name}: {exc}") from None
        tick = self.next_tick if tick is None else int(tick)
        self._pending.setdefault(tick, []).append((number, record))

    def drain(self, tick: int) -> dict[type[Input], np.ndarray]:
        """All records stamped `tick`, per channel, in arrival order; later ticks stay queued.
        A recording receives exactly what is drained: what entered the simulation."""
        records = self.take(tick)
        self.write(tick, records)
        return self.pack(records)

    def take(self, tick: int) -> list[tuple[int, np.ndarray]]:
        """The records stamped `tick` as (channel number, record), taken off the queue and not
        recorded: a network session sends them and decides when they enter the simulation."""
        return self._pending.pop(tick, [])

    def pack(self, records: list[tuple[int, np.ndarray]]) -> dict[type[Input], np.ndarray]:
        """(channel number, record) pairs as a tick's input: per channel, in the order given."""
        if not records:
            return self._empty
        out = {}
        for number, channel in enumerate(self.channels):
            rows = [r for n, r in records if n == number]
            out[channel] = np.stack(rows) if rows else self._empty[channel]
        return out

    @property
    def recording(self) -> bool:
        return self._recording is not None

    def write(self, tick: int, records: list[tuple[int, np.ndarray]]) -> None:
        """Append a tick's records to the recording, if one is being made."""
        if self._recording is None or not records:
            return
        for number, record in records:
            payload = record.tobytes()
            self._recording.write(_RECORD.pack(tick, number, len(payload)) + payload)
        self._recording.flush()

    def record_dtypes(self) -> tuple[np.dtype, ...]:
        """Each channel's packed record, by channel number."""
        return tuple(layout[2] for layout in self._layouts)

    def pending_ticks(self) -> list[int]:
        return sorted(self._pending)

    def _channel(self, channel: type[Input]) -> int:
        try:
            return self._number[channel]
        except (KeyError, TypeError):
            names = ", ".join(c.__name__ for c in self.channels)
            raise SchemaError(f"no input channel {getattr(channel, '__name__', channel)!r}; the channels are {names}") from None

    # -- recording and replay ------------------------------------------------------
    def record_to(self, path: str | os.PathLike[str], about: dict[str, Any] | None = None) -> None:
        """From now on, append every drained record to `path` (a new file); `about` goes in
        its header (what a replay must know besides the records: who drove whom, say)."""
        f = open(path, "wb")
        header: dict[str, Any] = {"channels": {c.__name__: c.describe() for c in self.channels}}
        if about:
            header["about"] = about
        f.write(MAGIC + json.dumps(header, sort_keys=True).encode() + b"\n")
        self._recording = f

    def close(self) -> None:
        if self._recording is not None:
            self._recording.close()
            self._recording = None

    def load(self, path: str | os.PathLike[str], from_tick: int = 0) -> int:
        """Queue every record of a recording stamped `from_tick` or later; returns how many.

        The recording's channels are matched by name and must have this game's fields; a
        recording may hold fewer channels than the game declares (an older one, say)."""
        try:
            where, header, data, body = read_headed(path, MAGIC, "an input recording")
        except RecordingError:
            if _starts_with(path, _OLDER):
                raise RecordingError(f"{os.fspath(path)}: an input recording of an older format (FVINPUT1: "
                                     f"channels without field names); record it again") from None
            raise
        saved = header.get("channels")
        if not isinstance(saved, dict):
            raise RecordingError(f"{where}: bad header (no channels)")
        names = sorted(saved)
        layouts = []
        for name in names:
            channel = self._by_name.get(name)
            if channel is None:
                raise RecordingError(f"{where}: recorded channel {name!r} is not one of "
                                     f"{', '.join(self._by_name)}")
            recorded = channel.record_dtype() if saved[name] == channel.describe() else _older_layout(channel, saved[name])
            if recorded is None:
                raise RecordingError(f"{where}: recorded channel {name} has fields {saved[name]}; this game's "
                                     f"{name} has {channel.describe()}")
            layouts.append((self._number[channel], recorded, channel))
        pos, count = body, 0
        while pos < len(data):
            if pos + _RECORD.size > len(data):
                raise RecordingError(f"{where}: truncated record header at byte {pos}")
            tick, number, nbytes = _RECORD.unpack_from(data, pos)
            pos += _RECORD.size
            if number >= len(layouts):
                raise RecordingError(f"{where}: record at byte {pos - _RECORD.size} names channel {number}")
            ours, dtype, channel = layouts[number]
            if nbytes != dtype.itemsize or pos + nbytes > len(data):
                raise RecordingError(f"{where}: record at byte {pos - _RECORD.size} has a bad length {nbytes}")
            if tick >= from_tick:
                record = _with_defaults(channel, np.frombuffer(data, dtype, 1, pos).reshape(()))
                self._pending.setdefault(tick, []).append((ours, record))
                count += 1
            pos += nbytes
        about = header.get("about")
        self.about = about if isinstance(about, dict) else {}
        return count


def _older_layout(channel: type[Input], recorded: list[Any]) -> np.dtype | None:
    """The record layout of a recording made before some of `channel`'s fields were declared
    (each of those has a default), or None if `recorded` is not such a layout."""
    current = channel.describe()
    missing = [f for f, described in zip(channel.fields, current) if described not in recorded]
    if [d for d in current if d in recorded] != recorded or any(f.default is None for f in missing):
        return None
    return np.dtype([(f.name, f.dtype, f.shape) for f in channel.fields if f not in missing])


def _with_defaults(channel: type[Input], recorded: np.ndarray) -> np.ndarray:
    """A recorded record in the channel's own layout; fields it lacks take their defaults."""
    if recorded.dtype == channel.record_dtype():
        return recorded.copy()
    record = np.zeros((), channel.record_dtype())
    for f in channel.fields:
        record[f.name] = recorded[f.name] if f.name in (recorded.dtype.names or ()) else f.default
    return record


def _starts_with(path: str | os.PathLike[str], magic: bytes) -> bool:
    try:
        with open(path, "rb") as f:
            return f.read(len(magic)) == magic
    except OSError:
        return False


def _shape(value: Any) -> tuple[int, ...]:
    """np.shape, without its cost for the arrays and numbers a sensor sample is made of."""
    if isinstance(value, np.ndarray):
        shape: tuple[int, ...] = value.shape
        return shape
    if isinstance(value, (int, float, np.generic)):
        return ()
    return tuple(np.shape(value))
