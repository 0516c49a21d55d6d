"""Demo world: spawn a mover every few ticks with a random launch; despawn expired ones."""

import numba
import numpy as np

from components.body import Position, Velocity
from components.demo import Mover, MoverExpired
from engine import system


@numba.njit(cache=True)
def expired_kernel(born, lifetime, tick):
    out = np.zeros(born.shape[0], np.bool_)
    for i in range(born.shape[0]):
        out[i] = tick - born[i] >= lifetime[i]
    return out


@system(reads=(Mover,), emits=(MoverExpired,), commands=True, rng=True)
def demo_lifecycle(ctx):
    demo = ctx.resource("demo")
    q = ctx.query(Mover)
    rows = q.rows[Mover]
    born = ctx.column(Mover, "born_tick")[rows]
    gone = q.entities[expired_kernel(born, ctx.column(Mover, "lifetime_ticks")[rows], ctx.tick)]
    if gone.shape[0]:
        ctx.commands.despawn(gone)
        ctx.events(MoverExpired).emit_many(entity=gone, tick=ctx.tick)
    if ctx.tick % demo.spawn_every_ticks == 0:
        direction = ctx.rng.normal(size=3)
        direction[1] = abs(direction[1]) + 0.5
        velocity = demo.launch_speed * direction / np.linalg.norm(direction)
        ctx.commands.spawn({
            Mover: {"born_tick": ctx.tick, "lifetime_ticks": demo.lifetime_ticks},
            Position: {"value": (0.0, 1.0, 0.0)},
            Velocity: {"value": velocity},
        })
