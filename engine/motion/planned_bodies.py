"""The players' bodies over a planned flight, as far as the planner knows them, and the
ball's least clearance from them (the rally planner's body check, one kernel per flight).

Each player has two placed segments (database frames, each joint turned by `yaw` about
`pivot` and put on `anchor`, as player_motion places them): the one it plays now (PLAYING:
its frame `first` drawn on `now_tick`, on to `last`: a hit's end, a link section's next
jump; a run-up's correction still to come spread as player_motion spreads it, by the feet's
slack) and a hit queued (QUEUED: from `start_tick`, on to the hit's last frame). Each is
held on its last frame after it. A lifted kick's leg is raised by warp_weight x lift as kick_warp
raises it (two-bone IK on the placed pose): the PLAYING segment's by its started hit's lift
(KickLift), the QUEUED one's by its own (a queued hit starts after the last lift is done).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.ecs.jit import kernel
from engine.motion.foot_ik import FootTables
from engine.motion.motion_tables import FARTHEST, HIGHEST, LOWEST, WIDEST, root_offsets
from engine.motion.motion_warp import lift_leg, lift_weight
from engine.motion.placement import turn_xz
from engine.motion.quality import segment_distance

PLAYING, QUEUED = 0, 1   # the segment columns' second index


@dataclass(frozen=True)
class PlannedBodies:
    """Per player (rows in one order), its two segments (PLAYING, QUEUED) and their lifts."""
    now_tick: int            # the tick that draws each PLAYING segment's `first`
    first: np.ndarray        # (players, 2) int64 the first frame drawn
    last: np.ndarray         # (players, 2) int64 the frame held after
    start_tick: np.ndarray   # (players,) int64 the QUEUED hit's first tick; -1: none queued
    yaw: np.ndarray          # (players, 2) degrees
    pivot: np.ndarray        # (players, 2, 3) the clip point turned about
    anchor: np.ndarray       # (players, 2, 3) where the pivot is put
    correction: np.ndarray   # (players, 3) the PLAYING run-up's move still to spread ...
    corrected_by: np.ndarray  # (players,) int64 ... complete on this frame; -1: none
    lift: np.ndarray         # (players, 2) m the kicking ankle rises at the peak (0: none) ...
    lift_leg: np.ndarray     # (players, 2) int64 ... on this leg (a FootTables.legs row; -1: none)
    lift_ticks: np.ndarray   # (players, 2, 3) int64 the lift's (from, peak, to) ticks
    own_from: np.ndarray     # (players,) int64 first flight sample where `own` bones are left out
    own_to: np.ndarray       # (players,) int64 and the sample after the last
    own: np.ndarray          # (players, joints) bool: the bones (by their end joint) left out there


@kernel
def planned_joint(positions, frame, c, s, pivot, ax, ay, az, joint):
    """One joint of database `frame`, turned (c, s: the cosine and sine of the yaw) about
    `pivot` and put on the anchor (ax, ay, az): its (x, y, z)."""
    x, z = turn_xz(positions[frame, joint, 0] - pivot[0], positions[frame, joint, 2] - pivot[2], c, s)
    return x + ax, positions[frame, joint, 1] - pivot[1] + ay, z + az


@kernel
def corrected_share(slack, played, frame, last):
    """How much of a run-up's correction left after frame `played` is applied by `frame`:
    player_motion's spread_correction, frame by frame, adds up to the slack between them
    over the slack left to `last` (all of it from `last` on)."""
    left = slack[last] - slack[played]
    if frame >= last or left <= 0.0:
        return 1.0
    return (slack[frame] - slack[played]) / left


@kernel
def least_clearance(ball, ticks, positions, now_tick, first, last, start_tick, yaw, pivot, anchor, correction,
                    corrected_by, lift, lifted_leg, lift_ticks, own_from, own_to, own, parents, bones, root, extent,
                    root_height, root_across, frame_extent, enough, legs, moves_with_ankle, max_reach, slack):
    """The least distance (m) from the ball's centre (samples, 3; sample i on ticks[i]) to
    any bone of any player (PlannedBodies' columns), or `enough` if it is at least that
    (beyond it the exact figure is not needed). A player's pose is looked at only on the
    samples its root is near enough to beat the least found so far: within `extent` (every
    joint's farthest from the root: the lift keeps the bone lengths) when its leg is lifted,
    else within the frame's own extent (motion_tables.root_offsets: its farthest joint, and
    the upright cylinder about the root its joints fill), and then only the bones whose
    ends' cylinder (root_height, root_across) is near enough, each joint placed once. legs,
    moves_with_ankle, max_reach, slack: FootTables', for the lift and the correction."""
    least = enough
    pose = np.zeros((positions.shape[1], 3))
    c, s = np.empty(2), np.empty(2)
    stamp = np.full(positions.shape[1], -1, np.int64)   # the pose a joint of `pose` was last placed for
    looked = 0
    for p in range(first.shape[0]):
        for k in range(2):
            c[k], s[k] = np.cos(np.deg2rad(yaw[p, k])), np.sin(np.deg2rad(yaw[p, k]))
        for i in range(ball.shape[0]):
            tick = ticks[i]
            k = QUEUED if 0 <= start_tick[p] <= tick else PLAYING
            frame = min(first[p, k] + (tick - (start_tick[p] if k == QUEUED else now_tick)), last[p, k])
            ax, ay, az = anchor[p, k, 0], anchor[p, k, 1], anchor[p, k, 2]
            if k == PLAYING and corrected_by[p] >= 0:
                share = corrected_share(slack, first[p, PLAYING] - 1, frame, corrected_by[p])
                ax += share * correction[p, 0]
                az += share * correction[p, 2]
            at = pivot[p, k]
            pose[root, 0], pose[root, 1], pose[root, 2] = planned_joint(positions, frame, c[k], s[k], at, ax, ay, az, root)
            d0, d1, d2 = ball[i, 0] - pose[root, 0], ball[i, 1] - pose[root, 1], ball[i, 2] - pose[root, 2]
            near = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            leg = lifted_leg[p, k]
            w = lift_weight(tick, lift[p, k], leg, lift_ticks[p, k, 0], lift_ticks[p, k, 1], lift_ticks[p, k, 2])
            if near - (extent if w > 0.0 else frame_extent[frame, FARTHEST] + REACH_SLACK) >= least:
                continue   # no bone of this body can come nearer ...
            skip = own_from[p] <= i < own_to[p]
            if w > 0.0:   # kick_warp's displacement map: the whole pose placed, its leg lifted
                for j in range(positions.shape[1]):
                    pose[j, 0], pose[j, 1], pose[j, 2] = planned_joint(positions, frame, c[k], s[k], at, ax, ay, az, j)
                lift_leg(pose, legs[leg], moves_with_ankle[leg], w * lift[p, k], max_reach)
                for j in bones:
                    if not (skip and own[p, j]):
                        least = min(least, segment_distance(ball[i], pose[parents[j]], pose[j]))
                continue
            across = np.sqrt(d0 * d0 + d2 * d2)
            if cylinder_gap(d1, across, frame_extent[frame, LOWEST], frame_extent[frame, HIGHEST],
                            frame_extent[frame, WIDEST]) - REACH_SLACK >= least:
                continue   # ... nor can the upright cylinder about the root that its joints fill
            looked += 1
            stamp[root] = looked
            for j in bones:
                a = parents[j]
                if skip and own[p, j]:
                    continue
                low, high = min(root_height[frame, a], root_height[frame, j]), max(root_height[frame, a], root_height[frame, j])
                if cylinder_gap(d1, across, low, high, max(root_across[frame, a], root_across[frame, j])) - REACH_SLACK >= least:
                    continue   # (a bone lies within its ends' heights and no farther across than the wider end)
                for e in (a, j):
                    if stamp[e] != looked:
                        pose[e, 0], pose[e, 1], pose[e, 2] = planned_joint(positions, frame, c[k], s[k], at, ax, ay, az, e)
                        stamp[e] = looked
                least = min(least, segment_distance(ball[i], pose[a], pose[j]))
    return least


@kernel
def cylinder_gap(up, across, low, high, wide):
    """How far a point is from the solid upright cylinder about the root from height `low`
    to `high` and `wide` across: `up` its height above the root, `across` its distance
    from the root's vertical (0 inside)."""
    gap_up = max(0.0, low - up, up - high)
    gap_across = max(0.0, across - wide)
    return np.sqrt(gap_up * gap_up + gap_across * gap_across)


def least_clearance_of(ball: np.ndarray, ticks: np.ndarray, positions: np.ndarray, bodies: PlannedBodies,
                       parents: np.ndarray, bones: np.ndarray, root: int, extent: float, enough: float,
                       feet: FootTables) -> float:
    """least_clearance over PlannedBodies (its columns in their declared order), the database's
    root offsets found here."""
    return float(least_clearance(ball, ticks, positions, bodies.now_tick, bodies.first, bodies.last, bodies.start_tick,
                                 bodies.yaw, bodies.pivot, bodies.anchor, bodies.correction, bodies.corrected_by,
                                 bodies.lift, bodies.lift_leg,
                                 bodies.lift_ticks, bodies.own_from, bodies.own_to, bodies.own, parents, bones,
                                 root, extent, *root_offsets(positions, root), enough, feet.legs, feet.moves_with_ankle,
                                 feet.params.max_reach, feet.slack))


REACH_SLACK = 1e-9  # m: the bounds' rounding against the distances measured, so a bone left out could never be nearer
