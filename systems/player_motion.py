"""Motion phase: every player plays one more frame of the motion database.

A player in a link section S_L plays on until the frame of its chosen transition S_T (the
cheapest precomputed one that leaves it at least `min_link_frames_played` to play) and
jumps there; a hit section S_H queued in HitPlan starts on its tick; a hit section runs
on into the link section that follows it in its clip. Every jump adds the pose difference
as an offset that a critically damped spring decays (engine.inertialization), so no joint
jumps. A player with no hit to go to is moved back towards its spot (at return_speed),
so the run-up in the kicks does not walk players across the court.

While a hit is queued, a player in a link section faces where the ball comes from, then,
face_hit_seconds before the hit, turns towards the facing the hit starts with (at
`turn_rate`, about its root) and moves towards where the hit's root must start (at
`approach_speed`), so the hit begins where the plan put it with little left to blend.

Placement: a database frame's joints p are drawn at R(yaw) (p - pivot) + anchor, the
same placement as MotionDatabase.placed(), so a planned hit meets the ball where planned.

Blending positions lets bones stretch a little while an offset decays: the pose shown
(DrawnPose.joints) has every bone put back to its rest length along the blended direction;
the pose played (DrawnPose.played), which the blends start from, is kept as blended.
"""

import numba
import numpy as np

from components.players import HIT, LINK, MAX_JOINTS, DrawnPose, HitPlan, Inertialization, Player, PoseState
from engine.ecs import SchemaError, system
from engine.motion.inertialization import decay_offsets
from engine.motion.kinematics import keep_bone_lengths
from engine.motion.placement import heading_of, place, root_at, wrap_degrees
from engine.motion.transitions import pose_distance


@numba.njit(cache=True)
def choose_jump(link, frame, min_frames, link_last, t_from, t_to, t_cost, fallback_to, fallback_link):
    """(from, to, next link) of the cheapest precomputed transition out of `link` that leaves
    at least min_frames to play from `frame`. If none is that far ahead, the section's own
    fallback: from its last frame to the frame of another link section nearest in D_p
    (searched once, in MotionTables)."""
    best, best_j = np.inf, -1
    for j in range(t_cost.shape[1]):
        if t_cost[link, j] < best and t_from[link, j] >= frame + min_frames:
            best, best_j = t_cost[link, j], j
    if best_j >= 0:
        return t_from[link, best_j], t_to[link, best_j], best_j
    return link_last[link], fallback_to[link], fallback_link[link]


@numba.njit(cache=True)
def nearest_link_frame(frame, exclude, link_first, link_last, feat_pos, feat_vel, w_p, w_v):
    """(frame, link) of the link-section frame nearest in D_p to `frame`, outside link `exclude`."""
    best, best_f, best_j = np.inf, link_first[0], 0
    for j in range(link_first.shape[0]):
        if j == exclude:
            continue
        for f in range(link_first[j], link_last[j] - 11):  # leave room to play before the next jump
            d = pose_distance(feat_pos, feat_vel, frame, f, w_p, w_v)
            if d < best:
                best, best_f, best_j = d, f, j
    return best_f, best_j


