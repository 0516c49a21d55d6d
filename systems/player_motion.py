"""Motion phase: every player plays one more frame of the motion database.

A player in a link section S_L plays on until the frame of its chosen transition S_T (of
the precomputed ones that leave it at least `min_link_frames_played` to play, the
cheapest by D_p, where it takes the player and where it lands a planted foot:
transitions.choose_jump) and jumps there, the new frame placed on the feet held down; a
hit section S_H queued in HitPlan starts on its tick (its lift, if any, then KickLift's,
kick_warp's to play); a hit section runs on into the link
section that follows it in its clip. Every jump adds the pose difference as an offset
that a critically damped spring decays (engine.inertialization), so no joint jumps.

Steering moves the body only where the feet allow (FootTables.grounded: the clip's toes
on the ground, or a toe the blend holds down): freely in the flight phase of a step, with
a foot down by at most adjust_ratio of the clip's own root move, and over a held foot
only while its lock stays within max_gap (feet_allow); a turn pivots about the planted
foot (both feet down: slowly, about their midpoint). A player with no hit to go to is
moved back towards its spot (at return_speed), and farther than home_distance turns to
walk back. While a hit is queued, a player in a link section moves (at `approach_speed`)
towards where the hit is entered: the hit may be entered early, through its clip's
lead-in (up to early_entry_frames before it, each frame drawn on the tick that keeps the
contact on its tick: entry_frame; how far back it goes is found once a plan,
lead_in_reach), as soon as the player is within entry_turn of how the lead-in faces then
and so near where it has the root that the way there, spread over the run-up left, is at
most entry_rate a frame. Until twice face_hit_seconds before the hit's start, a player
farther than home_distance from there turns to walk there (at walk_turn_rate, and steered
only as much as a planted foot allows: a run's fastest frames would pop), and one near it
faces as the lead-in does once it can be entered soon; otherwise it faces where the ball
comes from, and face_hit_seconds before the start as the hit starts (turns at
`turn_rate`). The hit then starts where the player is, and the way left to where the plan
put it is spread over the run-up by the feet's slack (FootTables.slack), complete on the
contact frame, so the contact stays exact without the body sliding over planted feet.

No played root is farther than spot_radius from its spot, except between a run-up's
contact frame and the plan (which keeps run-ups run_up_margin inside it); a body carried
out over a planted foot is turned back about that foot before it is moved.

Placement: a database frame's joints p are drawn at R(yaw) (p - pivot) + anchor, the
same placement as MotionDatabase.placed(), so a planned hit meets the ball where planned.

Blending positions lets bones stretch a little while an offset decays: the pose shown
(DrawnPose.joints) has every bone put back to its rest length along the blended direction;
the pose played (DrawnPose.played), which the blends start from, is kept as blended.
"""

from functools import partial

import numba
import numpy as np

from components.players import HIT, LINK, DrawnPose, FootLock, HitPlan, Inertialization, KickLift, Player, PoseState
from engine.ecs import system
from engine.ecs.jit import chunk, kernel, parallel_kernel, row_kernel
from engine.motion.foot_ik import FootTables, move_ankle
from engine.motion.inertialization import inertialize_transition, inertialize_update
from engine.motion.kinematics import keep_bone_lengths
from engine.motion.motion_tables import MotionTables
from engine.motion.placement import heading_of, place, root_at, turn_xz, wrap_degrees
from engine.motion.transitions import choose_jump, nearest_link_frame


