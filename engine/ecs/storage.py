"""Column storage for one component: dense rows, preallocated, swap-remove.

This is a sparse set (EnTT style): `entities[row]` is the id stored in a dense row and
`row_of[slot]` maps an entity's slot back to its row (-1 when absent). Every field is
one numpy array whose first axis is the row. Rows stay dense: removing a row moves the
last row into the hole, so a column's first `count` rows are always the live data.

The columns (and `entities`) are contiguous blocks of one byte arena (engine.ecs.arena), so the store's
whole state is one copy (`save`) and one copy back (`restore`): a rollback saves every
tick. `version` is a number no other structure of any store has had: a cached query
or column is valid while the version it was made at is the store's. `STRUCTURE.changes`
moves whenever any store's version does, so a cache of many queries and columns (a
system's) is checked in one comparison.
"""

from __future__ import annotations

import itertools
from typing import Any, NamedTuple

import numpy as np

from engine.ecs.arena import Layout, arena_bytes, arena_views
from engine.ecs.entity import INDEX_MASK
from engine.ecs.errors import SchemaError
from engine.ecs.schema import Component

_NUMBERS = itertools.count(1)   # versions and arenas, unique in the process


class _Structure:
    """The count of structural changes of every store in the process (see the module's doc)."""
    changes = 0


STRUCTURE = _Structure()
FIRST_ARENA_BYTES = 1 << 14


class StoreState(NamedTuple):   # a tuple, not a dataclass: made for every store on every tick of a rollback session
    """A store's state in memory (ComponentStore.save)."""
    capacity: int
    rows: int               # its count
    arena: np.ndarray       # a copy of the byte arena: entities and every column
    row_of: np.ndarray
    version: int
    arena_id: int           # which arena it was copied from


