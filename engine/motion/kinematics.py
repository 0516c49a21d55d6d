"""Forward kinematics of BVH channel data, as numba kernels.

A joint's local rotation is the product of its rotation channels in the order listed,
acting on column vectors (for "Zrotation Yrotation Xrotation": R = Rz Ry Rx, so X
acts first). Its local translation is its offset plus any position channels. Global:
R_j = R_parent R_local, p_j = p_parent + R_parent t_local. Positions come out in metres
(file units times `scale`), velocities by central differences.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.ecs.jit import kernel
from engine.linalg import axis_rotation, matmul3, matvec3
from engine.motion.bvh import Motion, Skeleton


@dataclass(frozen=True)
class ChannelMap:
    """Where each joint's channels are in a frame: columns and rotation axes, -1 = none."""

    pos_cols: np.ndarray  # (J, 3) int64: column of X/Y/Zposition
    rot_axes: np.ndarray  # (J, 3) int64: axis of the k-th rotation channel, in listed order
    rot_cols: np.ndarray  # (J, 3) int64: its column

    @classmethod
    def of(cls, skeleton: Skeleton) -> ChannelMap:
        j = len(skeleton.names)
        pos_cols = np.full((j, 3), -1, np.int64)
        rot_axes = np.full((j, 3), -1, np.int64)
        rot_cols = np.full((j, 3), -1, np.int64)
        for joint, sl in enumerate(skeleton.channel_slices()):
            k = 0
            for col, name in zip(range(sl.start, sl.stop), skeleton.channels[joint]):
                axis = "XYZ".index(name[0])
                if name.endswith("position"):
                    pos_cols[joint, axis] = col
                else:
                    rot_axes[joint, k], rot_cols[joint, k] = axis, col
                    k += 1
        return cls(pos_cols, rot_axes, rot_cols)


@kernel
def local_rotation(values_row, rot_axes_j, rot_cols_j):
    r = np.eye(3)
    for k in range(3):
        if rot_axes_j[k] >= 0:
            r = matmul3(r, axis_rotation(rot_axes_j[k], values_row[rot_cols_j[k]]))
    return r


@kernel
def forward_kinematics(values, parents, offsets, pos_cols, rot_axes, rot_cols, scale):
    """Global positions (F, J, 3) in metres and rotations (F, J, 3, 3) of every joint."""
    frames, joints = values.shape[0], parents.shape[0]
    positions = np.empty((frames, joints, 3))
    rotations = np.empty((frames, joints, 3, 3))
    for f in range(frames):
        for j in range(joints):
            t = offsets[j].copy()
            for a in range(3):
                if pos_cols[j, a] >= 0:
                    t[a] += values[f, pos_cols[j, a]]
            local = local_rotation(values[f], rot_axes[j], rot_cols[j])
            p = parents[j]
            if p < 0:
                positions[f, j] = t * scale
                rotations[f, j] = local
            else:
                positions[f, j] = positions[f, p] + matvec3(rotations[f, p], t) * scale
                rotations[f, j] = matmul3(rotations[f, p], local)
    return positions, rotations


@kernel
def keep_bone_lengths(out, source, parents, lengths):
    """out's joints placed parents first, each `lengths[j]` from its parent along the
    direction it has from its parent in `source` (joints (J', 3), J' >= len(parents))."""
    for j in range(parents.shape[0]):
        p = parents[j]
        if p < 0:
            continue
        dx, dy, dz = source[j, 0] - source[p, 0], source[j, 1] - source[p, 1], source[j, 2] - source[p, 2]
        d = np.sqrt(dx * dx + dy * dy + dz * dz)
        k = lengths[j] / d if d > 1e-12 else 0.0
        out[j, 0] = out[p, 0] + dx * k
        out[j, 1] = out[p, 1] + dy * k
        out[j, 2] = out[p, 2] + dz * k


@kernel
def point_speed(positions, fps):
    """(frames,) a point's speed along its track (frames, 3): the length of central_velocity,
    computed without its per-frame temporaries (the online detector runs it on every
    sample of a kick)."""
    n = positions.shape[0]
    speed = np.zeros(n)
    if n < 2:
        return speed
    for f in range(n):
        a, b = max(f - 1, 0), min(f + 1, n - 1)
        k = fps if b - a == 1 else 0.5 * fps
        dx = (positions[b, 0] - positions[a, 0]) * k
        dy = (positions[b, 1] - positions[a, 1]) * k
        dz = (positions[b, 2] - positions[a, 2]) * k
        speed[f] = np.sqrt(dx * dx + dy * dy + dz * dz)
    return speed


@kernel
def central_velocity(positions, fps):
    """d/dt by central differences (one-sided at the ends), per frame, any trailing shape."""
    v = np.empty_like(positions)
    n = positions.shape[0]
    if n == 1:
        v[:] = 0.0
        return v
    v[0] = (positions[1] - positions[0]) * fps
    v[n - 1] = (positions[n - 1] - positions[n - 2]) * fps
    for f in range(1, n - 1):
        v[f] = (positions[f + 1] - positions[f - 1]) * (0.5 * fps)
    return v


@kernel
def euler_from_matrix(r, axes):
    """Angles in degrees (a, b, c) with r = Ra(a) Rb(b) Rc(c) for distinct axes a, b, c."""
    a, b, c = axes[0], axes[1], axes[2]
    even = (b - a) % 3 == 1  # (a, b, c) is a cyclic shift of (0, 1, 2)
    sign = 1.0 if even else -1.0
    middle = np.arcsin(min(1.0, max(-1.0, sign * r[a, c])))
    first = np.arctan2(-sign * r[b, c], r[c, c])
    last = np.arctan2(-sign * r[a, b], r[a, a])
    return np.rad2deg(np.array([first, middle, last]))


def motion_positions(motion: Motion, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """(positions, rotations) of a Motion: the kernel fed from its skeleton."""
    sk = motion.skeleton
    cmap = ChannelMap.of(sk)
    return forward_kinematics(np.ascontiguousarray(motion.values), sk.parents.astype(np.int64), sk.offsets,
                              cmap.pos_cols, cmap.rot_axes, cmap.rot_cols, float(scale))
