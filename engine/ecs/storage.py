"""Column storage for one component: dense rows, preallocated, swap-remove.

This is a sparse set (EnTT style): `entities[row]` is the id stored in a dense row and
`row_of[slot]` maps an entity's slot back to its row (-1 when absent). Every field is
one numpy array whose first axis is the row. Rows stay dense: removing a row moves the
last row into the hole, so a column's first `count` rows are always the live data.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from engine.ecs.entity import INDEX_MASK
from engine.ecs.errors import SchemaError
from engine.ecs.schema import Component


class ComponentStore:
    def __init__(self, component: type[Component], capacity: int = 16):
        self.component = component
        self.count = 0
        self.entities = np.full(capacity, -1, np.int64)
        self.row_of = np.full(capacity, -1, np.int32)
        self.columns = {f.name: np.zeros((capacity,) + f.shape, f.dtype) for f in component.fields}
        self.version = 0  # bumped on every structural change; queries cache against it

    @property
    def capacity(self) -> int:
        return self.entities.shape[0]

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
            for col in self.columns.values():
                col[row] = 0
            self.version += 1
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
        for col in self.columns.values():
            col[rows] = 0
        self.count += n
        self.version += 1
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
        self.version += 1
        return True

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
        entities = np.full(2 * n, -1, np.int64)
        entities[:n] = self.entities
        self.entities = entities
        for name, col in self.columns.items():
            grown = np.zeros((2 * n,) + col.shape[1:], col.dtype)
            grown[:n] = col
            self.columns[name] = grown
        self.version += 1  # views handed out before the growth point at old buffers

    def row_view(self, row: int) -> RowView:
        return RowView(self, row)

    # -- state for hashing and snapshots -------------------------------------------
    def state_arrays(self) -> dict[str, np.ndarray]:
        out = {"entities": self.entities[: self.count]}
        for f in self.component.fields:
            out["f." + f.name] = self.columns[f.name][: self.count]
        return out

    def clear(self) -> None:
        self.row_of[:] = -1
        self.entities[:] = -1
        self.count = 0
        self.version += 1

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
        self.version += 1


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
