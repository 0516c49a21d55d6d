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

import numpy as np

from components.players import HIT, LINK, DrawnPose, HitPlan, Inertialization, Player, PoseState
from engine.ecs import system
from engine.ecs.jit import kernel
from engine.motion.inertialization import inertialize_transition, inertialize_update
from engine.motion.kinematics import keep_bone_lengths
from engine.motion.motion_tables import MotionTables
from engine.motion.placement import heading_of, place, root_at, wrap_degrees
from engine.motion.transitions import choose_jump, nearest_link_frame


@kernel
def player_motion_kernel(rows, player, pose_state, hit_plan, inertialization, drawn_pose, tables, params, tick, dt):
    """One frame more for every player. The component arguments are each component's columns
    in declared order (SystemContext.columns), `tables` is MotionTables.kernel_tables and
    `params` the playback numbers (_params); each is unpacked by name first."""
    rows_pl, rows_ps, rows_hp, rows_in, rows_dp = rows
    _, spot, _ = player
    frame, mode, link, segment_last, jump_from, jump_to, jump_link, yaw, pivot, anchor = pose_state
    hp_start_tick, hp_first, hp_last, hp_free_from, hp_facing, hp_watch, hp_yaw, hp_pivot, hp_anchor = hit_plan
    offset, offset_velocity = inertialization
    shown_joints, played, played_velocity = drawn_pose
    (positions, facings, link_first, link_last, link_of_frame, t_from, t_to, t_cost, feat_pos, feat_vel, w_p, w_v,
     fallback_to, fallback_link, end_to, end_link, parents, bone_lengths, root) = tables
    (half_link, half_hit, return_speed, min_frames, turn_rate, approach_speed, spot_radius, face_hit_ticks) = params
    joints = positions.shape[1]
    raw = np.empty((joints, 3))
    for i in range(rows_ps.shape[0]):
        ps, hp, it, dp = rows_ps[i], rows_hp[i], rows_in[i], rows_dp[i]
        switched = False
        if hp_start_tick[hp] == tick:  # the queued hit section starts now
            frame[ps], mode[ps], link[ps], segment_last[ps] = hp_first[hp], HIT, -1, hp_last[hp]
            yaw[ps] = hp_yaw[hp]
            pivot[ps] = hp_pivot[hp]
            anchor[ps] = hp_anchor[hp]
            hp_start_tick[hp] = -1
            switched = True
        elif mode[ps] == LINK and frame[ps] == jump_from[ps]:  # take the transition S_T
            jump(ps, jump_to[ps], jump_link[ps], frame, link, segment_last, yaw, pivot, anchor, positions,
                 facings, link_last, played[dp, root], root)
            switched = True
        else:
            frame[ps] += 1
            if mode[ps] == HIT and frame[ps] > segment_last[ps]:
                k = link_of_frame[frame[ps]] if frame[ps] < link_of_frame.shape[0] else -1
                if k >= 0:  # the hit runs on into the link section after it
                    mode[ps], link[ps], segment_last[ps] = LINK, k, link_last[k]
                else:  # a hit at its clip's end: on to the nearest link frame, by D_p
                    to, k = end_to[frame[ps] - 1], end_link[frame[ps] - 1]
                    if to < 0:  # a segment that ends on no hit's last frame: search now
                        to, k = nearest_link_frame(frame[ps] - 1, -1, link_first, link_last, feat_pos, feat_vel,
                                                   w_p, w_v)
                    frame[ps] -= 1
                    mode[ps] = LINK
                    jump(ps, to, k, frame, link, segment_last, yaw, pivot, anchor, positions, facings,
                         link_last, played[dp, root], root)
                    switched = True
        if mode[ps] == LINK and (switched or frame[ps] == link_first[link[ps]] or jump_from[ps] < frame[ps]):
            jump_from[ps], jump_to[ps], jump_link[ps] = choose_jump(link[ps], frame[ps], min_frames, link_last,
                                                                    t_from, t_to, t_cost, fallback_to, fallback_link)
        f = frame[ps]
        pl = rows_pl[i]
        if mode[ps] == LINK and hp_start_tick[hp] >= 0:
            # the ball, then the hit: face where it comes from until face_hit_ticks before the hit
            facing = hp_facing[hp] if hp_start_tick[hp] - tick <= face_hit_ticks else hp_watch[hp]
            turn_towards(yaw, anchor, ps, positions, facings, f, pivot[ps], facing, turn_rate * dt, root)
            tx, tz = root_at(positions, hp_first[hp], hp_yaw[hp], hp_pivot[hp], hp_anchor[hp], root)
            approach(anchor, ps, positions, f, yaw[ps], pivot[ps], tx, tz, approach_speed * dt, root)
        elif mode[ps] == LINK:
            approach(anchor, ps, positions, f, yaw[ps], pivot[ps], spot[pl, 0], spot[pl, 1], return_speed * dt,
                     root)
        if mode[ps] == LINK or f > hp_free_from[hp]:  # held within the spot radius, but never before a contact
            keep_within(anchor, ps, positions, f, yaw[ps], pivot[ps], spot[pl, 0], spot[pl, 1], spot_radius, root)
        place(positions, f, yaw[ps], pivot[ps], anchor[ps], raw)
        if switched:  # the old pose carried on one tick is the source; the new frame and the next, the destination
            nxt = np.empty((joints, 3))
            place(positions, min(f + 1, positions.shape[0] - 1), yaw[ps], pivot[ps], anchor[ps], nxt)
            inertialize_transition(offset[it, :joints], offset_velocity[it, :joints],
                                   played[dp, :joints] + played_velocity[dp, :joints] * dt,
                                   played_velocity[dp, :joints], raw, (nxt - raw) / dt)
        inertialize_update(offset[it, :joints], offset_velocity[it, :joints], half_hit if mode[ps] == HIT else half_link,
                           dt)
        for j in range(joints):
            for a in range(3):
                blended = raw[j, a] + offset[it, j, a]
                played_velocity[dp, j, a] = (blended - played[dp, j, a]) / dt
                played[dp, j, a] = blended
        # What is shown: the root where it is played, every bone at its rest length from it
        # (systems after this one may adjust it further).
        shown_joints[dp, root] = played[dp, root]
        keep_bone_lengths(shown_joints[dp], played[dp], parents, bone_lengths)


