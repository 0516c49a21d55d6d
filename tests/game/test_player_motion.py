"""Players playing the motion database: transitions, inertialization, spots, queued hits."""

import numpy as np
import pytest

from components.players import HIT, LINK, MAX_JOINTS, DrawnPose, HitPlan, PoseState
from engine.ecs import Schedule, World
from engine.motion import motion_db
from engine.motion.foot_ik import FootTables
from engine.motion.motion_tables import MotionTables
from game.config import load_engine, load_motions
from game.players import player_components
from systems.player_motion import entry_frame, lead_in_reach, player_motion

SPOTS = [(-4.0, -2.0), (-4.0, 2.0), (4.0, -2.0), (4.0, 2.0), (-8.0, 0.0), (8.0, 0.0)]


@pytest.fixture(scope="module")
def tables():
    spec = load_motions()
    db = motion_db.build(spec)
    tables = MotionTables(db, spec.playback, spec.transition, MAX_JOINTS)
    tables.feet = FootTables(db, spec.foot_lock, float(db.clips.fps[0]))  # the players plugin's other resource
    return tables


def six_players(tables, seed=0):
    world = World(seed=seed)
    world.insert_resource(tables)
    world.insert_resource(tables.feet)
    world.insert_resource(load_engine().cores)
    ids = [world.spawn(player_components(tables, tables.feet, i % 2, np.array(s), 90.0 if s[0] < 0 else -90.0))
           for i, s in enumerate(SPOTS)]
    return world, ids, Schedule(("motion",)).add("motion", player_motion).bind(world)



def test_a_section_s_end_never_hands_a_player_to_another_section_s_end(tables):
    """Each searched landing (from a link section's last frame, or a hit's at its clip's end)
    leaves a link's least play plus one transition window, so a transition can follow it.
    With 12 frames, two link tails just before two kicks (10_02_toss_mirror 39-51 and
    10_01_mirror 542-554) handed an idle player back and forth for 2,000 ticks, both feet
    off the sand."""
    spec = load_motions()
    room = tables.link_room
    assert room == spec.playback.min_link_frames_played + spec.transition.window_frames
    landings = list(zip(tables.fallback_to, tables.fallback_link))
    landings += [(to, k) for to, k in zip(tables.end_to, tables.end_link) if to >= 0]
    for to, k in landings:
        assert tables.link_first[k] <= to and tables.link_last[k] - to + 1 >= room, (to, k)

def test_ten_thousand_ticks_without_a_jump_a_nan_or_a_walk_off(tables):
    db = tables.db
    joints = len(db.joint_names)
    # The most each joint moves in one frame inside the clips' link sections.
    link_step = np.zeros(joints)
    for a, b in zip(db.links.first, db.links.last):
        step = np.linalg.norm(np.diff(db.positions[a:b + 1], axis=0), axis=2).max(axis=0)
        link_step = np.maximum(link_step, step)
    world, ids, bound = six_players(tables)
    spots = np.array(SPOTS)
    prev = world.column(DrawnPose.joints)[:, :joints].copy()
    worst = np.zeros(joints)
    farthest = 0.0
    jumps = 0
    last_link = world.column(PoseState.link).copy()
    for _ in range(10_000):
        bound.run_tick()
        now = world.column(DrawnPose.joints)[:, :joints]
        assert np.all(np.isfinite(now))
        worst = np.maximum(worst, np.linalg.norm(now - prev, axis=2).max(axis=0))
        farthest = max(farthest, float(np.hypot(now[:, tables.root, 0] - spots[:, 0],
                                                now[:, tables.root, 2] - spots[:, 1]).max()))
        jumps += int(np.sum(world.column(PoseState.link) != last_link))
        last_link = world.column(PoseState.link).copy()
        prev = now.copy()
    assert jumps > 100  # the players really do take transitions
    assert np.all(worst <= 1.5 * link_step), db.joint_names[int(np.argmax(worst / link_step))]
    assert farthest <= tables.playback.spot_radius + 1e-9   # (held at the edge exactly, to rounding)


