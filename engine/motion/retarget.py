"""A motion moved onto another skeleton by its bones' directions (positions in, positions out).

Every joint of the target that the source also has (the same name) is placed so that the
bone reaching it from its nearest such ancestor points where the source's does, at the
target's own length. A joint between two placed ones (CMU's LHipJoint, Neck1) turns with
that bone, the least rotation from its rest shape; a joint below the last placed one of
its chain (fingers, end sites) keeps its rest shape on the bone that reaches its chain.
The root goes where the source's goes, scaled by the ratio of the two skeletons' legs.
motion_fit.fit_motion then gives the rotations, so the result is a BVH of the target.
"""

from __future__ import annotations

import numpy as np

from engine.linalg import rotations_between
from engine.motion.bvh import Skeleton


def rest_positions(skeleton: Skeleton, metres_per_unit: float) -> np.ndarray:
    """(J, 3) metres: every joint with no rotation (the BVH's rest pose), the root at its offset."""
    out = np.zeros((len(skeleton.names), 3))
    for j, parent in enumerate(skeleton.parents):
        out[j] = skeleton.offsets[j] * metres_per_unit + (out[parent] if parent >= 0 else 0.0)
    return out


def leg_length(positions: np.ndarray, chains: list[list[int]]) -> float:
    """The longer leg of a pose (J, 3) or of poses (F, J, 3), the median over them (m): each
    chain's joints (root, hip, knee, ankle, toe tip) joined bone by bone, so a bent leg is
    as long as a straight one."""
    lengths = [np.linalg.norm(np.diff(positions[..., chain, :], axis=-2), axis=-1).sum(axis=-1) for chain in chains]
    return float(np.median(np.max(lengths, axis=0)))


def retarget_positions(source: np.ndarray, source_names: list[str], target: Skeleton, metres_per_unit: float,
                       leg_ratio: float) -> np.ndarray:
    """(F, J, 3) metres of the target's joints. source: (F, S, 3) metres, Y up, named
    source_names; the target's root must be among them; leg_ratio: target leg / source leg."""
    frames, joints = source.shape[0], len(target.names)
    rest = rest_positions(target, metres_per_unit)
    placed = {j: source_names.index(n) for j, n in enumerate(target.names) if n in source_names}
    root = int(np.flatnonzero(target.parents < 0)[0])
    if root not in placed:
        raise ValueError(f"the source has no {target.names[root]}, the target's root")
    parents = target.parents
    anchor = np.full(joints, -1)     # each joint's nearest placed strict ancestor
    for j in range(joints):
        p = int(parents[j])
        if p >= 0:
            anchor[j] = p if p in placed else anchor[p]
    below = np.full(joints, -1)      # for an unplaced joint: the first placed joint below it
    for j in reversed(range(joints)):
        if j in placed or below[j] >= 0:
            p = int(parents[j])
            while p >= 0 and p not in placed and below[p] < 0:
                below[p] = j if j in placed else below[j]
                p = int(parents[p])
    out = np.zeros((frames, joints, 3))
    turn = np.broadcast_to(np.eye(3), (frames, joints, 3, 3)).copy()   # the bone's least rotation from rest
    out[:, root] = source[:, placed[root]] * leg_ratio
    for j in range(joints):
        if j == root:
            continue
        a = int(anchor[j])
        if np.linalg.norm(rest[j] - rest[a]) < 1e-9:   # a joint on its anchor (CMU's LowerBack): nothing to turn
            turn[:, j] = turn[:, a]
        elif j in placed:
            drawn = source[:, placed[j]] - source[:, placed[a]]
            turn[:, j] = rotations_between(np.broadcast_to(rest[j] - rest[a], (frames, 3)), drawn)
        elif below[j] >= 0:    # between two placed joints: turns with the bone that spans it
            m = int(below[j])
            drawn = source[:, placed[m]] - source[:, placed[a]]
            turn[:, j] = rotations_between(np.broadcast_to(rest[m] - rest[a], (frames, 3)), drawn)
        else:                  # below its chain's last placed joint: rigid on the bone reaching it
            turn[:, j] = turn[:, a]
        out[:, j] = out[:, a] + np.einsum("fij,j->fi", turn[:, j], rest[j] - rest[a])
    return out