@row_kernel
def player_motion_kernel(player, pose_state, hit_plan, kick_lift, inertialization, drawn_pose, foot_lock, tables,
                         feet, params, tick, dt, rows):
    """One frame more for every player of `rows` (its rows of PLAYED). The component
    arguments are each component's columns in declared order (SystemContext.columns),
    `tables` is MotionTables.kernel_tables, `feet` FootTables.feet_tables and `params` the
    playback numbers (_params); each is unpacked by name first."""
    rows_pl, rows_ps, rows_hp, rows_kl, rows_in, rows_dp, rows_fl = rows
    _, spot, _ = player
    frame, mode, link, segment_last, jump_from, jump_to, jump_link, yaw, pivot, anchor, correction, corrected_by, \
        contact = pose_state
    (hp_start_tick, hp_first, hp_last, hp_contact, hp_facing, hp_watch, hp_yaw, hp_pivot, hp_anchor,
     hp_lift, hp_lift_leg, hp_lift_from_tick, hp_lift_peak_tick, hp_lift_to_tick, hp_lead_in) = hit_plan
    kl_height, kl_leg, kl_from_tick, kl_peak_tick, kl_to_tick = kick_lift
    offset, offset_velocity = inertialization
    shown_joints, played, played_velocity = drawn_pose
    lock_target, _, locked = foot_lock   # last tick's locks (foot_lock runs after this system)
    (positions, facings, link_first, link_last, link_of_frame, t_from, t_to, t_cost, feat_pos, feat_vel, w_p, w_v,
     fallback_to, fallback_link, end_to, end_link, parents, bone_lengths, root, ahead, clip_first, link_room) = tables
    grounded, planted, legs, moves_with_ankle, slack = feet
    toes = legs[:, 3]
    (half_link, half_hit, return_speed, min_frames, turn_rate, approach_speed, spot_radius, face_hit_ticks,
     adjust_ratio, planted_turn_rate, home_distance, max_reach, goal_weight, max_gap,
     contact_height, foot_weight, early_entry_frames, entry_rate, entry_turn, walk_turn_rate,
     correction_lead, correction_min) = params
    joints = positions.shape[1]
    raw = np.empty((joints, 3))
    down = np.empty(2, np.bool_)
    feet_down = np.ones(2, np.bool_)   # steering as if a foot were planted
    for i in range(rows_ps.shape[0]):
        pl, ps, hp, kl, it, dp, fl = rows_pl[i], rows_ps[i], rows_hp[i], rows_kl[i], rows_in[i], rows_dp[i], rows_fl[i]
        switched = False
        entry, entry_open = hp_first[hp], False   # a queued hit's frame to enter now (entry_open) or to wait at
        if mode[ps] == LINK and hp_start_tick[hp] > tick and (kl_height[kl] == 0.0 or tick > kl_to_tick[kl]):
            # (never while the last hit's leg still comes down: its lift would be cut off)
            if hp_lead_in[hp] < 0:   # once a plan: what it hangs on holds until the hit starts or the rally re-plans
                hp_lead_in[hp] = lead_in_reach(positions, clip_first, hp_first[hp], early_entry_frames, hp_yaw[hp],
                                               hp_pivot[hp], hp_anchor[hp], spot[pl, 0], spot[pl, 1], spot_radius, root)
            entry, entry_open = entry_frame(hp_lead_in[hp], hp_first[hp], hp_start_tick[hp] - tick)
        ex, ez = 0.0, 0.0   # where the queued hit's entry has the root (the way to go)
        if hp_start_tick[hp] >= 0:
            ex, ez = root_at(positions, entry, hp_yaw[hp], hp_pivot[hp], hp_anchor[hp], root)
        if mode[ps] == LINK and hp_start_tick[hp] > tick:
            turn = wrap_degrees(yaw[ps] + heading_of(facings, frame[ps]) - hp_yaw[hp] - heading_of(facings, entry))
            run_up = entry_rate * (hp_contact[hp] - entry)   # the correction that run-up spreads thin enough
            if entry_open and (played[dp, root, 0] - ex) ** 2 + (played[dp, root, 2] - ez) ** 2 <= run_up ** 2 \
                    and abs(turn) <= entry_turn:   # near where and as the hit's lead-in has it now: enter it early
                hp_first[hp], hp_start_tick[hp] = entry, tick
        if hp_start_tick[hp] == tick:  # the queued hit section starts now
            frame[ps], mode[ps], link[ps], segment_last[ps] = hp_first[hp], HIT, -1, hp_last[hp]
            yaw[ps] = hp_yaw[hp]
            pivot[ps] = hp_pivot[hp]
            anchor[ps] = hp_anchor[hp]
            # The run-up starts where the player is; the way to where the plan put it is
            # spread over the run-up by the feet's slack, complete on the contact frame.
            px, pz = root_at(positions, hp_first[hp], yaw[ps], pivot[ps], anchor[ps], root)
            correction[ps, 0], correction[ps, 2] = px - played[dp, root, 0], pz - played[dp, root, 2]
            anchor[ps, 0] -= correction[ps, 0]
            anchor[ps, 2] -= correction[ps, 2]
            contact[ps] = corrected_by[ps] = hp_contact[hp]
            if hp_contact[hp] - correction_lead - hp_first[hp] >= correction_min:
                corrected_by[ps] = hp_contact[hp] - correction_lead
            kl_height[kl], kl_leg[kl] = hp_lift[hp], hp_lift_leg[hp]   # its lift is now the one played
            kl_from_tick[kl], kl_peak_tick[kl], kl_to_tick[kl] = hp_lift_from_tick[hp], hp_lift_peak_tick[hp], hp_lift_to_tick[hp]
            hp_start_tick[hp], hp_lead_in[hp] = -1, -1
            switched = True
        elif mode[ps] == LINK and frame[ps] == jump_from[ps]:  # take the transition S_T
            jump(ps, jump_to[ps], jump_link[ps], frame, link, segment_last, yaw, pivot, anchor, positions,
                 facings, link_last, played[dp, root], root, locked[fl] & planted[jump_to[ps]], lock_target[fl], toes)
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
                        to, k = nearest_link_frame(frame[ps] - 1, -1, link_room, link_first, link_last, feat_pos,
                                                   feat_vel, w_p, w_v)
                    frame[ps] -= 1
                    mode[ps] = LINK
                    jump(ps, to, k, frame, link, segment_last, yaw, pivot, anchor, positions, facings,
                         link_last, played[dp, root], root, locked[fl] & planted[to], lock_target[fl], toes)
                    switched = True
        if mode[ps] == LINK and (switched or frame[ps] == link_first[link[ps]] or jump_from[ps] < frame[ps]):
            if hp_start_tick[hp] >= 0:  # towards where the queued hit is entered, else home
                goal = (ex, ez, 0.0, goal_weight)
            else:
                goal = (spot[pl, 0], spot[pl, 1], home_distance, goal_weight)
            jump_from[ps], jump_to[ps], jump_link[ps] = choose_jump(
                link[ps], frame[ps], min_frames, link_last, t_from, t_to, t_cost, fallback_to, fallback_link,
                (positions, facings, ahead, root, yaw[ps], pivot[ps], anchor[ps]), goal, (planted, toes, foot_weight))
        f = frame[ps]
        if mode[ps] == HIT and 0 <= corrected_by[ps] and not switched:
            spread_correction(anchor, correction, ps, slack, f, corrected_by[ps])
            if f >= corrected_by[ps]:
                corrected_by[ps] = -1
        elif mode[ps] == LINK:
            corrected_by[ps] = -1
        yaw_before, ax_before, az_before = yaw[ps], anchor[ps, 0], anchor[ps, 2]
        held_feet = (locked[fl], lock_target[fl], played[dp], toes, max_gap)
        for foot in range(2):  # on the ground in the clip, or as played (a blend can hold a lifted foot down)
            down[foot] = grounded[f, foot] or played[dp, toes[foot], 1] < contact_height
        if mode[ps] == LINK and hp_start_tick[hp] >= 0:
            # the ball, then the hit: face where it comes from, and face_hit_ticks before the
            # hit as it starts; earlier than twice that, farther than home_distance from where
            # the hit is entered, turn to walk there, and near it face as the lead-in does
            # there from face_hit_ticks before it can be entered
            opens_in = 0 if entry_open else hp_start_tick[hp] - tick - (hp_first[hp] - entry)
            x, z = root_at(positions, f, yaw[ps], pivot[ps], anchor[ps], root)
            rate, walking = turn_rate, False
            if hp_start_tick[hp] - tick <= face_hit_ticks:
                facing = hp_facing[hp]
            elif hp_start_tick[hp] - tick <= 2 * face_hit_ticks:
                facing = hp_watch[hp]
            elif (ex - x) ** 2 + (ez - z) ** 2 > home_distance ** 2:
                facing = np.rad2deg(np.arctan2(ex - x, ez - z))
                rate = walk_turn_rate   # a walk or run there is turned gently and not pushed as
                walking = True          # a flight phase may be (its fastest frames would pop)
            elif opens_in <= face_hit_ticks:
                facing = hp_yaw[hp] + heading_of(facings, entry)
            else:
                facing = hp_watch[hp]
            turn_on_feet(yaw, anchor, ps, positions, facings, f, pivot[ps], facing, rate * dt,
                         planted_turn_rate * dt, grounded[f], toes, root)
            approach(anchor, ps, positions, f, yaw[ps], pivot[ps], ex, ez,
                     steer_step(positions, f, feet_down if walking else down, approach_speed * dt, adjust_ratio,
                                root), root, held_feet)
        elif mode[ps] == LINK:
            x, z = root_at(positions, f, yaw[ps], pivot[ps], anchor[ps], root)
            if (spot[pl, 0] - x) ** 2 + (spot[pl, 1] - z) ** 2 > home_distance ** 2:  # walk back, not slide back
                turn_on_feet(yaw, anchor, ps, positions, facings, f, pivot[ps],
                             np.rad2deg(np.arctan2(spot[pl, 0] - x, spot[pl, 1] - z)), turn_rate * dt,
                             planted_turn_rate * dt, grounded[f], toes, root)
            approach(anchor, ps, positions, f, yaw[ps], pivot[ps], spot[pl, 0], spot[pl, 1],
                     steer_step(positions, f, down, return_speed * dt, adjust_ratio, root), root, held_feet)
        place(positions, f, yaw[ps], pivot[ps], anchor[ps], raw)
        if switched:  # the old pose carried on one tick is the source; the new frame and the next, the destination
            # ... moving as it will be shown: the clip's next frame with this tick's steering
            # once more (else the blend would carry the steering on top of the steering)
            nxt = np.empty((joints, 3))
            steered = anchor[ps].copy()
            steered[0] += anchor[ps, 0] - ax_before
            steered[2] += anchor[ps, 2] - az_before
            place(positions, min(f + 1, positions.shape[0] - 1), 2.0 * yaw[ps] - yaw_before, pivot[ps], steered, nxt)
            inertialize_transition(offset[it, :joints], offset_velocity[it, :joints],
                                   played[dp, :joints] + played_velocity[dp, :joints] * dt,
                                   played_velocity[dp, :joints], raw, (nxt - raw) / dt)
        else:  # a new offset is already this tick's: decaying it too would advance the old motion twice
            inertialize_update(offset[it, :joints], offset_velocity[it, :joints],
                               half_hit if mode[ps] == HIT else half_link, dt)
        for j in range(joints):
            for a in range(3):
                blended = raw[j, a] + offset[it, j, a]
                played_velocity[dp, j, a] = (blended - played[dp, j, a]) / dt
                played[dp, j, a] = blended
        # Held within the spot radius (as played, blend included), but never on or just before a
        # contact: in a run-up being corrected what the hold moves is taken off the correction
        # left, so the contact frame still lands where planned. Out of a run-up, a body carried
        # past the radius over a held foot is first turned back about it (at turn_rate): moving
        # it would drag the foot.
        correcting = mode[ps] == HIT and 0 <= corrected_by[ps] and f < corrected_by[ps]
        if mode[ps] == LINK or f > contact[ps] or correcting:
            if not correcting:
                pivot_within(played[dp, :joints], anchor, yaw, ps, spot[pl, 0], spot[pl, 1], spot_radius,
                             turn_rate * dt, locked[fl], lock_target[fl], root)
            mx, mz = keep_within(played[dp, :joints], anchor[ps], spot[pl, 0], spot[pl, 1], spot_radius, root)
            if correcting:
                correction[ps, 0] -= mx
                correction[ps, 2] -= mz
        # What is shown: the root where it is played, every bone at its rest length from it
        # (systems after this one may adjust it further).
        shown_joints[dp, root] = played[dp, root]
        keep_bone_lengths(shown_joints[dp], played[dp], parents, bone_lengths)
        # ... except the feet: re-lengthening from the root down adds up every bone's error at
        # the toes (over 10 cm mid-blend, a foot dragged through the sand), so each foot goes
        # back where the blend has its toe, the leg bending to reach it.
        for foot in range(2):
            toe = legs[foot, 3]
            move_ankle(shown_joints[dp], legs[foot], moves_with_ankle[foot], played[dp, toe, 0] - shown_joints[dp, toe, 0],
                       played[dp, toe, 1] - shown_joints[dp, toe, 1], played[dp, toe, 2] - shown_joints[dp, toe, 2],
                       max_reach)