def test_a_queued_hit_meets_its_planned_contact_point(tables):
    db = tables.db
    world, ids, bound = six_players(tables)
    for _ in range(50):
        bound.run_tick()
    hit = int(np.flatnonzero(db.hits.clip == db.clip_names.index("10_03"))[0])
    clip = int(db.hits.clip[hit])
    facing, stand = 60.0, (-4.0, -2.0)
    window = db.hit_window(hit, facing, stand)  # what the planner uses
    sb_first = int(db.hits.S_B_first[hit])
    root_ground = db.positions[sb_first, tables.root] * np.array([1, 0, 1])
    first = max(int(db.clip_start[clip]), int(db.hits.first[hit]) - tables.playback.hit_pre_roll_frames)
    yaw = facing - float(db.clips.forward_yaw[clip])
    start = world.tick + 10
    contact = int(db.hits.F_S[hit])  # the frame the planner would launch from
    world.insert(ids[0], HitPlan, start_tick=start, first=first, last=int(db.hits.last[hit]), contact=contact,
                 yaw=yaw, facing=yaw + float(np.rad2deg(np.arctan2(*db.facing[first]))), pivot=root_ground,
                 anchor=(stand[0], 0.0, stand[1]))
    arrive = start + (contact - first)
    while world.tick <= arrive:
        bound.run_tick()
        if world.tick == start + 1:
            assert world.get(ids[0], PoseState.mode) == HIT
    toe = world.get(ids[0], DrawnPose.joints)[int(db.hits.bone[hit])]
    assert np.linalg.norm(toe - window.positions[contact - sb_first]) < 0.02
    for _ in range(int(db.hits.last[hit]) - contact + 2):
        bound.run_tick()
    assert world.get(ids[0], PoseState.mode) == LINK


def test_a_long_run_up_is_corrected_before_the_ball_comes_near_a_short_one_on_its_contact(tables):
    """Where a queued hit starts off its planned stand, the way there is spread over the run-up:
    complete correction_lead_frames before the contact when the run-up leaves
    correction_min_frames for it (the body is then where the planner foresaw it while the
    ball comes near), else on the contact. Either way the contact lands where planned."""
    db, pb = tables.db, tables.playback
    hit = int(np.flatnonzero(db.hits.clip == db.clip_names.index("10_03"))[0])
    clip = int(db.hits.clip[hit])
    contact = int(db.hits.F_S[hit])
    sb_first = int(db.hits.S_B_first[hit])
    root_ground = db.positions[sb_first, tables.root] * np.array([1, 0, 1])
    facing, stand = 60.0, (-4.3, -1.7)   # 40 cm off where the player stands
    yaw = facing - float(db.clips.forward_yaw[clip])
    short = max(int(db.clip_start[clip]), int(db.hits.first[hit]) - pb.hit_pre_roll_frames)
    assert pb.correction_lead_frames > 0
    long = contact - pb.correction_lead_frames - pb.correction_min_frames
    assert long >= int(db.clip_start[clip]) and contact - pb.correction_lead_frames - short < pb.correction_min_frames
    window = db.hit_window(hit, facing, stand)
    for first, corrected_by in ((long, contact - pb.correction_lead_frames), (short, contact)):
        world, ids, bound = six_players(tables)
        for _ in range(50):
            bound.run_tick()
        start = world.tick + 10
        world.insert(ids[0], HitPlan, start_tick=start, first=first, last=int(db.hits.last[hit]), contact=contact,
                     yaw=yaw, facing=yaw + float(np.rad2deg(np.arctan2(*db.facing[first]))), pivot=root_ground,
                     anchor=(stand[0], 0.0, stand[1]))
        while world.tick <= start:
            bound.run_tick()
        assert world.get(ids[0], PoseState.corrected_by) == corrected_by
        assert np.hypot(*world.get(ids[0], PoseState.correction)[[0, 2]]) > 0.1   # there is a way to go
        while world.get(ids[0], PoseState.frame) < corrected_by:
            bound.run_tick()
        assert np.allclose(world.get(ids[0], PoseState.correction), 0.0)          # all of it gone by then
        while world.get(ids[0], PoseState.frame) < contact:
            bound.run_tick()
        toe = world.get(ids[0], DrawnPose.joints)[int(db.hits.bone[hit])]
        assert np.linalg.norm(toe - window.positions[contact - sb_first]) < 0.02


