"""Motion phase: every player plays one more frame of the motion database.

A player in a link section S_L plays on until the frame of its chosen transition S_T (the
cheapest precomputed one that leaves it at least `min_link_frames_played` to play) and
jumps there; a hit section S_H queued in HitPlan starts on its tick; a hit section runs
on into the link section that follows it in its clip. Every jump adds the pose difference
as an offset that a critically damped spring decays (engine.inertialization), so no joint
jumps. At each S_T the player is moved part of the way back to its spot (spot_pull), so
the run-up in the kicks does not walk players across the court.

Placement: a database frame's joints p are drawn at R(yaw) (p - pivot) + anchor, the
same placement as MotionDatabase.placed(), so a planned hit meets the ball where planned.
"""

import numba
import numpy as np

from components.players import HIT, LINK, MAX_JOINTS, DrawnPose, HitPlan, Inertialization, Player, PoseState
from engine import SchemaError, system
from engine.inertialization import decay_offsets


@numba.njit(cache=True)
def choose_jump(link, frame, min_frames, link_first, link_last, t_from, t_to, t_cost):
    """(from, to, next link) of the cheapest transition out of `link` that leaves at least
    min_frames to play from `frame`; if none is that far, the cheapest one, at the section's end."""
    best, best_j = np.inf, -1
    for j in range(t_cost.shape[1]):
        if t_cost[link, j] < best and t_from[link, j] >= frame + min_frames:
            best, best_j = t_cost[link, j], j
    if best_j >= 0:
        return t_from[link, best_j], t_to[link, best_j], best_j
    any_j = np.argmin(t_cost[link])
    return link_last[link], link_first[any_j], any_j


@numba.njit(cache=True)
def place(positions, frame, yaw, pivot, anchor, out):
    c, s = np.cos(np.deg2rad(yaw)), np.sin(np.deg2rad(yaw))
    for j in range(positions.shape[1]):
        x = positions[frame, j, 0] - pivot[0]
        z = positions[frame, j, 2] - pivot[2]
        out[j, 0] = c * x + s * z + anchor[0]
        out[j, 1] = positions[frame, j, 1] - pivot[1] + anchor[1]
        out[j, 2] = -s * x + c * z + anchor[2]