@kernel
def jump(ps, to, to_link, frame, link, segment_last, yaw, pivot, anchor, positions, facings, link_last, here, root,
         held, lock_target, toes):
    """Land on frame `to` of link section `to_link`: keep the world facing (D_p matches poses
    in their own root frames) and place the new frame where the feet are: a foot held on
    the ground that the new frame has planted too lands on its lock (both such feet: their
    midpoint on the locks' midpoint), so the inertialization blends the body over a foot that
    stays, not the foot over the ground; with no such foot, the new root goes where the
    player is."""
    yaw[ps] += heading_of(facings, frame[ps]) - heading_of(facings, to)
    frame[ps], link[ps], segment_last[ps] = to, to_link, link_last[to_link]
    pivot[ps, 0], pivot[ps, 1], pivot[ps, 2] = positions[to, root, 0], 0.0, positions[to, root, 2]
    anchor[ps, 0], anchor[ps, 1], anchor[ps, 2] = here[0], 0.0, here[2]
    n = 0
    gx, gz = 0.0, 0.0
    for foot in range(2):
        if held[foot]:
            tx, tz = root_at(positions, to, yaw[ps], pivot[ps], anchor[ps], toes[foot])
            gx += lock_target[foot, 0] - tx
            gz += lock_target[foot, 2] - tz
            n += 1
    if n:
        anchor[ps, 0] += gx / n
        anchor[ps, 2] += gz / n