@numba.njit(cache=True)
def player_motion_kernel(rows_pl, rows_ps, rows_hp, rows_in, rows_dp, spot, st_frame, st_mode, st_link, st_last,
                         st_from, st_to, st_jlink, st_yaw, st_pivot, st_anchor, hp_tick, hp_first, hp_last,
                         hp_free, hp_facing, hp_watch, hp_yaw, hp_pivot, hp_anchor, off, off_v, drawn, drawn_v, shown_out,
                         positions, facings,
                         link_first, link_last, link_of_frame, t_from, t_to, t_cost, feat_pos, feat_vel, w_p, w_v,
                         fallback_to, fallback_link, end_to, end_link, parents, bone_lengths,
                         root, tick, dt, half_link, half_hit, return_speed, min_frames, turn_rate, approach_speed,
                         spot_radius, face_hit_ticks):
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
            jump(ps, st_to[ps], st_jlink[ps], st_frame, st_link, st_last, st_yaw, st_pivot, st_anchor, positions,
                 facings, link_last, drawn[dp, root], root)
            switched = True
        else:
            st_frame[ps] += 1
            if st_mode[ps] == HIT and st_frame[ps] > st_last[ps]:
                k = link_of_frame[st_frame[ps]] if st_frame[ps] < link_of_frame.shape[0] else -1
                if k >= 0:  # the hit runs on into the link section after it
                    st_mode[ps], st_link[ps], st_last[ps] = LINK, k, link_last[k]
                else:  # a hit at its clip's end: on to the nearest link frame, by D_p
                    to, k = end_to[st_frame[ps] - 1], end_link[st_frame[ps] - 1]
                    if to < 0:  # a segment that ends on no hit's last frame: search now
                        to, k = nearest_link_frame(st_frame[ps] - 1, -1, link_first, link_last, feat_pos, feat_vel,
                                                   w_p, w_v)
                    st_frame[ps] -= 1
                    st_mode[ps] = LINK
                    jump(ps, to, k, st_frame, st_link, st_last, st_yaw, st_pivot, st_anchor, positions, facings,
                         link_last, drawn[dp, root], root)
                    switched = True
        if st_mode[ps] == LINK and (switched or st_frame[ps] == link_first[st_link[ps]] or st_from[ps] < st_frame[ps]):
            st_from[ps], st_to[ps], st_jlink[ps] = choose_jump(st_link[ps], st_frame[ps], min_frames, link_last,
                                                               t_from, t_to, t_cost, fallback_to, fallback_link)
        f = st_frame[ps]
        if st_mode[ps] == LINK and hp_tick[hp] >= 0:
            facing = hp_facing[hp] if hp_tick[hp] - tick <= face_hit_ticks else hp_watch[hp]  # the ball, then the hit
            turn_towards(st_yaw, st_anchor, ps, positions, facings, f, st_pivot[ps], facing, turn_rate * dt, root)
            tx, tz = root_at(positions, hp_first[hp], hp_yaw[hp], hp_pivot[hp], hp_anchor[hp], root)
            approach(st_anchor, ps, positions, f, st_yaw[ps], st_pivot[ps], tx, tz, approach_speed * dt, root)
        elif st_mode[ps] == LINK:
            pl = rows_pl[i]
            approach(st_anchor, ps, positions, f, st_yaw[ps], st_pivot[ps], spot[pl, 0], spot[pl, 1],
                     return_speed * dt, root)
        if st_mode[ps] == LINK or f > hp_free[hp]:  # held within the spot radius, but never before a contact
            pl = rows_pl[i]
            keep_within(st_anchor, ps, positions, f, st_yaw[ps], st_pivot[ps], spot[pl, 0], spot[pl, 1], spot_radius,
                        root)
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
        # What is shown: the root where it is played, every bone at its rest length from it
        # (systems after this one may adjust it further).
        shown_out[dp, root] = drawn[dp, root]
        keep_bone_lengths(shown_out[dp], drawn[dp], parents, bone_lengths)


@numba.njit(cache=True)
def jump(ps, to, link, st_frame, st_link, st_last, st_yaw, st_pivot, st_anchor, positions, facings, link_last, here,
         root):
    """Land on frame `to` of link section `link`: keep the world facing (D_p matches poses in
    their own root frames) and put the new frame's root where the player is."""
    st_yaw[ps] += heading_of(facings, st_frame[ps]) - heading_of(facings, to)
    st_frame[ps], st_link[ps], st_last[ps] = to, link, link_last[link]
    st_pivot[ps, 0], st_pivot[ps, 1], st_pivot[ps, 2] = positions[to, root, 0], 0.0, positions[to, root, 2]
    st_anchor[ps, 0], st_anchor[ps, 1], st_anchor[ps, 2] = here[0], 0.0, here[2]


@numba.njit(cache=True)
def turn_towards(st_yaw, st_anchor, ps, positions, facings, frame, pivot, target, max_step, root):
    """Turn the played clip about the player's root by at most max_step degrees towards the
    world facing `target` (the clip's facing at `frame`, turned by yaw, is the current one)."""
    now = st_yaw[ps] + heading_of(facings, frame)
    gap = wrap_degrees(target - now)
    step = min(max(gap, -max_step), max_step)
    if step == 0.0:
        return
    rx, rz = root_at(positions, frame, st_yaw[ps], pivot, st_anchor[ps], root)  # the root, where it is drawn
    c2, s2 = np.cos(np.deg2rad(step)), np.sin(np.deg2rad(step))
    ax, az = st_anchor[ps, 0] - rx, st_anchor[ps, 2] - rz
    st_anchor[ps, 0], st_anchor[ps, 2] = rx + c2 * ax + s2 * az, rz - s2 * ax + c2 * az
    st_yaw[ps] += step