@numba.njit(cache=True)
def player_motion_kernel(rows_pl, rows_ps, rows_hp, rows_in, rows_dp, spot, st_frame, st_mode, st_link, st_last,
                         st_from, st_to, st_jlink, st_yaw, st_pivot, st_anchor, hp_tick, hp_first, hp_last, hp_yaw,
                         hp_pivot, hp_anchor, off, off_v, drawn, drawn_v, positions, link_first, link_last,
                         link_of_frame, t_from, t_to, t_cost, root, tick, dt, half_link, half_hit, pull,
                         min_frames):
    joints = positions.shape[1]
    raw = np.empty((joints, 3))
    nxt = np.empty((joints, 3))
    for i in range(rows_ps.shape[0]):
        ps, hp, it, dp = rows_ps[i], rows_hp[i], rows_in[i], rows_dp[i]
        switched = False
        if hp_tick[hp] == tick:  # the queued hit section starts now
            st_frame[ps], st_mode[ps], st_link[ps], st_last[ps] = hp_first[hp], HIT, -1, hp_last[hp]
            st_yaw[ps] = hp_yaw[hp]
            st_pivot[ps] = hp_pivot[hp]
            st_anchor[ps] = hp_anchor[hp]
            hp_tick[hp] = -1
            switched = True
        elif st_mode[ps] == LINK and st_frame[ps] == st_from[ps]:  # take the transition S_T
            here = drawn[dp, root]
            pl = rows_pl[i]
            st_frame[ps], st_link[ps] = st_to[ps], st_jlink[ps]
            st_last[ps] = link_last[st_link[ps]]
            st_pivot[ps, 0], st_pivot[ps, 1], st_pivot[ps, 2] = (positions[st_frame[ps], root, 0], 0.0,
                                                                  positions[st_frame[ps], root, 2])
            st_anchor[ps, 0] = here[0] + (spot[pl, 0] - here[0]) * pull
            st_anchor[ps, 1] = 0.0
            st_anchor[ps, 2] = here[2] + (spot[pl, 1] - here[2]) * pull
            switched = True
        else:
            st_frame[ps] += 1
            if st_mode[ps] == HIT and st_frame[ps] > st_last[ps]:
                k = link_of_frame[st_frame[ps]] if st_frame[ps] < link_of_frame.shape[0] else -1
                if k >= 0:  # the hit runs on into the link section after it
                    st_mode[ps], st_link[ps], st_last[ps] = LINK, k, link_last[k]
                else:  # a hit at a clip's end: continue from the first link section
                    st_mode[ps], st_link[ps] = LINK, 0
                    st_frame[ps], st_last[ps] = link_first[0], link_last[0]
                    switched = True
        if st_mode[ps] == LINK and (switched or st_frame[ps] == link_first[st_link[ps]] or st_from[ps] < st_frame[ps]):
            st_from[ps], st_to[ps], st_jlink[ps] = choose_jump(st_link[ps], st_frame[ps], min_frames, link_first,
                                                               link_last, t_from, t_to, t_cost)
        f = st_frame[ps]
        place(positions, f, st_yaw[ps], st_pivot[ps], st_anchor[ps], raw)
        if switched:  # the old pose, carried on one tick, minus the new: the offset to decay
            place(positions, min(f + 1, positions.shape[0] - 1), st_yaw[ps], st_pivot[ps], st_anchor[ps], nxt)
            for j in range(joints):
                for a in range(3):
                    off[it, j, a] = drawn[dp, j, a] + drawn_v[dp, j, a] * dt - raw[j, a]
                    off_v[it, j, a] = drawn_v[dp, j, a] - (nxt[j, a] - raw[j, a]) / dt
        decay_offsets(off[it, :joints], off_v[it, :joints], half_hit if st_mode[ps] == HIT else half_link, dt)
        for j in range(joints):
            for a in range(3):
                shown = raw[j, a] + off[it, j, a]
                drawn_v[dp, j, a] = (shown - drawn[dp, j, a]) / dt
                drawn[dp, j, a] = shown


class MotionTables:
    """The database arrays the motion kernel reads, prepared once (a resource, not state)."""

    def __init__(self, db, playback):
        if len(db.joint_names) > MAX_JOINTS:
            raise SchemaError(f"the skeleton has {len(db.joint_names)} joints; players hold at most {MAX_JOINTS}")
        self.db = db
        self.playback = playback
        self.positions = np.ascontiguousarray(db.positions)
        self.link_first = db.link_first.astype(np.int64)
        self.link_last = db.link_last.astype(np.int64)
        self.link_of_frame = np.full(db.positions.shape[0], -1, np.int64)
        for k, (a, b) in enumerate(zip(self.link_first, self.link_last)):
            self.link_of_frame[a:b + 1] = k
        self.root = int(np.flatnonzero(db.skeleton_parents < 0)[0])


@system(reads=(Player,), writes=(PoseState, HitPlan, Inertialization, DrawnPose))
def player_motion(ctx):
    t: MotionTables = ctx.resource("motion_tables")
    pb = t.playback
    q = ctx.query(Player, PoseState, HitPlan, Inertialization, DrawnPose)
    if not len(q):
        return
    col = ctx.column
    player_motion_kernel(
        q.rows[Player], q.rows[PoseState], q.rows[HitPlan], q.rows[Inertialization], q.rows[DrawnPose],
        col(Player, "spot"), *(col(PoseState, f) for f in (
            "frame", "mode", "link", "segment_last", "jump_from", "jump_to", "jump_link", "yaw", "pivot", "anchor")),
        *(col(HitPlan, f) for f in ("start_tick", "first", "last", "yaw", "pivot", "anchor")),
        col(Inertialization, "offset"), col(Inertialization, "velocity"), col(DrawnPose, "joints"),
        col(DrawnPose, "velocity"), t.positions, t.link_first, t.link_last, t.link_of_frame,
        t.db.T_from, t.db.T_to, t.db.T_cost, t.root, ctx.tick, ctx.dt, pb.blend_half_life,
        pb.hit_blend_half_life, pb.spot_pull, pb.min_link_frames_played)