@kernel
def steer_step(positions, frame, down, full_step, adjust_ratio, root):
    """The most the body may be moved this tick: the whole steering step in the flight
    phase of a step (no foot planted), else adjust_ratio of the clip's own root move, so a
    planted foot is never dragged faster than the motion itself moves."""
    if not (down[0] or down[1]):
        return full_step
    nxt = min(frame + 1, positions.shape[0] - 1)
    dx, dz = positions[nxt, root, 0] - positions[frame, root, 0], positions[nxt, root, 2] - positions[frame, root, 2]
    return min(full_step, adjust_ratio * np.sqrt(dx * dx + dz * dz))


@kernel
def spread_correction(anchor, correction, ps, slack, frame, last):
    """Move the placement by this frame's share of the correction left: the frame's slack
    over the slack left up to `last`, so the whole of it is applied on frame `last`."""
    left = slack[last] - slack[frame - 1]
    share = 1.0 if left <= 0.0 or frame >= last else (slack[frame] - slack[frame - 1]) / left
    for a in (0, 2):
        move = correction[ps, a] * share
        anchor[ps, a] += move
        correction[ps, a] -= move


@kernel
def turn_on_feet(yaw, anchor, ps, positions, facings, frame, pivot, target, max_step, planted_step, down, toes, root):
    """Turn the played clip towards the world facing `target` (the clip's facing at `frame`,
    turned by yaw, is the current one) about what holds the body: the planted foot (which
    then stays exactly where it is), both feet's midpoint at planted_step when both are
    planted, else the root; by at most max_step degrees."""
    now = yaw[ps] + heading_of(facings, frame)
    gap = wrap_degrees(target - now)
    limit = planted_step if down[0] and down[1] else max_step
    step = min(max(gap, -limit), limit)
    if step == 0.0:
        return
    if down[0] and down[1]:
        lx, lz = root_at(positions, frame, yaw[ps], pivot, anchor[ps], toes[0])
        rx, rz = root_at(positions, frame, yaw[ps], pivot, anchor[ps], toes[1])
        cx, cz = 0.5 * (lx + rx), 0.5 * (lz + rz)
    elif down[0] or down[1]:
        cx, cz = root_at(positions, frame, yaw[ps], pivot, anchor[ps], toes[0] if down[0] else toes[1])
    else:
        cx, cz = root_at(positions, frame, yaw[ps], pivot, anchor[ps], root)
    c2, s2 = np.cos(np.deg2rad(step)), np.sin(np.deg2rad(step))
    ax, az = anchor[ps, 0] - cx, anchor[ps, 2] - cz
    anchor[ps, 0], anchor[ps, 2] = cx + c2 * ax + s2 * az, cz - s2 * ax + c2 * az
    yaw[ps] += step