@numba.njit(cache=True)
def approach(st_anchor, ps, positions, frame, yaw, pivot, tx, tz, max_step, root):
    """Move the played clip by at most max_step so its root comes towards (tx, tz)."""
    x, z = root_at(positions, frame, yaw, pivot, st_anchor[ps], root)
    dx, dz = tx - x, tz - z
    d = np.sqrt(dx * dx + dz * dz)
    if d > max_step:
        dx, dz = dx * max_step / d, dz * max_step / d
    st_anchor[ps, 0] += dx
    st_anchor[ps, 2] += dz


@numba.njit(cache=True)
def keep_within(st_anchor, ps, positions, frame, yaw, pivot, sx, sz, radius, root):
    """Move the played clip so its root is at most `radius` from the spot (sx, sz): the
    clip's own root motion stops at the edge (it walks on the spot there)."""
    x, z = root_at(positions, frame, yaw, pivot, st_anchor[ps], root)
    dx, dz = x - sx, z - sz
    d = np.sqrt(dx * dx + dz * dz)
    if d > radius:
        st_anchor[ps, 0] -= dx * (1.0 - radius / d)
        st_anchor[ps, 2] -= dz * (1.0 - radius / d)


class MotionTables:
    """The database arrays the motion kernel reads, prepared once (a resource, not state)."""

    def __init__(self, db, playback, weights):
        if len(db.joint_names) > MAX_JOINTS:
            raise SchemaError(f"the skeleton has {len(db.joint_names)} joints; players hold at most {MAX_JOINTS}")
        self.db = db
        self.playback = playback
        self.weights = weights  # D_p's, for transitions found at run time
        self.positions = np.ascontiguousarray(db.positions)
        self.facings = np.ascontiguousarray(db.facing)
        self.link_first = db.link_first.astype(np.int64)
        self.link_last = db.link_last.astype(np.int64)
        self.link_of_frame = np.full(db.positions.shape[0], -1, np.int64)
        for k, (a, b) in enumerate(zip(self.link_first, self.link_last)):
            self.link_of_frame[a:b + 1] = k
        self.root = int(np.flatnonzero(db.skeleton_parents < 0)[0])
        self.parents = db.skeleton_parents.astype(np.int64)
        child = np.flatnonzero(self.parents >= 0)
        self.bone_lengths = np.zeros(self.parents.shape[0])  # any frame of the rigid clips gives them
        self.bone_lengths[child] = np.linalg.norm(db.positions[0, child] - db.positions[0, self.parents[child]], axis=1)
        # The motion-matching searches the kernel would otherwise run mid-game (each a scan of
        # every link frame by D_p), done once: from each link section's last frame, and from
        # the last frame of each hit that ends its clip.
        w_p, w_v = weights.position_weight, weights.velocity_weight
        searches = [nearest_link_frame(int(last), k, self.link_first, self.link_last, db.feat_pos, db.feat_vel,
                                       w_p, w_v) for k, last in enumerate(self.link_last)]
        self.fallback_to = np.array([to for to, _ in searches], np.int64)
        self.fallback_link = np.array([j for _, j in searches], np.int64)
        frames = db.positions.shape[0]
        self.end_to = np.full(frames, -1, np.int64)
        self.end_link = np.full(frames, -1, np.int64)
        for last in np.unique(db.hit_last).tolist():
            if last + 1 >= frames or self.link_of_frame[last + 1] < 0:
                self.end_to[last], self.end_link[last] = nearest_link_frame(
                    int(last), -1, self.link_first, self.link_last, db.feat_pos, db.feat_vel, w_p, w_v)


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
        *(col(HitPlan, f) for f in ("start_tick", "first", "last", "free_from", "facing", "watch", "yaw", "pivot",
                                    "anchor")),
        col(Inertialization, "offset"), col(Inertialization, "velocity"), col(DrawnPose, "played"),
        col(DrawnPose, "velocity"), col(DrawnPose, "joints"), t.positions, t.facings, t.link_first, t.link_last, t.link_of_frame,
        t.db.T_from, t.db.T_to, t.db.T_cost, t.db.feat_pos, t.db.feat_vel, t.weights.position_weight,
        t.weights.velocity_weight, t.fallback_to, t.fallback_link, t.end_to, t.end_link, t.parents, t.bone_lengths,
        t.root, ctx.tick, ctx.dt, pb.blend_half_life,
        pb.hit_blend_half_life, pb.return_speed, pb.min_link_frames_played, pb.turn_rate, pb.approach_speed,
        pb.spot_radius, int(round(pb.face_hit_seconds / ctx.dt)))