@kernel
def jump(ps, to, to_link, frame, link, segment_last, yaw, pivot, anchor, positions, facings, link_last, here, root):
    """Land on frame `to` of link section `to_link`: keep the world facing (D_p matches poses
    in their own root frames) and put the new frame's root where the player is."""
    yaw[ps] += heading_of(facings, frame[ps]) - heading_of(facings, to)
    frame[ps], link[ps], segment_last[ps] = to, to_link, link_last[to_link]
    pivot[ps, 0], pivot[ps, 1], pivot[ps, 2] = positions[to, root, 0], 0.0, positions[to, root, 2]
    anchor[ps, 0], anchor[ps, 1], anchor[ps, 2] = here[0], 0.0, here[2]


@kernel
def turn_towards(yaw, anchor, ps, positions, facings, frame, pivot, target, max_step, root):
    """Turn the played clip about the player's root by at most max_step degrees towards the
    world facing `target` (the clip's facing at `frame`, turned by yaw, is the current one)."""
    now = yaw[ps] + heading_of(facings, frame)
    gap = wrap_degrees(target - now)
    step = min(max(gap, -max_step), max_step)
    if step == 0.0:
        return
    rx, rz = root_at(positions, frame, yaw[ps], pivot, anchor[ps], root)  # the root, where it is drawn
    c2, s2 = np.cos(np.deg2rad(step)), np.sin(np.deg2rad(step))
    ax, az = anchor[ps, 0] - rx, anchor[ps, 2] - rz
    anchor[ps, 0], anchor[ps, 2] = rx + c2 * ax + s2 * az, rz - s2 * ax + c2 * az
    yaw[ps] += step


@kernel
def approach(anchor, ps, positions, frame, yaw, pivot, tx, tz, max_step, root):
    """Move the played clip by at most max_step so its root comes towards (tx, tz)."""
    x, z = root_at(positions, frame, yaw, pivot, anchor[ps], root)
    dx, dz = tx - x, tz - z
    d = np.sqrt(dx * dx + dz * dz)
    if d > max_step:
        dx, dz = dx * max_step / d, dz * max_step / d
    anchor[ps, 0] += dx
    anchor[ps, 2] += dz


@kernel
def keep_within(anchor, ps, positions, frame, yaw, pivot, sx, sz, radius, root):
    """Move the played clip so its root is at most `radius` from the spot (sx, sz): the
    clip's own root motion stops at the edge (it walks on the spot there)."""
    x, z = root_at(positions, frame, yaw, pivot, anchor[ps], root)
    dx, dz = x - sx, z - sz
    d = np.sqrt(dx * dx + dz * dz)
    if d > radius:
        anchor[ps, 0] -= dx * (1.0 - radius / d)
        anchor[ps, 2] -= dz * (1.0 - radius / d)


@system(reads=(Player,), writes=(PoseState, HitPlan, Inertialization, DrawnPose), resources=(MotionTables,))
def player_motion(ctx):
    t = ctx.resource(MotionTables)
    q = ctx.query(Player, PoseState, HitPlan, Inertialization, DrawnPose)
    if not len(q):
        return
    rows = tuple(q.rows[c] for c in (Player, PoseState, HitPlan, Inertialization, DrawnPose))
    player_motion_kernel(rows, ctx.columns(Player), ctx.columns(PoseState), ctx.columns(HitPlan),
                         ctx.columns(Inertialization), ctx.columns(DrawnPose), t.kernel_tables, _params(t.playback, ctx.dt),
                         ctx.tick, ctx.dt)


def _params(pb, dt: float) -> tuple:
    """The playback numbers the kernel unpacks, in its order."""
    return (pb.blend_half_life, pb.hit_blend_half_life, pb.return_speed, pb.min_link_frames_played, pb.turn_rate,
            pb.approach_speed, pb.spot_radius, int(round(pb.face_hit_seconds / dt)))
