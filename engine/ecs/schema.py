"""Data declarations: components and events are small schemas of typed fields.

A declaration is a class whose attributes are `Field`s, in the order written::

    class Position(Component):
        value = Field(np.float64, (3,))   # metres, Y up

The engine stores every field as one numpy column (struct of arrays). Declaring a
new component or event is all it takes to use it; the engine is never edited.
"""

from __future__ import annotations

import numpy as np

_ALLOWED_KINDS = "biuf"  # bool, signed, unsigned, float: numba-friendly scalars only


class Field:
    """One column of a component or event: a numpy dtype and a per-row shape."""

    __slots__ = ("dtype", "shape", "name")

    def __init__(self, dtype, shape: tuple[int, ...] = ()):
        self.dtype = np.dtype(dtype)
        if self.dtype.kind not in _ALLOWED_KINDS:
            raise TypeError(f"field dtype {self.dtype} is not a bool, integer or float type")
        self.shape = tuple(int(s) for s in shape)
        if any(s <= 0 for s in self.shape):
            raise ValueError(f"field shape {self.shape} must be positive")
        self.name = ""

    def __set_name__(self, owner, name):
        self.name = name

    def describe(self) -> list:
        return [self.name, self.dtype.str, list(self.shape)]

    def __repr__(self):
        return f"Field({self.dtype}, {self.shape})"


class _Schema:
    """Shared machinery of Component and Event: collects the Field attributes."""

    fields: tuple[Field, ...] = ()
    _registry: dict[str, type] = {}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        own = [v for v in vars(cls).values() if isinstance(v, Field)]
        cls.fields = tuple(getattr(cls, "fields", ())) + tuple(own)
        if cls.__module__ == __name__:
            return  # Component and Event themselves
        registry = _Schema._registry
        key = cls.schema_key()
        if key in registry and registry[key] is not cls:
            raise TypeError(f"{key} is declared twice ({registry[key].__module__} and {cls.__module__})")
        registry[key] = cls

    @classmethod
    def schema_key(cls) -> str:
        return f"{cls.kind}:{cls.__name__}"

    @classmethod
    def describe(cls) -> list:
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


def declared(key: str) -> type:
    """The component or event class registered under `kind:Name` (for restoring snapshots)."""
    try:
        return _Schema._registry[key]
    except KeyError:
        raise KeyError(f"no declaration named {key!r} is imported") from None
