"""Motion phase, after player_motion: the shown skeleton keeps its bone lengths.

Blending positions (inertialization offsets, engine/inertialization.py) bends the
skeleton smoothly but lets bones stretch a little while an offset decays. Here every
bone of the shown pose is put back to its rest length along the direction the blend gave
it, parents first, so the drawn and exported skeleton is rigid; the played pose that the
blends start from is left as it was.
"""

import numba
import numpy as np

from components.players import DrawnPose
from engine import system


@numba.njit(cache=True)
def rigid_bones_kernel(rows, joints, parents, lengths):
    n = parents.shape[0]
    before = np.empty((n, 3))
    for i in range(rows.shape[0]):
        pose = joints[rows[i]]
        for j in range(n):
            for a in range(3):
                before[j, a] = pose[j, a]
        for j in range(n):  # parents come before their children
            p = parents[j]
            if p < 0:
                continue
            dx, dy, dz = before[j, 0] - before[p, 0], before[j, 1] - before[p, 1], before[j, 2] - before[p, 2]
            d = np.sqrt(dx * dx + dy * dy + dz * dz)
            k = lengths[j] / d if d > 1e-12 else 0.0
            pose[j, 0] = pose[p, 0] + dx * k
            pose[j, 1] = pose[p, 1] + dy * k
            pose[j, 2] = pose[p, 2] + dz * k


class BoneTables:
    """The skeleton's parents and rest bone lengths in metres (a resource)."""

    def __init__(self, db, metres_per_unit: float):
        self.parents = db.skeleton_parents.astype(np.int64)
        self.lengths = np.linalg.norm(db.skeleton_offsets, axis=1) * metres_per_unit
        if np.any(self.parents >= np.arange(self.parents.shape[0])):
            raise ValueError("the skeleton must list parents before children")


@system(reads=(), writes=(DrawnPose,))
def rigid_bones(ctx):
    q = ctx.query(DrawnPose)
    if not len(q):
        return
    t = ctx.resource("bone_tables")
    rigid_bones_kernel(q.rows[DrawnPose], ctx.column(DrawnPose, "joints"), t.parents, t.lengths)
