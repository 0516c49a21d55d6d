"""Demo world: gravity on movers and an elastic-ish floor at y = 0."""

import numba

from components.body import Position, Velocity
from components.demo import Mover
from engine import system


@numba.njit(cache=True)
def gravity_kernel(pos_rows, vel_rows, pos, vel, gravity, restitution, dt):
    for i in range(pos_rows.shape[0]):
        p, v = pos_rows[i], vel_rows[i]
        vel[v, 1] -= gravity * dt
        if pos[p, 1] < 0.0 and vel[v, 1] < 0.0:
            pos[p, 1] = -pos[p, 1]
            vel[v, 1] = -restitution * vel[v, 1]


@system(reads=(Mover,), writes=(Position, Velocity))
def demo_gravity(ctx):
    demo = ctx.resource("demo")
    q = ctx.query(Mover, Position, Velocity)
    gravity_kernel(q.rows[Position], q.rows[Velocity], ctx.column(Position, "value"),
                   ctx.column(Velocity, "value"), demo.gravity, demo.restitution, ctx.dt)
