"""Rules phase: a pending pass whose ball has reached its arrival time is consumed.

After tick t's ball phase the world is at time (t + 1) dt, so a pass with arrival tick A
arrives in tick A - 1: BallArrived reports the miss distance and the pass is despawned
through the command buffer.
"""

import numpy as np

from components.ball import BallArrived
from components.body import Position
from components.passes import PendingPass
from engine import system


@system(reads=(PendingPass, Position), emits=(BallArrived,), commands=True)
def pass_arrival(ctx):
    q = ctx.query(PendingPass)
    rows = q.rows[PendingPass]
    done = np.flatnonzero(ctx.column(PendingPass, "arrival_tick")[rows] == ctx.tick + 1)
    if not done.shape[0]:
        return
    balls = ctx.column(PendingPass, "ball")[rows[done]]
    ball_rows = ctx.rows_of(Position, balls)
    error = np.linalg.norm(ctx.column(Position, "value")[ball_rows] - ctx.column(PendingPass, "target")[rows[done]],
                           axis=1)
    ctx.events(BallArrived).emit_many(pending_pass=q.entities[done], ball=balls, tick=ctx.tick + 1, error=error)
    ctx.commands.despawn(q.entities[done])
