"""Events: typed records in columns, double buffered.

Lifetime, the one rule: an event emitted during tick t can be read during the rest of
tick t (`current()`) and during all of tick t+1 (`previous()`); at the start of tick
t+2 it is gone. So a system later in the order reads `current()`, and one earlier in the
order than the emitter reads `previous()`; each event is seen exactly once either way.

Kernels emit in bulk: `reserve(n)` returns columns with room for n more records and a
one-element count array that the kernel advances; plain Python uses `emit(...)`.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np

from engine.ecs.arena import Layout, arena_bytes, arena_views
from engine.ecs.errors import SchemaError
from engine.ecs.schema import Event


class BufferState(NamedTuple):
    rows: int
    capacity: int
    arena: np.ndarray | None   # a copy of the arena; None when it held nothing


class _Buffer:
    """One tick's events: the columns are contiguous blocks of one byte arena, so a buffer
    is saved and restored as one copy."""

    def __init__(self, event: type[Event], capacity: int):
        self.layout: Layout = [(f.name, f.dtype, f.shape) for f in event.fields]
        self.count = np.zeros(1, np.int64)
        self._use(capacity, np.zeros(arena_bytes(self.layout, capacity), np.uint8))

    def _use(self, capacity: int, arena: np.ndarray) -> None:
        self.capacity, self.arena = capacity, arena
        self.columns = arena_views(arena, self.layout, capacity)
        self._empty = BufferState(0, capacity, None)
        self._viewed: tuple[int, Mapping[str, np.ndarray]] = (-1, {})   # the last view(): (its count, it)

    def grow_to(self, needed: int) -> None:
        if needed <= self.capacity:
            return
        cap = self.capacity
        while cap < needed:
            cap *= 2
        old = self.columns
        self._use(cap, np.zeros(arena_bytes(self.layout, cap), np.uint8))
        for name, col in old.items():
            self.columns[name][: col.shape[0]] = col

    def save(self) -> BufferState:
        n = int(self.count[0])
        if not n:
            return self._empty   # (immutable: one serves every save of an empty buffer)
        return BufferState(n, self.capacity, self.arena.copy())

    def restore(self, saved: BufferState) -> None:
        if saved.arena is not None:
            if saved.capacity == self.capacity:
                np.copyto(self.arena, saved.arena)
            else:   # the capacity it had when saved, its columns laid out for it
                self._use(saved.capacity, saved.arena.copy())
        self.count[0] = saved.rows

    def view(self) -> Mapping[str, np.ndarray]:
        """The records, a column per field (read-only: handed out again while the count is the same)."""
        n = int(self.count[0])
        if self._viewed[0] != n:
            self._viewed = (n, MappingProxyType({name: col[:n] for name, col in self.columns.items()}))
        return self._viewed[1]


class EventChannel:
    def __init__(self, event: type[Event], capacity: int = 16):
        self.event = event
        self._current = _Buffer(event, capacity)
        self._previous = _Buffer(event, capacity)

    def swap(self) -> None:
        """Start of a tick: this tick's events become last tick's; the oldest are dropped."""
        self._previous, self._current = self._current, self._previous
        self._current.count[0] = 0

    def current(self) -> Mapping[str, np.ndarray]:
        return self._current.view()

    def previous(self) -> Mapping[str, np.ndarray]:
        return self._previous.view()

    def __len__(self) -> int:
        return int(self._current.count[0])

    def emit(self, **values: Any) -> None:
        cols, count = self.reserve(1)
        row = int(count[0])
        for name, value in values.items():
            if name not in cols:
                raise SchemaError(f"event {self.event.__name__} has no field {name!r}")
            cols[name][row] = value
        count[0] = row + 1

    def emit_many(self, **columns: Any) -> None:
        """Append len(first column) records at once; each value is an array (or a scalar for all)."""
        n = max(np.shape(v)[0] if np.ndim(v) else 1 for v in columns.values())
        cols, count = self.reserve(n)
        start = int(count[0])
        for name, value in columns.items():
            if name not in cols:
                raise SchemaError(f"event {self.event.__name__} has no field {name!r}")
            cols[name][start:start + n] = value
        count[0] = start + n

    def reserve(self, n: int) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Room for n more records: (full columns, count array). Write rows count..count+n-1."""
        buf = self._current
        buf.grow_to(int(buf.count[0]) + n)
        return buf.columns, buf.count

    # -- state for hashing and snapshots -------------------------------------------
    def save(self) -> tuple[BufferState, BufferState]:
        return self._current.save(), self._previous.save()

    def restore(self, saved: tuple[BufferState, BufferState]) -> None:
        self._current.restore(saved[0])
        self._previous.restore(saved[1])

    def saved_arrays(self, saved: tuple[BufferState, BufferState]) -> dict[str, np.ndarray]:
        """What state_arrays gives, of a saved state."""
        layout, nothing = self._current.layout, np.zeros(0, np.uint8)
        return _named([(buf.rows, arena_views(nothing, layout, 0) if buf.arena is None else
                        arena_views(buf.arena, layout, buf.capacity)) for buf in saved])

    def state_arrays(self) -> dict[str, np.ndarray]:
        return _named([(int(buf.count[0]), buf.columns) for buf in (self._current, self._previous)])

    def load_state(self, arrays: dict[str, np.ndarray]) -> None:
        for tag, buf in (("cur", self._current), ("prev", self._previous)):
            n = int(arrays[f"{tag}#count"][0])
            buf.grow_to(n)
            for f in self.event.fields:
                buf.columns[f.name][:n] = arrays[f"{tag}.{f.name}"]
            buf.count[0] = n

    def is_empty(self) -> bool:
        return bool(self._current.count[0] == 0 and self._previous.count[0] == 0)


def _named(buffers: list[tuple[int, dict[str, np.ndarray]]]) -> dict[str, np.ndarray]:
    """The current and the previous buffer's count and first `count` rows of each column, named
    as a snapshot names them."""
    out: dict[str, np.ndarray] = {}
    for tag, (rows, columns) in zip(("cur", "prev"), buffers):
        out[f"{tag}#count"] = np.array([rows], np.int64)
        for name, col in columns.items():
            out[f"{tag}.{name}"] = col[:rows]
    return out
