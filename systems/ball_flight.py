"""Ball phase: every ball in flight moves one tick along its exact drag-and-bounce flight.

The step is closed form (engine.ballistics.free_step, the step sample_path and so the
planner integrate with); a tick with a contact inside is flown event by event, so bounces
land exactly where and when the planner computed them. A dead ball (a winner past its
receiver) lies where it first lands: the sand holds it until the next serve, instead of
it bouncing on among the players.
"""

from functools import partial

import numpy as np

from components.ball import Ball, BallBounced
from components.body import Position, Velocity
from engine.ball.ballistics import BallPhysics, fly, free_step, phi
from engine.ecs import system
from engine.ecs.jit import kernel


@kernel
def ball_flight_kernel(ball_rows, pos_rows, vel_rows, in_flight, dead, pos, vel, phys, dt, aligned, hit_match,
                       hit_count):
    """Advance the in-flight balls. Returns m: matches hit_match[:m] bounced hit_count[:m] times.

    The loop is written twice: when the three stores are aligned (row i of each is the same
    ball) it indexes them directly, a fifth faster than through the row arrays (measured at
    1e5 balls; a shared helper taking the rows costs more than it saves)."""
    decay, ph = np.exp(-phys.drag * dt), phi(phys.drag, dt)
    landing = np.empty((1, 4))   # fly's log of the first ground contact: (time, x, y, z)
    m = 0
    if aligned:
        for i in range(ball_rows.shape[0]):
            if not in_flight[i]:
                continue
            x, y, z, vx, vy, vz, clear = free_step(pos[i, 0], pos[i, 1], pos[i, 2], vel[i, 0], vel[i, 1], vel[i, 2],
                                                   phys, dt, decay, ph)
            if clear:
                pos[i, 0], pos[i, 1], pos[i, 2], vel[i, 0], vel[i, 1], vel[i, 2] = x, y, z, vx, vy, vz
                continue
            bounces, _ = fly(pos[i], vel[i], phys, dt, 16, landing)  # a contact inside this tick
            if bounces and dead[i]:
                bounces = lie_down(pos[i], vel[i], landing, in_flight, i)
            if bounces:
                hit_match[m], hit_count[m] = i, bounces
                m += 1
        return m
    for i in range(ball_rows.shape[0]):
        b, p, v = ball_rows[i], pos_rows[i], vel_rows[i]
        if not in_flight[b]:
            continue
        x, y, z, vx, vy, vz, clear = free_step(pos[p, 0], pos[p, 1], pos[p, 2], vel[v, 0], vel[v, 1], vel[v, 2],
                                               phys, dt, decay, ph)
        if clear:
            pos[p, 0], pos[p, 1], pos[p, 2], vel[v, 0], vel[v, 1], vel[v, 2] = x, y, z, vx, vy, vz
            continue
        bounces, _ = fly(pos[p], vel[v], phys, dt, 16, landing)
        if bounces and dead[b]:
            bounces = lie_down(pos[p], vel[v], landing, in_flight, b)
        if bounces:
            hit_match[m], hit_count[m] = i, bounces
            m += 1
    return m


@kernel
def lie_down(p, v, landing, in_flight, b):
    """A dead ball put back where it first landed this tick, at rest, out of flight: 1 bounce."""
    p[0], p[1], p[2] = landing[0, 1], landing[0, 2], landing[0, 3]
    v[:] = 0.0
    in_flight[b] = False
    return 1


@system(writes=(Ball, Position, Velocity), emits=(BallBounced,), resources=(BallPhysics,))
def ball_flight(ctx):
    q = ctx.query(Ball, Position, Velocity)
    hit_match, hit_count = ctx.cached("bounces", lambda: (np.empty(len(q), np.int64), np.empty(len(q), np.int64)))
    run = ctx.cached("kernel", lambda: partial(   # every argument, bound until a structural change
        ball_flight_kernel, q.rows[Ball], q.rows[Position], q.rows[Velocity], ctx.column(Ball.in_flight),
        ctx.column(Ball.dead), ctx.column(Position.value), ctx.column(Velocity.value), ctx.resource(BallPhysics),
        ctx.dt, q.aligned, hit_match, hit_count))
    m = run()
    if m:
        pos = ctx.column(Position.value)
        which = np.repeat(hit_match[:m], hit_count[:m])  # one event per bounce
        ctx.events(BallBounced).emit_many(ball=q.entities[which], tick=ctx.tick,
                                          position=pos[q.rows[Position][which]])