def test_players_are_deterministic(tables):
    hashes = []
    for _ in range(2):
        world, _, bound = six_players(tables, seed=3)
        for _ in range(600):
            bound.run_tick()
        hashes.append(world.state_hash())
    assert hashes[0] == hashes[1]


def test_the_shown_skeleton_keeps_its_bone_lengths():
    """Blends stretch the played pose a little; the shown one stays rigid (player_motion puts
    its bones back to length, and foot_lock's leg IK keeps thigh and shin lengths)."""
    from components.players import DrawnPose
    from game.match import DEFAULT_USER_MOTION, Match
    from game.user_motion import load_user_motion

    match = Match(seed=2)
    load_user_motion(match.inputs, DEFAULT_USER_MOTION, match.spec, 1.0 / match.world.dt)
    bones = match.world.resource(MotionTables)
    child = np.flatnonzero(bones.parents >= 0)
    n = bones.parents.shape[0]
    worst_shown = worst_played = 0.0
    for _ in range(900):
        match.step()
        for field in ("joints", "played"):
            pose = match.world.column(getattr(DrawnPose, field))[:, :n]
            length = np.linalg.norm(pose[:, child] - pose[:, bones.parents[child]], axis=2)
            miss = float(np.abs(length - bones.bone_lengths[child]).max())
            if field == "joints":
                worst_shown = max(worst_shown, miss)
            else:
                worst_played = max(worst_played, miss)
    assert worst_played > 0.002          # what the blends do to the played pose
    assert worst_shown < 1e-9


def _lead_in_plan(tables, world, player, hit, k, offset):
    """HitPlan keyword fields for `hit` placed so its lead-in's frame k before the run-up
    start has the player's root (moved by `offset`, m) and facing now, starting k ticks
    after the next one."""
    db = tables.db
    clip = int(db.hits.clip[hit])
    first = max(int(db.clip_start[clip]), int(db.hits.first[hit]) - tables.playback.hit_pre_roll_frames)
    frame = int(world.get(player, PoseState.frame))
    facing_now = float(world.get(player, PoseState.yaw)) + float(np.rad2deg(np.arctan2(*db.facing[frame])))
    entry = first - k
    yaw = facing_now - float(np.rad2deg(np.arctan2(*db.facing[entry])))
    here = world.get(player, DrawnPose.played)[tables.root] * np.array([1.0, 0.0, 1.0]) + offset
    return dict(start_tick=world.tick + k, first=first, last=int(db.hits.last[hit]), contact=int(db.hits.F_S[hit]),
                yaw=yaw, facing=yaw + float(np.rad2deg(np.arctan2(*db.facing[first]))),
                pivot=db.positions[entry, tables.root] * np.array([1.0, 0.0, 1.0]), anchor=here), entry


def test_a_player_where_a_queued_hits_lead_in_is_enters_it_early(tables):
    db = tables.db
    hit = int(np.flatnonzero(db.hits.clip == db.clip_names.index("10_03"))[0])
    for offset, early in ((np.zeros(3), True), (np.array([2.0, 0.0, 0.0]), False)):   # (2 m: too far to spread)
        world, ids, bound = six_players(tables)
        for _ in range(50):
            bound.run_tick()
        plan, entry = _lead_in_plan(tables, world, ids[0], hit, 20, offset)
        world.insert(ids[0], HitPlan, **plan)
        bound.run_tick()
        assert (world.get(ids[0], PoseState.mode) == HIT) == early
        if early:   # on the frame that keeps the contact on its tick, with next to nothing to correct
            assert world.get(ids[0], PoseState.frame) == entry
            left = plan["contact"] - entry
            assert np.hypot(*world.get(ids[0], PoseState.correction)[[0, 2]]) < tables.playback.entry_rate * left


