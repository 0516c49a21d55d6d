"""Explicit position update, p += v dt, for everything that has a Position and a Velocity."""


from components.body import Position, Velocity
from engine.ecs import system
from engine.ecs.jit import kernel


@kernel
def integrate_kernel(pos_rows, vel_rows, pos, vel, dt, aligned):
    for i in range(pos_rows.shape[0]):
        p, v = (i, i) if aligned else (pos_rows[i], vel_rows[i])
        pos[p, 0] += vel[v, 0] * dt
        pos[p, 1] += vel[v, 1] * dt
        pos[p, 2] += vel[v, 2] * dt


@system(reads=(Velocity,), writes=(Position,))
def integrate(ctx):
    q = ctx.query(Position, Velocity)
    integrate_kernel(q.rows[Position], q.rows[Velocity],
                     ctx.column(Position.value), ctx.column(Velocity.value), ctx.dt, q.aligned)
