"""The players' bodies over a planned flight, as far as the planner knows them, and the
ball's least clearance from them (the rally planner's body check, one kernel per flight).

A player with a hit queued plays it as player_motion places it: frame `first` drawn on
`start_tick`, on to `last` and held there, each joint turned by `yaw` about `pivot` and
moved onto `anchor`, the lifted leg raised by warp_weight x lift (kick_warp's map). Before
its start, or with nothing queued (start_tick < 0), it stands as it is now.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.ecs.jit import kernel
from engine.motion.motion_warp import warp_weight
from engine.motion.quality import segment_distance


@dataclass(frozen=True)
class PlannedBodies:
    """Per player (rows in one order): its pose now and its queued hit's placement."""
    now: np.ndarray          # (players, joints, 3) the shown pose
    first: np.ndarray        # (players,) int64 the hit's frame drawn on start_tick
    last: np.ndarray         # (players,) int64 the frame it holds after
    start_tick: np.ndarray   # (players,) int64, -1: nothing queued
    yaw: np.ndarray          # (players,) degrees
    pivot: np.ndarray        # (players, 3) the clip point turned about
    anchor: np.ndarray       # (players, 3) where the pivot is put
    lift: np.ndarray         # (players,) m the lifted leg rises at the peak (0: none)
    raised: np.ndarray       # (players, joints) bool: the joints the lift raises
    lift_ticks: np.ndarray   # (players, 3) int64 the lift's (from, peak, to) ticks
    own_from: np.ndarray     # (players,) int64 first flight sample where `own` bones are left out
    own_to: np.ndarray       # (players,) int64 and the sample after the last
    own: np.ndarray          # (players, joints) bool: the bones (by their end joint) left out there


@kernel
def planned_joint(positions, now, frame, c, s, pivot, anchor, joint, out):
    """One player's joint into out (3,): database `frame` turned (c, s: the cosine and sine
    of the yaw) about `pivot` and put on `anchor`, or (frame < 0) the joint as it is `now`."""
    if frame < 0:
        out[0], out[1], out[2] = now[joint, 0], now[joint, 1], now[joint, 2]
        return
    x = positions[frame, joint, 0] - pivot[0]
    z = positions[frame, joint, 2] - pivot[2]
    out[0] = c * x + s * z + anchor[0]
    out[1] = positions[frame, joint, 1] - pivot[1] + anchor[1]
    out[2] = -s * x + c * z + anchor[2]


@kernel
def least_clearance(ball, ticks, positions, now, first, last, start_tick, yaw, pivot, anchor, lift, raised,
                    lift_ticks, own_from, own_to, own, parents, bones, root, extent, enough):
    """The least distance (m) from the ball's centre (samples, 3; sample i on ticks[i]) to
    any bone of any player (PlannedBodies' columns), or `enough` if it is at least that
    (beyond it the exact figure is not needed). A player's pose is placed only on the
    samples its root is within `extent` (every joint's farthest from the root, plus the
    player's lift) of beating the least found so far."""
    least = enough
    pose = np.zeros((now.shape[1], 3))
    for p in range(now.shape[0]):
        yaw_rad = np.deg2rad(yaw[p])
        c, s = np.cos(yaw_rad), np.sin(yaw_rad)
        now_p, pivot_p, anchor_p = now[p], pivot[p], anchor[p]
        for i in range(ball.shape[0]):
            tick = ticks[i]
            frame = min(first[p] + (tick - start_tick[p]), last[p]) if 0 <= start_tick[p] <= tick else -1
            planned_joint(positions, now_p, frame, c, s, pivot_p, anchor_p, root, pose[root])
            d0, d1, d2 = ball[i, 0] - pose[root, 0], ball[i, 1] - pose[root, 1], ball[i, 2] - pose[root, 2]
            if np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - (extent + lift[p]) >= least:
                continue   # no bone of this body can come nearer
            rise = 0.0
            if lift[p] > 0.0:   # kick_warp's displacement map
                rise = warp_weight(tick, lift_ticks[p, 0], lift_ticks[p, 1], lift_ticks[p, 2]) * lift[p]
            for j in range(now.shape[1]):
                planned_joint(positions, now_p, frame, c, s, pivot_p, anchor_p, j, pose[j])
                if raised[p, j]:
                    pose[j, 1] += rise
            skip = own_from[p] <= i < own_to[p]
            for j in bones:
                if not (skip and own[p, j]):
                    least = min(least, segment_distance(ball[i], pose[parents[j]], pose[j]))
    return least


def least_clearance_of(ball: np.ndarray, ticks: np.ndarray, positions: np.ndarray, bodies: PlannedBodies,
                       parents: np.ndarray, bones: np.ndarray, root: int, extent: float, enough: float) -> float:
    """least_clearance over PlannedBodies (its columns in their declared order)."""
    return float(least_clearance(ball, ticks, positions, bodies.now, bodies.first, bodies.last, bodies.start_tick,
                                 bodies.yaw, bodies.pivot, bodies.anchor, bodies.lift, bodies.raised,
                                 bodies.lift_ticks, bodies.own_from, bodies.own_to, bodies.own, parents, bones,
                                 root, extent, enough))