class ComponentStore:
    def __init__(self, component: type[Component], capacity: int | None = None):
        self.component = component
        self.count = 0
        self._layout: Layout = [("entities", np.dtype(np.int64), ())] + [(f.name, f.dtype, f.shape)
                                                                          for f in component.fields]
        if capacity is None:   # 16 rows, fewer of a big component (a user's stream): a save copies the arena
            capacity = max(1, min(16, FIRST_ARENA_BYTES // arena_bytes(self._layout, 1)))
        self.row_of = np.full(capacity, -1, np.int32)
        self._use_arena(capacity, None)
        self.entities[:] = -1
        self._version = 0
        self._saved_row_of: tuple[int, np.ndarray] = (0, self.row_of)   # (its version, a copy of row_of): see save
        self.version = next(_NUMBERS)  # a new number on every structural change; queries cache against it

    @property
    def version(self) -> int:
        return self._version

    @version.setter
    def version(self, version: int) -> None:
        if version != self._version:
            self._version = version
            STRUCTURE.changes += 1

    @property
    def capacity(self) -> int:
        return self._capacity

    def _use_arena(self, capacity: int, arena: np.ndarray | None) -> None:
        self.arena = np.zeros(arena_bytes(self._layout, capacity), np.uint8) if arena is None else arena
        self._arena_id = next(_NUMBERS)
        self._capacity = capacity
        views = arena_views(self.arena, self._layout, capacity)
        self.entities = views.pop("entities")
        self.columns = views

    def column(self, name: str) -> np.ndarray:
        """The live rows of one field (a view: writes go to the store)."""
        try:
            return self.columns[name][: self.count]
        except KeyError:
            raise SchemaError(f"{self.component.__name__} has no field {name!r}") from None

    def row(self, slot: int) -> int:
        return int(self.row_of[slot]) if slot < self.row_of.shape[0] else -1

    def insert(self, entity: int, slot: int, values: dict[str, Any] | None = None) -> int:
        """Add the component to `entity` (or overwrite it); returns its row."""
        self._ensure_slot(slot)
        row = int(self.row_of[slot])
        if row < 0:
            if self.count == self.capacity:
                self._grow_rows()
            row = self.count
            self.count += 1
            self.entities[row] = entity
            self.row_of[slot] = row
            self._fresh(row)
            self.version = next(_NUMBERS)
        if values:
            self._assign(row, values)
        return row

    def insert_many(self, entities: np.ndarray, slots: np.ndarray) -> np.ndarray:
        """Add zeroed rows for entities that do not have the component yet; returns their rows."""
        self._ensure_slot(int(slots.max()) if slots.shape[0] else 0)
        if np.any(self.row_of[slots] >= 0):
            raise SchemaError(f"insert_many: some entities already have {self.component.__name__}")
        n = entities.shape[0]
        while self.count + n > self.capacity:
            self._grow_rows()
        rows = np.arange(self.count, self.count + n, dtype=np.int32)
        self.entities[rows] = entities
        self.row_of[slots] = rows
        self._fresh(rows)
        self.count += n
        self.version = next(_NUMBERS)
        return rows

    def remove(self, slot: int) -> bool:
        """Drop the component of the entity in `slot`; the last row fills the hole."""
        row = self.row(slot)
        if row < 0:
            return False
        last = self.count - 1
        if row != last:
            moved = int(self.entities[last])
            self.entities[row] = moved
            for col in self.columns.values():
                col[row] = col[last]
            self.row_of[moved & INDEX_MASK] = row
        self.entities[last] = -1
        self.row_of[slot] = -1
        self.count = last
        self.version = next(_NUMBERS)
        return True

    def _fresh(self, rows: int | np.ndarray) -> None:
        """New rows: each field's default (Field.default), else 0."""
        for f in self.component.fields:
            self.columns[f.name][rows] = 0 if f.default is None else f.default

    def _assign(self, row: int, values: dict[str, Any]) -> None:
        for name, value in values.items():
            if name not in self.columns:
                raise SchemaError(
                    f"{self.component.__name__} has no field {name!r}; it has {list(self.columns)}"
                )
            self.columns[name][row] = value

    def _ensure_slot(self, slot: int) -> None:
        n = self.row_of.shape[0]
        if slot >= n:
            grown = np.full(max(2 * n, slot + 1), -1, np.int32)
            grown[:n] = self.row_of
            self.row_of = grown

    def _grow_rows(self) -> None:
        n = self.capacity
        entities, columns = self.entities, self.columns
        self._use_arena(2 * n, None)
        self.entities[:n] = entities
        self.entities[n:] = -1
        for name, col in columns.items():
            self.columns[name][:n] = col
        self.version = next(_NUMBERS)  # views handed out before the growth point at old buffers

    def row_view(self, row: int) -> RowView:
        return RowView(self, row)

    # -- state for hashing and snapshots -------------------------------------------
    def state_arrays(self) -> dict[str, np.ndarray]:
        return self._named(self.entities, self.columns, self.count)

    def save(self) -> StoreState:
        if self._saved_row_of[0] != self._version:   # row_of changes only with the version: one copy serves
            self._saved_row_of = (self._version, self.row_of.copy())
        return StoreState(self._capacity, self.count, self.arena.copy(), self._saved_row_of[1], self._version,
                          self._arena_id)   # (positional: a rollback session saves every store every tick)

    def restore(self, state: StoreState) -> None:
        """Back to a state `save` gave. Into the same arena it keeps the saved version (the
        structure is the saved one, so queries cached then are valid again); into another,
        a new one."""
        if state.arena_id == self._arena_id:
            np.copyto(self.arena, state.arena)
            if self.version != state.version:
                self.row_of = state.row_of.copy()
            self.version = state.version
        else:
            self._use_arena(state.capacity, state.arena.copy())
            self.row_of = state.row_of.copy()
            self.version = next(_NUMBERS)
        self.count = state.rows

    def saved_arrays(self, state: StoreState) -> dict[str, np.ndarray]:
        """What state_arrays gives, of a saved state."""
        views = arena_views(state.arena, self._layout, state.capacity)
        return self._named(views["entities"], views, state.rows)

    def _named(self, entities: np.ndarray, columns: dict[str, np.ndarray], rows: int) -> dict[str, np.ndarray]:
        """The first `rows` of the entities and of each field's column, named as a snapshot names them."""
        return {"entities": entities[:rows], **{"f." + f.name: columns[f.name][:rows] for f in self.component.fields}}

    def clear(self) -> None:
        self.row_of[:] = -1
        self.entities[:] = -1
        self.count = 0
        self.version = next(_NUMBERS)

    def load_state(self, arrays: dict[str, np.ndarray]) -> None:
        entities = arrays["entities"]
        n = entities.shape[0]
        while self.capacity < n:
            self._grow_rows()
        self.clear()
        self.count = n
        self.entities[:n] = entities
        slots = entities & INDEX_MASK
        if n:
            self._ensure_slot(int(slots.max()))
        self.row_of[slots] = np.arange(n, dtype=np.int32)
        for f in self.component.fields:
            self.columns[f.name][:n] = arrays["f." + f.name]
        self.version = next(_NUMBERS)


class RowView:
    """One component row as attributes, for the rare logic that handles one entity in Python
    (a user's sensor stream, say). Array fields read as views; scalar fields as values;
    assignment writes through to the store. Valid until the next structural change."""

    __slots__ = ("_store", "_row")

    def __init__(self, store: ComponentStore, row: int):
        object.__setattr__(self, "_store", store)
        object.__setattr__(self, "_row", row)

    def __getattr__(self, name: str) -> Any:
        col = self._store.columns.get(name)
        if col is None:
            raise SchemaError(f"{self._store.component.__name__} has no field {name!r}")
        value = col[self._row]
        return value if col.ndim > 1 else value.item()

    def __setattr__(self, name: str, value: Any) -> None:
        col = self._store.columns.get(name)
        if col is None:
            raise SchemaError(f"{self._store.component.__name__} has no field {name!r}")
        col[self._row] = value


class RowCopy:
    """One component row as plain attributes, for Python logic that reads them often (the
    online hit detector reads its state some forty times a sample): array fields are views
    (writes go to the store), scalar fields copies, stored back by `write_back`."""

    _where: tuple[ComponentStore, int]
    _views: dict[str, np.ndarray]   # the array fields' views as handed out

    def __init__(self, store: ComponentStore, row: int):
        self.__dict__["_where"] = (store, row)
        views = self.__dict__["_views"] = {}
        for name, col in store.columns.items():
            if col.ndim > 1:
                self.__dict__[name] = views[name] = col[row]
            else:
                self.__dict__[name] = col.item(row)

    def __setattr__(self, name: str, value: Any) -> None:
        if name not in self.__dict__:
            store, _ = self._where
            raise SchemaError(f"{store.component.__name__} has no field {name!r}")
        self.__dict__[name] = value

    def write_back(self) -> None:
        store, row = self._where
        for name, col in store.columns.items():
            if col.ndim == 1:
                col[row] = self.__dict__[name]
            elif self.__dict__[name] is not self._views[name]:
                col[row] = self.__dict__[name]   # an array field given a new value, not written in place

