"""Rules phase: a pending pass whose ball has reached its arrival time is consumed.

After tick t's ball phase the world is at time (t + 1) dt, so a pass with arrival tick A
arrives in tick A - 1: BallArrived reports the miss distance and the pass is despawned
through the command buffer.
"""

import numba
import numpy as np

from components.ball import BallArrived
from components.body import Position
from components.passes import PendingPass
from engine import system


@numba.njit(cache=True)
def arrived_kernel(arrival_tick, tick):
    return np.flatnonzero(arrival_tick == tick + 1)


@system(reads=(PendingPass, Position), emits=(BallArrived,), commands=True)
def pass_arrival(ctx):
    q = ctx.query(PendingPass)
    rows = q.rows[PendingPass]
    done = arrived_kernel(ctx.column(PendingPass, "arrival_tick")[rows], ctx.tick)
    if not done.shape[0]:
        return
    balls = ctx.column(PendingPass, "ball")[rows[done]]
    ball_rows = ctx.rows_of(Position, balls)
    error = np.linalg.norm(ctx.column(Position, "value")[ball_rows] - ctx.column(PendingPass, "target")[rows[done]],
                           axis=1)
    cols, count = ctx.events(BallArrived).reserve(done.shape[0])
    n = int(count[0])
    m = done.shape[0]
    cols["pending_pass"][n:n + m] = q.entities[done]
    cols["ball"][n:n + m] = balls
    cols["tick"][n:n + m] = ctx.tick + 1
    cols["error"][n:n + m] = error
    count[0] = n + m
    ctx.commands.despawn(q.entities[done])
