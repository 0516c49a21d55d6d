"""Foot locking: a planted foot stays where it was planted while the body is steered, and
the leg bends to keep it there (two-bone IK on positions), as in Holden's Motion-Matching
controller. A foot is planted where the clip itself has it still and low.

    planted    the clip's toe below contact_height and slower than contact_speed, or below
               touch_height (a landing toe the clip sweeps along the ground), and the
               shorter pauses between two such runs while the toe stays low (a shuffle
               on the spot is not a step: letting go there would drag the foot)
    lock       on planting, the toe's drawn position on the ground plane is kept (its
               height stays the clip's); the lock takes hold at once, and its weight falls
               to 0 over blend_seconds when the clip lifts the foot, the foot stepping
               back (lifted, not slid) and held again only once let go
    IK         the ankle is put where the locked toe needs it; the knee bends in its own
               plane to reach (thigh and shin keep their lengths); beyond max_reach of
               the leg's length the foot turns about its toe (up to max_pivot), and only
               beyond that the lock gives way and follows the foot
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.ecs.jit import kernel
from engine.motion.kinematics import central_velocity
from engine.motion.quality import step_limits


@dataclass(frozen=True)
class FootLockParams:
    legs: tuple[tuple[str, str, str, str], ...]   # per foot: hip, knee, ankle, toe joint names
    contact_height: float                         # m
    contact_speed: float                          # m/s
    touch_height: float                           # m: a toe this low is planted however fast the clip moves it
    blend_seconds: float
    max_reach: float                              # share of thigh + shin the leg may stretch to
    max_slip: float                               # m: a lock this far from the played foot is dragged
    max_pivot: float                              # degrees a held foot turns about its toe, out of the leg's reach
    release_lift: float                           # a foot let go rises by this share of its way back, mid-step
    max_gap: float                                # m: steering leaves a held foot at most this far from its lock
    hold_frames: int                              # a low foot's pause in planting shorter than this holds
    adjust_ratio: float                           # with a foot planted, the body moves at most this x the clip's speed
    slack_cap: float                              # m: a run-up's correction is spread by slack of at most this per frame
    floor: float                                  # m: no foot joint is shown lower
    min_fold: float                               # a leg folds no tighter: hip to ankle >= this x thigh + shin
    max_step_ratio: float                         # a lifted kick moves no leg joint faster than this x in the clips


def planted_frames(positions: np.ndarray, toe: int, fps: float, height: float, speed: float,
                   hold_frames: int, touch_height: float) -> np.ndarray:
    """(frames,) bool: the database's toe is planted (per frame of the concatenated clips;
    speeds across a clip boundary are one frame wrong at worst)."""
    pos = np.ascontiguousarray(positions[:, toe])
    v = np.linalg.norm(central_velocity(pos, fps)[:, [0, 2]], axis=1)
    low = pos[:, 1] < height
    planted = low & ((v < speed) | (pos[:, 1] < touch_height))
    edges = np.flatnonzero(np.diff(planted.astype(np.int8)))   # a pause: from a fall (1 -> 0) to a rise (0 -> 1)
    for a, b in zip(edges[:-1], edges[1:]):
        if planted[a] and not planted[a + 1] and b - a <= hold_frames and low[a + 1:b + 1].all():
            planted[a + 1:b + 1] = True
    return planted


@kernel
def two_bone(pose, hip, knee, ankle, gx, gy, gz, fx, fz, max_reach):
    """Bend the leg of `pose` (joint rows hip, knee, ankle) so the ankle goes to (gx, gy, gz),
    or as near as max_reach (or the leg's own extension, if straighter) lets it: thigh and
    shin keep their lengths, the knee bends the way it was (towards the foot's direction (fx, 0, fz) when the leg is nearly straight,
    so a knee never flips). Moves the knee in place; returns the ankle's move.
    Scalar arithmetic only: it runs for every planted foot of every player each tick."""
    hx, hy, hz = pose[hip, 0], pose[hip, 1], pose[hip, 2]
    kx, ky, kz = pose[knee, 0], pose[knee, 1], pose[knee, 2]
    ax, ay, az = pose[ankle, 0], pose[ankle, 1], pose[ankle, 2]
    l1 = np.sqrt((kx - hx) ** 2 + (ky - hy) ** 2 + (kz - hz) ** 2)
    l2 = np.sqrt((ax - kx) ** 2 + (ay - ky) ** 2 + (az - kz) ** 2)
    tx, ty, tz = gx - hx, gy - hy, gz - hz
    d = np.sqrt(tx * tx + ty * ty + tz * tz)
    if d < 1e-9 or l1 < 1e-9 or l2 < 1e-9:
        return 0.0, 0.0, 0.0
    ux, uy, uz = tx / d, ty / d, tz / d
    # Never straighter than max_reach, but a leg the clip already has straighter stays as
    # straight (bending it for a small move, then not at all, would snap the knee).
    now = np.sqrt((ax - hx) ** 2 + (ay - hy) ** 2 + (az - hz) ** 2)
    d = min(max(d, abs(l1 - l2) + 1e-6), reach_of(l1, l2, now, max_reach))
    px = kx - 0.5 * (hx + ax) + 0.05 * l1 * fx          # the pole: where the knee points
    py = ky - 0.5 * (hy + ay)
    pz = kz - 0.5 * (hz + az) + 0.05 * l1 * fz
    along = px * ux + py * uy + pz * uz
    bx, by, bz = px - along * ux, py - along * uy, pz - along * uz
    nb = np.sqrt(bx * bx + by * by + bz * bz)
    if nb < 1e-9:
        return 0.0, 0.0, 0.0
    bx, by, bz = bx / nb, by / nb, bz / nb
    c = min(1.0, max(-1.0, (l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d)))
    sn = np.sqrt(1.0 - c * c)
    pose[knee, 0] = hx + l1 * (c * ux + sn * bx)
    pose[knee, 1] = hy + l1 * (c * uy + sn * by)
    pose[knee, 2] = hz + l1 * (c * uz + sn * bz)
    return hx + d * ux - ax, hy + d * uy - ay, hz + d * uz - az


@kernel
def move_ankle(pose, leg, foot_joints, dx, dy, dz, max_reach):
    """Move one leg's ankle by (dx, dy, dz), or as near as the leg reaches (two_bone), the
    foot (foot_joints: the ankle and everything below it) moving rigidly with it. leg: the
    hip, knee, ankle and toe rows. Returns the ankle's move."""
    ankle, toe = leg[2], leg[3]
    fx, fz = pose[toe, 0] - pose[ankle, 0], pose[toe, 2] - pose[ankle, 2]
    fn = max(np.sqrt(fx * fx + fz * fz), 1e-9)
    sx, sy, sz = two_bone(pose, leg[0], leg[1], ankle, pose[ankle, 0] + dx, pose[ankle, 1] + dy, pose[ankle, 2] + dz,
                          fx / fn, fz / fn, max_reach)
    for j in range(foot_joints.shape[0]):  # the skeleton's joints (a pose may hold more rows)
        if foot_joints[j]:
            pose[j, 0] += sx
            pose[j, 1] += sy
            pose[j, 2] += sz
    return sx, sy, sz


@kernel
def pivot_on_toe(pose, leg, foot_joints, tx, ty, tz, max_reach, max_pivot):
    """Put the toe at (tx, ty, tz) by moving the ankle, the foot rigid (move_ankle); where
    the leg cannot reach that far, the foot turns about the toe instead, the heel rising as
    in a push-off: the ankle goes to the nearest point, to where the rigid foot would put
    it, that is a foot's length from the toe and within the leg's reach (on the circle where
    those two spheres meet), by a turn of at most max_pivot degrees; short of that, the
    foot, so turned, goes as far as the leg reaches."""
    hip, knee, ankle, toe = leg[0], leg[1], leg[2], leg[3]
    fx, fy, fz = pose[toe, 0] - pose[ankle, 0], pose[toe, 1] - pose[ankle, 1], pose[toe, 2] - pose[ankle, 2]
    foot = np.sqrt(fx * fx + fy * fy + fz * fz)
    reach = leg_reach(pose, hip, knee, ankle, max_reach)
    rx, ry, rz = tx - fx - pose[hip, 0], ty - fy - pose[hip, 1], tz - fz - pose[hip, 2]   # the rigid foot's ankle
    ux, uy, uz = tx - pose[hip, 0], ty - pose[hip, 1], tz - pose[hip, 2]
    d = np.sqrt(ux * ux + uy * uy + uz * uz)
    if rx * rx + ry * ry + rz * rz <= reach * reach or foot < 1e-9 or d < abs(reach - foot) + 1e-9:
        move_ankle(pose, leg, foot_joints, tx - pose[toe, 0], ty - pose[toe, 1], tz - pose[toe, 2], max_reach)
        return
    ux, uy, uz = ux / d, uy / d, uz / d
    x = min((d * d + reach * reach - foot * foot) / (2.0 * d), reach)   # the circle: this far from the hip ...
    rho = np.sqrt(reach * reach - x * x)                                 # ... towards the toe, this wide
    along = rx * ux + ry * uy + rz * uz
    px, py, pz = rx - along * ux, ry - along * uy, rz - along * uz   # the rigid ankle, across the hip-toe line
    n = np.sqrt(px * px + py * py + pz * pz)
    if n < 1e-9:
        move_ankle(pose, leg, foot_joints, tx - pose[toe, 0], ty - pose[toe, 1], tz - pose[toe, 2], max_reach)
        return
    cx, cy, cz = pose[hip, 0] + x * ux + rho * px / n, pose[hip, 1] + x * uy + rho * py / n, \
        pose[hip, 2] + x * uz + rho * pz / n                         # the ankle's place on the circle
    vx, vy, vz = tx - cx, ty - cy, tz - cz                           # the foot as it must point there
    kx, ky, kz = fy * vz - fz * vy, fz * vx - fx * vz, fx * vy - fy * vx
    k = np.sqrt(kx * kx + ky * ky + kz * kz)
    if k < 1e-12:
        move_ankle(pose, leg, foot_joints, tx - pose[toe, 0], ty - pose[toe, 1], tz - pose[toe, 2], max_reach)
        return
    kx, ky, kz = kx / k, ky / k, kz / k
    angle = min(np.arctan2(k, fx * vx + fy * vy + fz * vz), np.deg2rad(max_pivot))
    c, s = np.cos(angle), np.sin(angle)
    ox, oy, oz = pose[ankle, 0], pose[ankle, 1], pose[ankle, 2]
    gx, gy, gz = rotated(fx, fy, fz, kx, ky, kz, c, s)
    sx, sy, sz = two_bone(pose, hip, knee, ankle, tx - gx, ty - gy, tz - gz, fx / foot, fz / foot, max_reach)
    for j in range(foot_joints.shape[0]):   # the foot turned about the ankle, and moved with it
        if foot_joints[j]:
            jx, jy, jz = rotated(pose[j, 0] - ox, pose[j, 1] - oy, pose[j, 2] - oz, kx, ky, kz, c, s)
            pose[j, 0], pose[j, 1], pose[j, 2] = ox + sx + jx, oy + sy + jy, oz + sz + jz


@kernel
def leg_reach(pose, hip, knee, ankle, max_reach):
    """How far from the hip two_bone puts the ankle at most: max_reach of thigh + shin, or
    as far as the pose already has it, if straighter."""
    l1 = np.sqrt((pose[knee, 0] - pose[hip, 0]) ** 2 + (pose[knee, 1] - pose[hip, 1]) ** 2
                 + (pose[knee, 2] - pose[hip, 2]) ** 2)
    l2 = np.sqrt((pose[ankle, 0] - pose[knee, 0]) ** 2 + (pose[ankle, 1] - pose[knee, 1]) ** 2
                 + (pose[ankle, 2] - pose[knee, 2]) ** 2)
    now = np.sqrt((pose[ankle, 0] - pose[hip, 0]) ** 2 + (pose[ankle, 1] - pose[hip, 1]) ** 2
                  + (pose[ankle, 2] - pose[hip, 2]) ** 2)
    return reach_of(l1, l2, now, max_reach)


@kernel
def reach_of(thigh, shin, now, max_reach):
    """The farthest two_bone puts an ankle from the hip: max_reach of the leg's length, or
    as far as it is now (`now`), if straighter (bending it for a small move, then not at
    all, would snap the knee)."""
    return max(max_reach * (thigh + shin), min(now, thigh + shin))


@kernel
def rotated(x, y, z, kx, ky, kz, c, s):
    """(x, y, z) turned about the unit axis k by the angle whose cosine and sine are c and s
    (Rodrigues' rotation formula)."""
    dot = kx * x + ky * y + kz * z
    return (x * c + (ky * z - kz * y) * s + kx * dot * (1.0 - c), y * c + (kz * x - kx * z) * s + ky * dot * (1.0 - c),
            z * c + (kx * y - ky * x) * s + kz * dot * (1.0 - c))


@kernel
def release_step(gap, weight, lift):
    """How high a foot whose lock lets go is lifted above the clip's: `lift` of the way
    (gap, m) it still has to catch up, times 16 w^2 (1 - w)^2 of the lock's weight w, 0 as
    it starts and ends (no jump) and the whole at half way: a step, not a slide over the
    ground."""
    return lift * gap * 16.0 * weight * weight * (1.0 - weight) * (1.0 - weight)


@kernel
def lock_feet(pose, down, target, weight, locked, legs, moves_with_ankle, step, max_reach, max_slip, floor, max_pivot,
              release_lift):
    """One player's two feet for one tick, the lock's state machine and its IK.

    pose (J, 3): the shown pose, changed in place; down (2,): the played frame has the foot
    planted; target, weight, locked: this player's FootLock row (per foot: the lock point,
    its weight, whether it is held); step: the weight's change per tick (dt / blend_seconds).

    Where the foot is planted, lock it where its toe is (a lock still letting go first lets
    go); ease the lock's weight out when the clip lifts it, the foot lifted by
    release_step on its way back; bend the leg so the toe goes to the lock (pivot_on_toe:
    the foot rigid, or turned about the toe out of the leg's reach); if the leg still cannot
    reach, or the played foot has gone more than max_slip away, the lock follows the foot
    (so letting go is never a jump). Last, a foot below `floor` is lifted onto it by the
    same IK (blends and locks can push a toe into the sand)."""
    for foot in range(2):
        toe = legs[foot, 3]
        tg = target[foot]
        hold = down[foot] and (locked[foot] or weight[foot] <= 0.0)   # a lock letting go first lets go (a step)
        if hold and not locked[foot]:  # planted where it is seen
            for a in range(3):
                tg[a] = pose[toe, a]
        locked[foot] = hold
        gx, gy, gz = tg[0] - pose[toe, 0], tg[1] - pose[toe, 1], tg[2] - pose[toe, 2]
        far = np.sqrt(gx * gx + gy * gy + gz * gz)
        if far > max_slip:  # a lock never strays far from the played foot
            k = max_slip / far
            gx, gy, gz = gx * k, gy * k, gz * k
            tg[0], tg[1], tg[2] = pose[toe, 0] + gx, pose[toe, 1] + gy, pose[toe, 2] + gz
        # A lock holds the toe on the ground plane only: its height is the clip's (settling
        # onto the ground, lifting off it). It takes hold at once (where the toe is, the foot
        # free until then, so nothing jumps) and lets go over blend_seconds, while the foot rises.
        w = 1.0 if hold else max(0.0, weight[foot] - step)
        weight[foot] = w
        rise = 0.0 if hold else release_step(np.sqrt(gx * gx + gz * gz), w, release_lift)
        if w > 0.0:
            pivot_on_toe(pose, legs[foot], moves_with_ankle[foot], pose[toe, 0] + gx * w, pose[toe, 1] + rise,
                         pose[toe, 2] + gz * w, max_reach, max_pivot)
            if hold:  # out of reach: the lock gives way to where the foot could go
                for a in range(3):
                    tg[a] = pose[toe, a] + (tg[a] - pose[toe, a]) * (1.0 - w)
        lowest = np.inf
        for j in range(moves_with_ankle.shape[1]):
            if moves_with_ankle[foot, j]:
                lowest = min(lowest, pose[j, 1])
        if lowest < floor:
            move_ankle(pose, legs[foot], moves_with_ankle[foot], 0.0, floor - lowest, 0.0, max_reach)


def steering_slack(positions: np.ndarray, grounded: np.ndarray, root: int, adjust_ratio: float,
                   step_cap: float) -> np.ndarray:
    """(frames,) cumulative: how far the body may be moved, per frame, without dragging a
    foot on the ground or rushing the motion: the clip's own root step in the flight phase
    of a step, adjust_ratio of it with a foot on the ground, never more than step_cap (a
    fast frame moved faster pops), and a hair (1e-4 m) where the clip stands still, so a
    correction spread by it is always complete. A correction c applied between frames a and b moves
    by c (slack[f] - slack[a]) / (slack[b] - slack[a]) at frame f."""
    step = np.zeros(positions.shape[0])
    d = np.diff(positions[:, root], axis=0)
    step[1:] = np.minimum(np.hypot(d[:, 0], d[:, 2]) * np.where(grounded[1:].any(axis=1), adjust_ratio, 1.0),
                          step_cap) + 1e-4
    return np.cumsum(step)


class FootTables:
    """Which database frames have each foot planted, and the legs' joints (a resource)."""

    KERNEL_TABLES = ("grounded", "planted", "legs", "moves_with_ankle", "slack")   # feet_tables, in order

    def __init__(self, db, params: FootLockParams, fps: float):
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
        self.whole_legs = self.moves_with_ankle.copy()   # per leg: thigh, shin and foot (the bones by their end joints)
        for foot in range(2):
            self.whole_legs[foot, self.legs[foot, :2]] = True
        self.planted = np.ascontiguousarray(np.column_stack([
            planted_frames(db.positions, int(self.legs[f, 3]), fps, params.contact_height, params.contact_speed,
                           params.hold_frames, params.touch_height)
            for f in range(2)]))
        self.grounded = np.ascontiguousarray(db.positions[:, self.legs[:, 3], 1] < params.contact_height)
        self.slack = steering_slack(db.positions, self.grounded, int(np.flatnonzero(parents < 0)[0]),
                                    params.adjust_ratio, params.slack_cap)
        # The motion kernel reads where the clip's feet are on the ground (steering), where
        # they are planted (a transition lands on them) and the legs (the blended feet kept
        # as blended): these once-built tables, as one tuple.
        self.feet_tables = tuple(getattr(self, n) for n in self.KERNEL_TABLES)
        # The most each joint moves in one frame in the clips: what a lifted kick keeps under.
        self.step_limits = step_limits(db.positions, db.clip_start)
        self.params = params
