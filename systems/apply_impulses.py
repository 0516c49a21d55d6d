"""Input phase: every 'impulse' record (dvx, dvy, dvz) this tick is added to every mover."""

import numba
import numpy as np

from components.body import Velocity
from components.demo import Mover
from engine import system


@numba.njit(cache=True)
def impulse_kernel(vel_rows, vel, impulses):
    for k in range(impulses.shape[0]):
        for i in range(vel_rows.shape[0]):
            for a in range(3):
                vel[vel_rows[i], a] += impulses[k, a]


@system(reads=(Mover,), writes=(Velocity,), inputs=("impulse",))
def apply_impulses(ctx):
    impulses = ctx.inputs("impulse")
    if impulses.shape[0]:
        q = ctx.query(Mover, Velocity)
        impulse_kernel(q.rows[Velocity], ctx.column(Velocity, "value"), np.ascontiguousarray(impulses))
