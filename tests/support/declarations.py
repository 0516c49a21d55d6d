"""Declarations used only by the engine tests."""

import numpy as np

from engine.ecs import Component, Event, Field, Input


class Slot(Component):
    value = Field(np.int64)


class Pair(Component):
    a = Field(np.float64, (2,))
    flag = Field(np.bool_)


class Marker(Component):
    """A tag: no fields."""


class Ping(Event):
    source = Field(np.int64)


class Tagged(Event):
    """An event without fields."""


class Key(Input):
    code = Field(np.int32, (2,))


class Joints(Input):
    value = Field(np.float64, (3, 3))
