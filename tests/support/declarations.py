"""Declarations used only by the engine tests."""

import numpy as np

from engine.ecs import Component, Event, Field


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
