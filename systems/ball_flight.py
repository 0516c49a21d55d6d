"""Ball phase: every ball in flight moves one tick along its exact drag-and-bounce flight.

The step is closed form (engine.ballistics.step_once, the same step the planner
integrates with); a tick with a contact inside is flown event by event, so bounces land
exactly where and when the planner computed them.
"""

import numba
import numpy as np

from components.ball import Ball, BallBounced
from components.body import Position, Velocity
from engine import system
from engine.ballistics import phi, step_once


@numba.njit(cache=True)
def ball_flight_kernel(ball_rows, pos_rows, vel_rows, in_flight, pos, vel, phys, dt, bounced):
    """Advance the in-flight balls; bounced[i] = ground bounces of match i in this tick."""
    decay, ph = np.exp(-phys.drag * dt), phi(phys.drag, dt)
    for i in range(ball_rows.shape[0]):
        bounced[i] = step_once(pos[pos_rows[i]], vel[vel_rows[i]], phys, dt, decay, ph) if in_flight[ball_rows[i]] else 0


@system(reads=(Ball,), writes=(Position, Velocity), emits=(BallBounced,))
def ball_flight(ctx):
    phys = ctx.resource("ball_physics")
    q = ctx.query(Ball, Position, Velocity)
    bounced = np.zeros(len(q), np.int64)
    pos = ctx.column(Position, "value")
    ball_flight_kernel(q.rows[Ball], q.rows[Position], q.rows[Velocity], ctx.column(Ball, "in_flight"),
                       pos, ctx.column(Velocity, "value"), phys, ctx.dt, bounced)
    which = np.repeat(np.arange(len(q)), bounced)  # one event per bounce
    if which.shape[0]:
        cols, count = ctx.events(BallBounced).reserve(which.shape[0])
        n, m = int(count[0]), which.shape[0]
        cols["ball"][n:n + m] = q.entities[which]
        cols["tick"][n:n + m] = ctx.tick
        cols["position"][n:n + m] = pos[q.rows[Position][which]]
        count[0] = n + m
