"""The Foundation's demo world: movers that are spawned, kicked by input and expire."""

import numpy as np

from engine import Component, Event, Field


class Mover(Component):
    born_tick = Field(np.int64)
    lifetime_ticks = Field(np.int64)


class MoverExpired(Event):
    entity = Field(np.int64)
    tick = Field(np.int64)
