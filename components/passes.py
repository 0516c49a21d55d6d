"""A pass planned and not yet finished: an entity of its own, so it can be queried,
snapshotted and cancelled like anything else."""

import numpy as np

from engine.ecs import Component, Field


class PendingPass(Component):
    passer = Field(np.int64)          # entity ids (the engine detects stale ones)
    receiver = Field(np.int64)
    ball = Field(np.int64)
    launch_tick = Field(np.int64)     # the ball leaves p0 with v0 at time launch_tick * dt
    arrival_tick = Field(np.int64)    # and is at target at time arrival_tick * dt
    p0 = Field(np.float64, (3,))
    v0 = Field(np.float64, (3,))
    target = Field(np.float64, (3,))
    bounces = Field(np.int64)
    receiver_joint = Field(np.int64)  # the receiver's hit bone (-1: no receiver), for the contact error
    receiver_frame = Field(np.int64)  # the database frame the receiver shows when the ball arrives
    last = Field(np.bool_)            # no pass follows it (none could be planned): its ball is dead once it has arrived