def test_entry_frame_is_the_lead_in_frame_that_keeps_the_contact_on_its_tick():
    positions = np.zeros((100, 1, 3))
    positions[:, 0, 0] = np.arange(100) * 0.01      # a root walking 1 cm a frame along x
    clip_first = np.repeat([0, 40], [40, 60])       # two clips: frames 0-39 and 40-99
    no_turn = (0.0, np.zeros(3), np.zeros(3))
    def entry(lead, max_early=35, radius=10.0):
        return entry_frame(lead_in_reach(positions, clip_first, 70, max_early, *no_turn, 0.7, 0.0, radius, 0), 70, lead)
    assert entry(10) == (60, True)                  # 10 ticks early: frame 60 keeps frame 70 on its tick
    assert entry(45) == (40, False)                 # max_early 35 would allow 35 ... but the clip starts at 40
    assert entry(45, max_early=20) == (50, False)   # at most 20 frames early: wait at frame 50
    # a spot 8.5 cm around x = 0.7: frame 62 (8 cm from it) is the earliest root inside
    assert entry(5, radius=0.085) == (65, True)
    assert entry(10, radius=0.085) == (62, False)
    # how far back the lead-in goes does not hang on the lead: found once, it gives each tick's entry
    assert lead_in_reach(positions, clip_first, 70, 35, *no_turn, 0.7, 0.0, 0.085, 0) == 62
    assert [entry(lead, radius=0.085) for lead in (1, 8, 9)] == [(69, True), (62, True), (62, False)]


def test_a_player_far_from_where_its_hit_is_entered_turns_to_walk_there(tables):
    db = tables.db
    hit = int(np.flatnonzero(db.hits.clip == db.clip_names.index("10_03"))[0])
    gaps = []
    for queued in (True, False):   # the same world with and without the hit queued
        world, ids, bound = six_players(tables)
        for _ in range(50):
            bound.run_tick()
        # its lead-in placed 1.2 m to the player's side (inside its spot), the hit 3 s off
        plan, _ = _lead_in_plan(tables, world, ids[0], hit, 360, np.array([0.0, 0.0, 1.2]))
        if queued:
            world.insert(ids[0], HitPlan, **plan)
        for _ in range(150):
            bound.run_tick()
        reach = lead_in_reach(tables.positions, tables.clip_first, plan["first"], tables.playback.early_entry_frames,
                              plan["yaw"], plan["pivot"], plan["anchor"], SPOTS[0][0], SPOTS[0][1],
                              tables.playback.spot_radius, tables.root)
        waits_at, _ = entry_frame(reach, plan["first"], plan["start_tick"] - world.tick)
        c, s = np.cos(np.deg2rad(plan["yaw"])), np.sin(np.deg2rad(plan["yaw"]))
        d = tables.positions[waits_at, tables.root] - plan["pivot"]
        target = np.array([c * d[0] + s * d[2], -s * d[0] + c * d[2]]) + plan["anchor"][[0, 2]]
        here = world.get(ids[0], DrawnPose.played)[tables.root][[0, 2]]
        frame = int(world.get(ids[0], PoseState.frame))
        facing = float(world.get(ids[0], PoseState.yaw)) + float(np.rad2deg(np.arctan2(*db.facing[frame])))
        way = float(np.rad2deg(np.arctan2(*(target - here))))
        gaps.append(abs((facing - way + 180.0) % 360.0 - 180.0))
    assert gaps[0] < 25.0 < gaps[1], gaps      # it faces its way there; left alone, it does not