@kernel
def approach(anchor, ps, positions, frame, yaw, pivot, tx, tz, max_step, root, held_feet):
    """Move the played clip by at most max_step so its root comes towards (tx, tz), as far
    as the held feet allow (feet_allow)."""
    x, z = root_at(positions, frame, yaw, pivot, anchor[ps], root)
    dx, dz = tx - x, tz - z
    d = np.sqrt(dx * dx + dz * dz)
    if d > max_step:
        dx, dz = dx * max_step / d, dz * max_step / d
    k = feet_allow(dx, dz, held_feet)
    anchor[ps, 0] += k * dx
    anchor[ps, 2] += k * dz


@kernel
def lead_in_reach(positions, clip_first, first, max_early, yaw, pivot, anchor, sx, sz, radius, root):
    """How far back a hit queued to start on frame `first` may be entered: the first frame of
    its lead-in (the frames of its clip before `first`, at most max_early), back to where its
    root, as the plan places it, leaves `radius` of the spot (sx, sz)."""
    c, s = np.cos(np.deg2rad(yaw)), np.sin(np.deg2rad(yaw))   # root_at's placement, its angle taken once
    earliest = first
    while earliest - 1 >= max(clip_first[first], first - max_early):
        x, z = turn_xz(positions[earliest - 1, root, 0] - pivot[0], positions[earliest - 1, root, 2] - pivot[2], c, s)
        if (x + anchor[0] - sx) ** 2 + (z + anchor[2] - sz) ** 2 > radius * radius:
            break   # the lead-in leaves the spot here
        earliest -= 1
    return earliest


