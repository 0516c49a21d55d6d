"""Joint rotations from joint positions: the channels of a BVH whose forward kinematics
gives back drawn poses (the runtime blends positions; an animator's tools want rotations).

Per frame and joint, in parents-first order, the global rotation is fitted to the joint's
children: with one child it is the parent's rotation followed by the least rotation that
turns the child's rest offset onto the drawn bone (no twist is invented); with several it
is the rotation that best maps all their offsets (Kabsch, 1976). The local rotation is
then written as Euler angles in the joint's own channel order; the root's position
channels carry its drawn position.
"""

from __future__ import annotations

import numpy as np

from engine.linalg import rotations_between
from engine.motion.bvh import Motion, Skeleton
from engine.motion.kinematics import ChannelMap, euler_from_matrix


def _kabsch(offsets: np.ndarray, bones: np.ndarray) -> np.ndarray:
    """(F, 3, 3) rotations R minimising sum |R o_c - d_c|^2; offsets (C, 3), bones (F, C, 3)."""
    h = np.einsum("ci,fcj->fij", offsets, bones)
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(np.einsum("fji,fkj->fik", vt, u)))
    fix = np.ones((h.shape[0], 3))
    fix[:, 2] = d
    return np.einsum("fji,fj,fkj->fik", vt, fix, u)


def fit_motion(positions: np.ndarray, skeleton: Skeleton, metres_per_unit: float, frame_time: float) -> Motion:
    """A Motion of `skeleton` whose joints come where `positions` (F, J, 3, metres) put them."""
    frames, joints = positions.shape[0], len(skeleton.names)
    offsets = skeleton.offsets * metres_per_unit
    children = [[c for c in range(joints) if skeleton.parents[c] == j and np.linalg.norm(offsets[c]) > 1e-9]
                for j in range(joints)]
    cmap = ChannelMap.of(skeleton)
    values = np.zeros((frames, skeleton.channel_count))
    glob = np.empty((frames, joints, 3, 3))
    for j in range(joints):
        parent = int(skeleton.parents[j])
        parent_rot = glob[:, parent] if parent >= 0 else np.broadcast_to(np.eye(3), (frames, 3, 3))
        kids = children[j]
        if skeleton.is_end[j] or not kids:
            glob[:, j] = parent_rot
        elif len(kids) == 1:
            c = kids[0]
            rest = np.einsum("fij,j->fi", parent_rot, offsets[c])
            glob[:, j] = rotations_between(rest, positions[:, c] - positions[:, j]) @ parent_rot
        else:
            glob[:, j] = _kabsch(offsets[kids], positions[:, kids] - positions[:, j][:, None])
        if skeleton.is_end[j]:
            continue
        local = np.einsum("fji,fjk->fik", parent_rot, glob[:, j])
        axes = cmap.rot_axes[j]
        if (axes >= 0).all():
            for f in range(frames):
                values[f, cmap.rot_cols[j]] = euler_from_matrix(np.ascontiguousarray(local[f]), axes)
        for axis in range(3):
            if cmap.pos_cols[j, axis] >= 0:   # the root: its drawn position, in file units
                values[:, cmap.pos_cols[j, axis]] = positions[:, j, axis] / metres_per_unit - skeleton.offsets[j, axis]
    return Motion(skeleton, frame_time, values)
