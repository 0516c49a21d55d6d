"""Best link transitions S_T between every pair of link sections (Choi et al. 2019, Eq. 1).

The pose distance of two frames is
    D_p = sum_i w_p |p_i - p'_i| + sum_i w_v |v_i - v'_i|
over the feature bones' root-aligned positions p and velocities v. A transition of W
frames from section A to section B is a pair of start frames (a, b) whose windows
a..a+W-1 and b..b+W-1 lie inside their sections; its cost is the sum of D_p over the
window. For every ordered pair of different sections the cheapest (a, b) is kept.
Candidates are taken every `stride` frames; a partial window sum that already exceeds
the best so far stops early (Holden's early exit), which changes no answer.
"""

from __future__ import annotations

import numba
import numpy as np

from engine.ecs.jit import kernel, parallel_kernel
from engine.motion.placement import heading_of, root_at


@kernel
def pose_distance(pos, vel, a, b, w_p, w_v):
    """D_p between frames a and b."""
    d = 0.0
    for i in range(pos.shape[1]):
        dp = 0.0
        dv = 0.0
        for k in range(3):
            dp += (pos[a, i, k] - pos[b, i, k]) ** 2
            dv += (vel[a, i, k] - vel[b, i, k]) ** 2
        d += w_p * np.sqrt(dp) + w_v * np.sqrt(dv)
    return d


@kernel
def _best_for_pair(pos, vel, a0, a1, b0, b1, window, stride, w_p, w_v):
    best, best_a, best_b = np.inf, -1, -1
    for a in range(a0, a1 - window + 2, stride):
        for b in range(b0, b1 - window + 2, stride):
            cost = 0.0
            for k in range(window):
                cost += pose_distance(pos, vel, a + k, b + k, w_p, w_v)
                if cost >= best:
                    break
            if cost < best:
                best, best_a, best_b = cost, a, b
    return best, best_a, best_b


@parallel_kernel
def best_transitions(pos, vel, sections, window, stride, w_p, w_v):
    """sections: (S, 2) first/last frames. Returns from_frame, to_frame (S, S) int64, cost (S, S);
    -1 and inf on the diagonal and where a section is shorter than the window."""
    s = sections.shape[0]
    frm = np.full((s, s), -1, np.int64)
    to = np.full((s, s), -1, np.int64)
    cost = np.full((s, s), np.inf)
    for i in numba.prange(s):
        for j in range(s):
            if i == j:
                continue
            c, a, b = _best_for_pair(pos, vel, sections[i, 0], sections[i, 1], sections[j, 0], sections[j, 1],
                                     window, stride, w_p, w_v)
            frm[i, j], to[i, j], cost[i, j] = a, b, c
    return frm, to, cost


@kernel
def choose_jump(link, frame, min_frames, link_last, t_from, t_to, t_cost, fallback_to, fallback_link, placement, goal,
                feet):
    """(from, to, next link) of the cheapest precomputed transition out of `link` that leaves
    at least min_frames to play from `frame`. If none is that far ahead, the section's own
    fallback: from its last frame to the frame of another link section nearest in D_p
    (searched once, in engine.motion.motion_tables).

    A transition's cost is its D_p plus where it takes the player (motion matching's
    trajectory term): goal_weight per metre its motion ends outside `tolerance` of the
    goal (gx, gz), look-ahead after landing (off_goal); plus foot_weight per metre a foot
    it lands planted is away from where the played frame has it (foot_mismatch: the blend
    would slide that foot over the ground). placement: the clip played and where
    (positions, facings, ahead, root, yaw, pivot, anchor); goal: (gx, gz, tolerance,
    goal_weight); feet: (planted (frames, 2), toe rows, foot_weight)."""
    planted, toes, foot_weight = feet
    best, best_j = np.inf, -1
    for j in range(t_cost.shape[1]):
        if t_from[link, j] >= frame + min_frames and t_cost[link, j] < best:
            frm, to = t_from[link, j], t_to[link, j]
            cost = (t_cost[link, j] + goal[3] * off_goal(placement, frame, frm, to, goal)
                    + foot_weight * foot_mismatch(placement[0], placement[1], planted, toes, frm, to, placement[3]))
            if cost < best:
                best, best_j = cost, j
    if best_j >= 0:
        return t_from[link, best_j], t_to[link, best_j], best_j
    return link_last[link], fallback_to[link], fallback_link[link]


@kernel
def foot_mismatch(positions, facings, planted, toes, frm, to, root):
    """Metres between where frames `frm` and `to` have each foot that `to` has planted,
    each toe taken from its own frame's root on the ground and in its own heading."""
    total = 0.0
    for foot in range(2):
        if not planted[to, foot]:
            continue
        d = 0.0
        for k in range(2):
            f = frm if k == 0 else to
            a = np.arctan2(facings[f, 0], facings[f, 1])
            c, s = np.cos(a), np.sin(a)
            x, z = positions[f, toes[foot], 0] - positions[f, root, 0], positions[f, toes[foot], 2] - positions[f, root, 2]
            side, ahead = c * x - s * z, s * x + c * z   # the toe across and along the frame's heading
            if k == 0:
                side0, ahead0 = side, ahead
            else:
                d = np.sqrt((side - side0) ** 2 + (ahead - ahead0) ** 2)
        total += d
    return total


@kernel
def off_goal(placement, frame, frm, to, goal):
    """How far (m) outside `tolerance` of the goal the root is after playing on from `frame`
    to `frm`, jumping to `to` (the world facing kept, as the motion kernel's jump does) and
    playing its `ahead` frames (the clip's own root motion, no steering)."""
    positions, facings, ahead, root, yaw, pivot, anchor = placement
    gx, gz, tolerance = goal[0], goal[1], goal[2]
    x, z = root_at(positions, frm, yaw, pivot, anchor, root)
    landed = yaw + heading_of(facings, frm) - heading_of(facings, to)
    c, s = np.cos(np.deg2rad(landed)), np.sin(np.deg2rad(landed))
    x += c * ahead[to, 0] + s * ahead[to, 1]
    z += -s * ahead[to, 0] + c * ahead[to, 1]
    return max(0.0, np.sqrt((x - gx) ** 2 + (z - gz) ** 2) - tolerance)


@kernel
def nearest_link_frame(frame, exclude, room, link_first, link_last, feat_pos, feat_vel, w_p, w_v):
    """(frame, link) of the link-section frame nearest in D_p to `frame`, outside link `exclude`,
    with at least `room` frames of its section from it: enough to play before a transition
    out of it, so two section ends never hand a player back and forth."""
    best, best_f, best_j = np.inf, link_first[0], 0
    for j in range(link_first.shape[0]):
        if j == exclude:
            continue
        for f in range(link_first[j], link_last[j] - room + 2):
            d = pose_distance(feat_pos, feat_vel, frame, f, w_p, w_v)
            if d < best:
                best, best_f, best_j = d, f, j
    return best_f, best_j