@kernel
def entry_frame(reach, first, lead):
    """Where a hit queued to start on frame `first` in `lead` ticks may be entered: (frame,
    open). Its lead-in (back to frame `reach`: lead_in_reach) may be played from the frame
    that keeps the contact on its tick, first - lead (open); when that is earlier than the
    lead-in goes, the lead-in's first frame, to wait at (not open)."""
    on_time = first - lead
    return (on_time, True) if on_time >= reach else (reach, False)


@kernel
def keep_within(pose, anchor, sx, sz, radius, root):
    """Move a played pose (and its placement's anchor) so its root is at most `radius` from
    the spot (sx, sz): the clip's own root motion stops at the edge (it walks on the spot
    there). Returns the move (x, z)."""
    dx, dz = pose[root, 0] - sx, pose[root, 2] - sz
    d = np.sqrt(dx * dx + dz * dz)
    if d <= radius:
        return 0.0, 0.0
    mx, mz = -dx * (1.0 - radius / d), -dz * (1.0 - radius / d)
    anchor[0] += mx
    anchor[2] += mz
    for j in range(pose.shape[0]):
        pose[j, 0] += mx
        pose[j, 2] += mz
    return mx, mz


@kernel
def pivot_within(pose, anchor, yaw, ps, sx, sz, radius, max_turn, held, lock_target, root):
    """Turn a played pose (and its placement) about its held feet (one: its lock; both:
    their midpoint) by at most max_turn degrees, as little as brings its root to at most
    `radius` from the spot (sx, sz), so a body carried out over a planted foot comes back
    without dragging it. Nothing when no foot is held or turning does not bring it nearer."""
    n = 0
    cx, cz = 0.0, 0.0
    for foot in range(2):
        if held[foot]:
            cx += lock_target[foot, 0]
            cz += lock_target[foot, 2]
            n += 1
    if n == 0:
        return
    cx, cz = cx / n, cz / n
    rx, rz = pose[root, 0] - cx, pose[root, 2] - cz
    now = (pose[root, 0] - sx) ** 2 + (pose[root, 2] - sz) ** 2
    if now <= radius * radius:
        return
    best, best_d = 0.0, now
    for k in range(1, 9):  # the smallest turn (in eighths of max_turn, either way) that is enough
        for sign in (-1.0, 1.0):
            turn = sign * max_turn * k / 8.0
            c, s = np.cos(np.deg2rad(turn)), np.sin(np.deg2rad(turn))
            d = (cx + c * rx + s * rz - sx) ** 2 + (cz - s * rx + c * rz - sz) ** 2
            if d < best_d:
                best, best_d = turn, d
        if best_d <= radius * radius:
            break
    if best == 0.0:
        return
    c, s = np.cos(np.deg2rad(best)), np.sin(np.deg2rad(best))
    for j in range(pose.shape[0]):
        x, z = pose[j, 0] - cx, pose[j, 2] - cz
        pose[j, 0], pose[j, 2] = cx + c * x + s * z, cz - s * x + c * z
    ax, az = anchor[ps, 0] - cx, anchor[ps, 2] - cz
    anchor[ps, 0], anchor[ps, 2] = cx + c * ax + s * az, cz - s * ax + c * az
    yaw[ps] += best


