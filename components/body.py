"""Rigid-point state shared by anything that moves through the world."""

import numpy as np

from engine.ecs import Component, Field


class Position(Component):
    value = Field(np.float64, (3,))  # metres, Y up


class Velocity(Component):
    value = Field(np.float64, (3,))  # metres per second
