"""Inertialization (after Holden's Motion-Matching, spring.h): at a transition the
difference between the old and the new pose becomes an offset added to the new pose,
and the offset decays to zero by an exact critically damped spring.

    y = 2 ln 2 / half-life          (half the damping 4 ln 2 / half-life)
    j = v + y x
    x(t + dt) = e^{-y dt} (x + j dt)
    v(t + dt) = e^{-y dt} (v - y j dt)

So the pose never jumps, and the offset has half gone after about one half-life.
"""

from __future__ import annotations

import numba
import numpy as np

LN2 = np.log(2.0)


@numba.njit(cache=True)
def decay_offsets(offset, velocity, half_life, dt):
    """Decay position offsets and their velocities in place (any shape, same for both)."""
    y = 2.0 * LN2 / half_life
    e = np.exp(-y * dt)
    flat_x = offset.reshape(-1)
    flat_v = velocity.reshape(-1)
    for i in range(flat_x.shape[0]):
        j = flat_v[i] + y * flat_x[i]
        flat_x[i] = e * (flat_x[i] + j * dt)
        flat_v[i] = e * (flat_v[i] - y * j * dt)
