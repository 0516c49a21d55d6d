"""Balls and the events of their flight. A ball also has a Position and a Velocity."""

import numpy as np

from engine.ecs import Component, Event, Field


class Ball(Component):
    in_flight = Field(np.bool_)  # False while a player holds it (or before the first launch), or it lies dead
    dead = Field(np.bool_)       # a winner past its receiver: where it first lands it lies, until the next serve


class BallBounced(Event):
    ball = Field(np.int64)
    tick = Field(np.int64)
    position = Field(np.float64, (3,))


class PassLaunched(Event):
    pending_pass = Field(np.int64)
    ball = Field(np.int64)
    tick = Field(np.int64)


class BallArrived(Event):
    pending_pass = Field(np.int64)
    ball = Field(np.int64)
    tick = Field(np.int64)        # the world tick at which the ball is at the target
    error = Field(np.float64)     # metres between the ball's centre and the planned target
    contact_error = Field(np.float64)  # |ball centre - receiver's hit bone| - radius (m); NaN without a receiver
    frame_error = Field(np.int64)      # frames the receiver's pose is off its planned contact frame (0 without)
