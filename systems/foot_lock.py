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
from engine.ecs import system
from engine.motion.foot_ik import planted_frames, two_bone


@numba.njit(cache=True)
def foot_lock_kernel(rows_ps, rows_dp, rows_fl, frame, drawn, target, weight, locked, shown, planted, legs,
                     moves_with_ankle, step, max_reach, max_slip):
    for i in range(rows_ps.shape[0]):
        ps, dp, fl = rows_ps[i], rows_dp[i], rows_fl[i]
        pose = drawn[dp]  # a copy of the played pose: the lock changes only what is shown
        for foot in range(2):
            knee, ankle, toe = legs[foot, 1], legs[foot, 2], legs[foot, 3]
            down = planted[frame[ps], foot]
            tg = target[fl, foot]
            if down and not locked[fl, foot]:  # planted where it is seen, mid-blend or not
                for a in range(3):
                    tg[a] = shown[fl, foot, a] if weight[fl, foot] > 0.0 else pose[toe, a]
            locked[fl, foot] = down
            gx, gy, gz = tg[0] - pose[toe, 0], tg[1] - pose[toe, 1], tg[2] - pose[toe, 2]
            far = np.sqrt(gx * gx + gy * gy + gz * gz)
            if far > max_slip:  # a lock never strays far from the played foot
                k = max_slip / far
                gx, gy, gz = gx * k, gy * k, gz * k
                tg[0], tg[1], tg[2] = pose[toe, 0] + gx, pose[toe, 1] + gy, pose[toe, 2] + gz
            w = min(1.0, weight[fl, foot] + step) if down else max(0.0, weight[fl, foot] - step)
            weight[fl, foot] = w
            if w > 0.0:
                fx, fz = pose[toe, 0] - pose[ankle, 0], pose[toe, 2] - pose[ankle, 2]
                fn = max(np.sqrt(fx * fx + fz * fz), 1e-9)
                sx, sy, sz = two_bone(pose, legs[foot, 0], knee, ankle, pose[ankle, 0] + gx * w,
                                      pose[ankle, 1] + gy * w, pose[ankle, 2] + gz * w, fx / fn, fz / fn, max_reach)
                for j in range(moves_with_ankle.shape[1]):  # the skeleton's joints (the column holds MAX_JOINTS)
                    if moves_with_ankle[foot, j]:
                        pose[j, 0] += sx
                        pose[j, 1] += sy
                        pose[j, 2] += sz
                if down:  # out of reach: the lock gives way to where the foot could go
                    for a in range(3):
                        tg[a] = pose[toe, a] + (tg[a] - pose[toe, a]) * (1.0 - w)
            for a in range(3):
                shown[fl, foot, a] = pose[toe, a]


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
