"""Motion phase, after player_motion: planted feet stay where they were planted
(engine.foot_ik). The steering that keeps players on their spots and turns them to their
next hit moves the whole body; without this it would drag the planted foot along.

Per player and foot, in one numba pass: where the played database frame has the foot
planted, lock it at its drawn toe position; ease the lock's weight in or out over
blend_seconds; bend the leg (two-bone IK) so the toe goes to the lock, the foot moving
rigidly with the ankle; if the leg cannot reach, or the played foot has gone more than
max_slip away, the lock follows the foot (so letting go is never a jump).
"""

import numba
import numpy as np

from components.players import DrawnPose, FootLock, PoseState
from engine import system
from engine.foot_ik import planted_frames, two_bone


@numba.njit(cache=True)
def foot_lock_kernel(rows_ps, rows_dp, rows_fl, frame, drawn, target, weight, locked, shown, planted, legs,
                     moves_with_ankle, step, max_reach, max_slip):
    for i in range(rows_ps.shape[0]):
        ps, dp, fl = rows_ps[i], rows_dp[i], rows_fl[i]
        pose = drawn[dp]  # a copy of the played pose: the lock changes only what is shown
        for foot in range(2):
            hip, knee, ankle, toe = legs[foot, 0], legs[foot, 1], legs[foot, 2], legs[foot, 3]
            down = planted[frame[ps], foot]
            if down and not locked[fl, foot]:  # planted where it is seen, mid-blend or not
                target[fl, foot] = shown[fl, foot] if weight[fl, foot] > 0.0 else pose[toe]
            locked[fl, foot] = down
            gap = target[fl, foot] - pose[toe]  # a lock never strays far from the played foot
            far = np.sqrt(np.sum(gap ** 2))
            if far > max_slip:
                target[fl, foot] = pose[toe] + gap * (max_slip / far)
            w = min(1.0, weight[fl, foot] + step) if down else max(0.0, weight[fl, foot] - step)
            weight[fl, foot] = w
            if w <= 0.0:
                shown[fl, foot] = pose[toe]
                continue
            goal = pose[ankle] + (target[fl, foot] - pose[toe]) * w
            forward = pose[toe] - pose[ankle]
            forward[1] = 0.0
            forward /= max(np.sqrt(np.sum(forward ** 2)), 1e-9)
            new_knee, new_ankle = two_bone(pose[hip].copy(), pose[knee].copy(), pose[ankle].copy(), goal, forward,
                                           max_reach)
            shift = new_ankle - pose[ankle]
            pose[knee] = new_knee
            for j in range(moves_with_ankle.shape[1]):  # the skeleton's joints (the column holds MAX_JOINTS)
                if moves_with_ankle[foot, j]:
                    pose[j] += shift
            if down:  # out of reach: the lock gives way to where the foot could go
                target[fl, foot] = pose[toe] + (target[fl, foot] - pose[toe]) * (1.0 - w)
            shown[fl, foot] = pose[toe]


class FootTables:
    """Which database frames have each foot planted, and the legs' joints (a resource)."""

    def __init__(self, db, params, fps: float):
        names = db.joint_names
        self.legs = np.array([[names.index(n) for n in leg] for leg in params.legs], np.int64)
        parents = db.skeleton_parents
        self.moves_with_ankle = np.zeros((2, len(names)), np.bool_)
        for foot in range(2):
            for j in range(len(names)):  # the ankle and everything below it
                k = j
                while k >= 0 and k != self.legs[foot, 2]:
                    k = int(parents[k])
                self.moves_with_ankle[foot, j] = k >= 0
        self.planted = np.ascontiguousarray(np.column_stack([
            planted_frames(db.positions, int(self.legs[f, 3]), fps, params.contact_height, params.contact_speed)
            for f in range(2)]))
        self.params = params


@system(reads=(PoseState,), writes=(DrawnPose, FootLock))
def foot_lock(ctx):
    q = ctx.query(PoseState, DrawnPose, FootLock)
    if not len(q):
        return
    t = ctx.resource("foot_tables")
    foot_lock_kernel(q.rows[PoseState], q.rows[DrawnPose], q.rows[FootLock], ctx.column(PoseState, "frame"),
                     ctx.column(DrawnPose, "joints"), ctx.column(FootLock, "target"), ctx.column(FootLock, "weight"),
                     ctx.column(FootLock, "locked"), ctx.column(FootLock, "shown"), t.planted, t.legs,
                     t.moves_with_ankle,
                     ctx.dt / t.params.blend_seconds, t.params.max_reach, t.params.max_slip)
