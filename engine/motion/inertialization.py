"""Inertialization (after Holden's Motion-Matching, spring.h): at a transition the
difference between the old and the new pose becomes an offset added to the new pose,
and the offset decays to zero by an exact critically damped spring.

    y = 2 ln 2 / half-life          (half the damping 4 ln 2 / half-life)
    j = v + y x
    x(t + dt) = e^{-y dt} (x + j dt)
    v(t + dt) = e^{-y dt} (v - y j dt)

So the pose never jumps, and the offset has half gone after about one half-life. Two
steps, as in spring.h: `inertialize_transition` when the played motion jumps (the offset
becomes source minus destination), `inertialize_update` every tick (the offset decays).
"""

from __future__ import annotations

import numpy as np

from engine.ecs.jit import kernel

LN2 = np.log(2.0)


@kernel
def inertialize_transition(offset, velocity, src_pos, src_vel, dst_pos, dst_vel):
    """At a jump: the offsets that carry the source motion on from the destination's,
    offset = src_pos - dst_pos and velocity = src_vel - dst_vel (joints (J, 3))."""
    for j in range(offset.shape[0]):
        for a in range(3):
            offset[j, a] = src_pos[j, a] - dst_pos[j, a]
            velocity[j, a] = src_vel[j, a] - dst_vel[j, a]


@kernel
def inertialize_update(offset, velocity, half_life, dt):
    """Decay position offsets and their velocities in place (any shape, same for both)."""
    y = 2.0 * LN2 / half_life
    e = np.exp(-y * dt)
    flat_x = offset.reshape(-1)
    flat_v = velocity.reshape(-1)
    for i in range(flat_x.shape[0]):
        j = flat_v[i] + y * flat_x[i]
        flat_x[i] = e * (flat_x[i] + j * dt)
        flat_v[i] = e * (flat_v[i] - y * j * dt)
