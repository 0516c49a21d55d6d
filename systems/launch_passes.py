"""Plan phase: a pending pass whose launch tick has come puts its ball on p0 with v0."""

import numba
import numpy as np

from components.ball import Ball, PassLaunched
from components.body import Position, Velocity
from components.passes import PendingPass
from engine import system


@numba.njit(cache=True)
def due_kernel(launch_tick, tick):
    return np.flatnonzero(launch_tick == tick)


@system(reads=(PendingPass,), writes=(Ball, Position, Velocity), emits=(PassLaunched,))
def launch_passes(ctx):
    q = ctx.query(PendingPass)
    rows = q.rows[PendingPass]
    due = due_kernel(ctx.column(PendingPass, "launch_tick")[rows], ctx.tick)
    if not due.shape[0]:
        return
    balls = ctx.column(PendingPass, "ball")[rows[due]]
    ball_rows, pos_rows, vel_rows = (ctx.rows_of(c, balls) for c in (Ball, Position, Velocity))
    ctx.column(Position, "value")[pos_rows] = ctx.column(PendingPass, "p0")[rows[due]]
    ctx.column(Velocity, "value")[vel_rows] = ctx.column(PendingPass, "v0")[rows[due]]
    ctx.column(Ball, "in_flight")[ball_rows] = True
    cols, count = ctx.events(PassLaunched).reserve(due.shape[0])
    n = int(count[0])
    cols["pending_pass"][n:n + due.shape[0]] = q.entities[due]
    cols["ball"][n:n + due.shape[0]] = balls
    cols["tick"][n:n + due.shape[0]] = ctx.tick
    count[0] = n + due.shape[0]