@kernel
def feet_allow(mx, mz, held_feet):
    """The share (1, 1/2, 1/4 or 0) of a body move (mx, mz) the held feet allow: the foot lock
    keeps a held foot where it was put, so moving the body moves the played foot away from
    its lock, and the leg bends to bridge the gap; a move may leave each held foot's gap at
    most max_gap (or no wider than it is). held_feet: (held (2,), lock targets (2, 3), the
    played pose, toe rows, max_gap)."""
    held, lock_target, pose, toes, max_gap = held_feet
    k = 1.0
    for foot in range(2):
        if not held[foot]:
            continue
        gx, gz = lock_target[foot, 0] - pose[toes[foot], 0], lock_target[foot, 2] - pose[toes[foot], 2]
        limit = max(max_gap * max_gap, gx * gx + gz * gz)
        while k > 0.0 and (gx - k * mx) ** 2 + (gz - k * mz) ** 2 > limit:
            k = 0.0 if k < 0.3 else 0.5 * k
    return k


PLAYED = (Player, PoseState, HitPlan, KickLift, Inertialization, DrawnPose, FootLock)   # the kernel's rows, in order


@parallel_kernel
def player_motion_in_chunks(chunks, player, pose_state, hit_plan, kick_lift, inertialization, drawn_pose, foot_lock,
                            tables, feet, params, tick, dt, rows):
    """player_motion_kernel on every core, over `chunks` shares of the rows (ctx.row_chunks)."""
    for c in numba.prange(chunks):
        lo, hi = chunk(c, chunks, rows[0].shape[0])
        player_motion_kernel(player, pose_state, hit_plan, kick_lift, inertialization, drawn_pose, foot_lock, tables,
                             feet, params, tick, dt, (rows[0][lo:hi], rows[1][lo:hi], rows[2][lo:hi], rows[3][lo:hi],
                                                      rows[4][lo:hi], rows[5][lo:hi], rows[6][lo:hi]))


@system(reads=(Player, FootLock), writes=(PoseState, HitPlan, KickLift, Inertialization, DrawnPose),
        resources=(MotionTables, FootTables), per_row=PLAYED)
def player_motion(ctx, rows):
    run = ctx.cached("kernel", lambda: _bound_kernel(ctx))
    if ctx.row_chunks:
        player_motion_in_chunks(ctx.row_chunks, *run.args, ctx.tick, ctx.dt, rows)
    else:
        run(ctx.tick, ctx.dt, rows)


def _bound_kernel(ctx):
    """The kernel with every argument but the tick's and the rows bound: the same until a
    structural change."""
    t, feet = ctx.resource(MotionTables), ctx.resource(FootTables)
    return partial(player_motion_kernel, ctx.columns(Player), ctx.columns(PoseState), ctx.columns(HitPlan),
                   ctx.columns(KickLift), ctx.columns(Inertialization), ctx.columns(DrawnPose), ctx.columns(FootLock),
                   t.kernel_tables, feet.feet_tables, _params(t.playback, feet, ctx.dt))


def _params(pb, feet: FootTables, dt: float) -> tuple:
    """The playback numbers the kernel unpacks, in its order."""
    return (pb.blend_half_life, pb.hit_blend_half_life, pb.return_speed, pb.min_link_frames_played, pb.turn_rate,
            pb.approach_speed, pb.spot_radius, int(round(pb.face_hit_seconds / dt)), feet.params.adjust_ratio,
            pb.planted_turn_rate, pb.home_distance, feet.params.max_reach, pb.goal_weight,
            feet.params.max_gap, feet.params.contact_height, pb.foot_weight, pb.early_entry_frames, pb.entry_rate,
            pb.entry_turn, pb.walk_turn_rate, pb.correction_lead_frames, pb.correction_min_frames)
