"""Data declarations: components, events and input records are small schemas of typed fields.

A declaration is a class whose attributes are `Field`s, in the order written::

    class Position(Component):
        value = Field(np.float64, (3,))   # metres, Y up

The engine stores every field as one numpy column (struct of arrays). Declaring a
new component, event or input is all it takes to use it; the engine is never edited.
A field is also the handle systems use for its column: `ctx.column(Position.value)`.
"""

from __future__ import annotations

from typing import Any, overload

import numpy as np
import numpy.typing as npt

_ALLOWED_KINDS = "biuf"  # bool, signed, unsigned, float: numba-friendly scalars only
ANY = -1  # a Table field's dimension that its data sets (a clip's joint count, say)


class Field:
    """One column of a component or event: a numpy dtype and a per-row shape."""

    __slots__ = ("dtype", "shape", "name", "owner", "default")

    def __init__(self, dtype: npt.DTypeLike, shape: tuple[int, ...] = (), default: float | None = None):
        self.dtype = np.dtype(dtype)
        # when no value is given: a new component row's (else 0), an input field's in recordings made before it was declared
        self.default = default
        if self.dtype.kind not in _ALLOWED_KINDS:
            raise TypeError(f"field dtype {self.dtype} is not a bool, integer or float type")
        self.shape = tuple(int(s) for s in shape)
        if any(s <= 0 and s != ANY for s in self.shape):
            raise ValueError(f"field shape {self.shape} must be positive (or ANY, in a Table)")
        self.name = ""
        self.owner: type[_Schema] | None = None  # the declaration it belongs to

    def __set_name__(self, owner: type[_Schema], name: str) -> None:
        self.name = name
        self.owner = owner

    @overload
    def __get__(self, instance: None, owner: type) -> Field: ...
    @overload
    def __get__(self, instance: object, owner: type) -> np.ndarray: ...

    def __get__(self, instance: object, owner: type) -> Field | np.ndarray:
        """On the declaration, the field (a handle); on a Table, its column (set per instance)."""
        if instance is None:
            return self
        raise AttributeError(f"{owner.__name__}.{self.name} has no column on this instance")

    def describe(self) -> list[object]:
        return [self.name, self.dtype.str, list(self.shape)]

    def __repr__(self) -> str:
        where = f"{self.owner.__name__}.{self.name}" if self.owner is not None else "Field"
        return f"{where}({self.dtype}, {self.shape})"


class _Schema:
    """Shared machinery of Component and Event: collects the Field attributes."""

    fields: tuple[Field, ...] = ()
    kind: str = ""
    _registry: dict[str, type[_Schema]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        own = [v for v in vars(cls).values() if isinstance(v, Field)]
        cls.fields = tuple(getattr(cls, "fields", ())) + tuple(own)
        if cls.__module__ == __name__:
            return  # Component, Event, Input and Table themselves
        if cls.kind != "table" and any(ANY in f.shape for f in own):
            raise TypeError(f"{cls.__name__}: only a Table's fields may have ANY dimensions")
        registry = _Schema._registry
        key = cls.schema_key()
        if key in registry and registry[key] is not cls:
            raise TypeError(f"{key} is declared twice ({registry[key].__module__} and {cls.__module__})")
        registry[key] = cls

    @classmethod
    def schema_key(cls) -> str:
        return f"{cls.kind}:{cls.__name__}"

    @classmethod
    def describe(cls) -> list[list[object]]:
        return [f.describe() for f in cls.fields]

    @classmethod
    def field(cls, name: str) -> Field:
        for f in cls.fields:
            if f.name == name:
                return f
        raise KeyError(f"{cls.__name__} has no field {name!r}; it has {[f.name for f in cls.fields]}")


class Component(_Schema):
    """Base of component declarations: per-entity data stored in columns."""

    kind = "component"


class Event(_Schema):
    """Base of event declarations: typed records that systems emit and read."""

    kind = "event"


class Input(_Schema):
    """Base of input-channel declarations: one record of outside input (a sensor sample, a
    typed key), queued with the tick it takes effect on (engine.ecs.inputs)."""

    kind = "input"

    @classmethod
    def record_dtype(cls) -> np.dtype:
        """The packed numpy record of one input: the fields in order, no padding."""
        return np.dtype([(f.name, f.dtype, f.shape) for f in cls.fields])


def declared(key: str) -> type[_Schema]:
    """The component or event class registered under `kind:Name` (for restoring snapshots)."""
    try:
        return _Schema._registry[key]
    except KeyError:
        raise KeyError(f"no declaration named {key!r} is imported") from None


class Table(_Schema):
    """Base of constant tables (the motion database's clips, hits, links): one numpy column
    per field, one row per record, read as attributes (`db.hits.S_B_first`). Built once,
    from arrays checked against the declaration; not simulation state."""

    kind = "table"

    def __init__(self, **columns: np.ndarray) -> None:
        names = [f.name for f in self.fields]
        if sorted(columns) != sorted(names):
            raise ValueError(f"{type(self).__name__} takes {names}, got {sorted(columns)}")
        rows = None
        for f in self.fields:
            col = np.asarray(columns[f.name])
            if col.dtype != f.dtype or col.ndim != 1 + len(f.shape) or any(
                    want not in (ANY, got) for want, got in zip(f.shape, col.shape[1:])):
                raise ValueError(f"{type(self).__name__}.{f.name}: expected {f.dtype} rows of {f.shape}, "
                                 f"got {col.dtype} {col.shape}")
            if rows is not None and col.shape[0] != rows:
                raise ValueError(f"{type(self).__name__}.{f.name}: {col.shape[0]} rows, the others have {rows}")
            rows = col.shape[0]
            setattr(self, f.name, col)
        self.rows = rows or 0

    def __len__(self) -> int:
        return self.rows
