"""A whole rally on the real data: contacts, timing, smooth poses, the ball never loose."""

import numpy as np
import pytest

from components.ball import Ball
from components.body import Position
from components.passes import PendingPass
from components.players import LINK, DrawnPose, Player, PoseState
from engine.motion.foot_ik import FootTables
from game.match import DEFAULT_USER_MOTION, Match
from game.user_motion import load_user_motion


@pytest.fixture(scope="module")
def long_rally():
    match = Match(seed=7)
    load_user_motion(match.inputs, DEFAULT_USER_MOTION, match.spec, 1.0 / match.world.dt)
    db = match.db
    joints = len(db.joint_names)
    link_step = np.zeros(joints)
    for a, b in zip(db.links.first, db.links.last):
        link_step = np.maximum(link_step, np.linalg.norm(np.diff(db.positions[a:b + 1], axis=0), axis=2).max(axis=0))
    w = match.world
    prev = w.column(DrawnPose.joints)[:, :joints].copy()
    prev_frame = w.column(PoseState.frame).copy()
    worst = np.zeros(joints)
    loose = []
    finite = True
    feet = w.resource(FootTables)
    toes = feet.legs[:, 3]
    slide = {"joints": [], "played": []}   # planted toes' speeds: as shown, and as the motion played them
    spots = w.column(Player.spot).copy()
    root = match.db.joint_names.index("Hips")
    stray = {"link": 0.0, "any": 0.0}      # the farthest a root got from its spot
    before = {k: w.column(getattr(DrawnPose, k))[:, :joints].copy() for k in slide}
    for _ in range(10_000):
        match.step()
        now = w.column(DrawnPose.joints)[:, :joints]
        frame_now = w.column(PoseState.frame)
        planted = feet.planted[frame_now] & feet.planted[prev_frame]
        away = np.linalg.norm(w.column(DrawnPose.played)[:, root][:, [0, 2]] - spots, axis=1)
        stray["any"] = max(stray["any"], float(away.max()))
        in_link = w.column(PoseState.mode) == LINK
        if in_link.any():
            stray["link"] = max(stray["link"], float(away[in_link].max()))
        for k in slide:
            pose = w.column(getattr(DrawnPose, k))[:, :joints]
            speed = np.linalg.norm((pose[:, toes] - before[k][:, toes])[..., [0, 2]], axis=2) / w.dt
            slide[k] += speed[planted].tolist()
            before[k] = pose.copy()
        frame, mode = w.column(PoseState.frame), w.column(PoseState.mode)
        finite &= bool(np.all(np.isfinite(now))) and bool(np.all(np.isfinite(w.column(Position.value))))
        # At a transition (the frame does not just advance) or in link motion; inside a hit the
        # clip's own kick is played, with its own (faster) limbs.
        checked = (frame != prev_frame + 1) | (mode == LINK)
        if checked.any():
            step = np.linalg.norm(now - prev, axis=2)[checked].max(axis=0)
            worst = np.maximum(worst, step)
        prev, prev_frame = now.copy(), frame.copy()
        in_flight = bool(w.get(match.ball, Ball.in_flight))
        held = any(t > w.tick - 1 for t in w.column(PendingPass.launch_tick).tolist())
        lying = bool(w.get(match.ball, Ball.dead))   # a winner, down until the next serve
        if not (in_flight or held or lying):
            loose.append(w.tick)
    return match, worst, link_step, loose, finite, {k: np.array(v) for k, v in slide.items()}, stray


def test_every_pass_meets_its_receiver(long_rally):
    match = long_rally[0]
    arrived = [p for p in match.passes if p["contact_error"] is not None]
    assert len(arrived) >= 20   # (24 in these 10,000 ticks; at least 25 before the planner checked bodies)
    assert max(abs(p["contact_error"]) for p in arrived) <= 0.02          # within 2 cm of the hit bone
    assert all(p["hit_frame_error"] == 0 for p in arrived)                # its hit frame, on the arrival tick
    assert all(p["arrived_tick"] == p["arrival_tick"] for p in arrived)
    assert {p["class"] for p in arrived} == {"toss", "pass", "attack"}    # the tactics use every class
    assert {p["foot"] for p in arrived} == {"left", "right"}


def test_the_users_kicks_pick_the_clips_of_the_users_player(long_rally):
    match = long_rally[0]
    user_passes = [p for p in match.passes if p["D_m"] is not None]
    assert len(user_passes) >= 2
    assert all(p["passer"] == match.sport.user_player for p in user_passes)
    kicked = {k["clip"] for k in match.user_kicks}
    assert {p["clip"] for p in user_passes} <= kicked


def test_ten_thousand_ticks_of_smooth_poses_and_a_ball_that_is_never_loose(long_rally):
    match, worst, link_step, loose, finite = long_rally[:5]
    assert finite
    assert np.all(worst <= 1.5 * link_step), match.db.joint_names[int(np.argmax(worst / link_step))]
    assert loose == []


def test_winners_score_for_the_attacking_side_who_then_serve(long_rally):
    match = long_rally[0]
    teams = [p.team for p in match.sport.players]
    winners = [p for p in match.passes if p["point_to"] is not None]
    assert winners, "no attack was a winner in 10,000 ticks"
    score, rallies = match.score()
    assert rallies == len(winners)
    assert score == [sum(p["point_to"] == t for p in winners) for t in (0, 1)]
    for w in winners:
        assert w["class"] == "attack" and w["point_to"] == teams[w["passer"]] != teams[w["receiver"]]
        assert w["contact_error"] is None                        # nobody played it
        after = [p for p in match.passes if p["launch_tick"] > w["arrival_tick"]]
        if after:                                                # the next serve is the scorers'
            assert teams[after[0]["passer"]] == w["point_to"]
            assert after[0]["launch_tick"] >= w["arrival_tick"] + match.sport.rally.restart_delay_seconds * 120


def test_planted_feet_stay_put(long_rally):
    """Where the clip has a foot planted, the foot shown hardly moves, although the motion
    played (steered to keep players on their spots and turned to their hits) drags it."""
    slide = long_rally[5]
    shown, played = slide["joints"], slide["played"]
    assert shown.shape[0] > 10_000
    assert np.median(played) > 0.1                       # what the locks have to hold against (steering over a
                                                         # planted foot is bounded by adjust_ratio and max_gap now)
    assert np.median(shown) < 0.05                       # m/s: a planted foot is still
    assert np.percentile(shown, 75) < 0.6 * np.percentile(played, 75)


def test_players_keep_to_their_spots(long_rally):
    """No root ever farther than spot_radius from its home spot: between hits, through a
    hit's run-up (the planner moves the stand) and after the contact (held)."""
    match, stray = long_rally[0], long_rally[6]
    radius = match.spec.playback.spot_radius
    assert stray["link"] <= radius + 1e-6
    assert stray["any"] <= radius + 1e-6


def test_a_receiver_watches_the_ball_come_then_turns_to_its_kick():
    from components.players import HitPlan
    from engine.motion.placement import yaw_degrees
    from engine.motion.pose_features import facing_from_hips

    match = Match(seed=3)
    load_user_motion(match.inputs, DEFAULT_USER_MOTION, match.spec, 1.0 / match.world.dt)
    w, db = match.world, match.db
    lh, rh = db.joint_names.index("LeftUpLeg"), db.joint_names.index("RightUpLeg")
    lead = int(round(match.spec.playback.face_hit_seconds / w.dt))
    gap = lambda a, b: abs((a - b + 180.0) % 360.0 - 180.0)  # noqa: E731
    watched, turned, apart = [], [], []
    for _ in range(8000):   # about 30 hits: a median of fewer swings with the few big turns a rally happens to need
        match.step()
        for e in match.players:
            start = int(w.get(e, HitPlan.start_tick))
            if start < 0:
                continue
            pose = w.get(e, DrawnPose.joints)
            yaw = float(yaw_degrees(facing_from_hips(pose[lh][None], pose[rh][None])[0]))
            if start - w.tick == lead + 1 and w.get(e, HitPlan.watch) != w.get(e, HitPlan.facing):
                watched.append(gap(yaw, float(w.get(e, HitPlan.watch))))
                apart.append(gap(float(w.get(e, HitPlan.watch)), float(w.get(e, HitPlan.facing))))
            if start - w.tick == 1:
                turned.append(gap(yaw, float(w.get(e, HitPlan.facing))))
    assert len(watched) >= 5 and len(turned) >= 5
    assert np.median(apart) > 30.0            # the ball comes from elsewhere than the kick goes
    assert np.median(watched) < 20.0          # facing the player the ball comes from ...
    assert np.median(turned) < 20.0           # ... then the way its own kick starts


def test_a_queued_hits_kept_lead_in_is_always_the_one_of_the_plan_queued_now():
    """player_motion finds a queued hit's lead-in once (HitPlan.lead_in) and keeps it; the
    rally queues new plans over old ones, and a hit that starts lets its plan go: on every
    tick of a match, a kept lead-in is what lead_in_reach finds for the plan as it stands."""
    from components.players import HitPlan
    from engine.motion.motion_tables import MotionTables
    from systems.player_motion import lead_in_reach

    match = Match(seed=3)
    load_user_motion(match.inputs, DEFAULT_USER_MOTION, match.spec, 1.0 / match.world.dt)
    w = match.world
    t = w.resource(MotionTables)
    kept = found = 0
    for _ in range(3000):
        match.step()
        for e in match.players:
            lead_in = int(w.get(e, HitPlan.lead_in))
            if int(w.get(e, HitPlan.start_tick)) < 0:
                assert lead_in == -1      # no plan queued: nothing kept
                continue
            if lead_in < 0:
                continue                  # not looked for yet (a plan queued this tick, or a lift still coming down)
            kept += 1
            spot = w.get(e, Player.spot)
            found += lead_in == lead_in_reach(t.positions, t.clip_first, int(w.get(e, HitPlan.first)),
                                              t.playback.early_entry_frames, float(w.get(e, HitPlan.yaw)),
                                              w.get(e, HitPlan.pivot), w.get(e, HitPlan.anchor), float(spot[0]),
                                              float(spot[1]), t.playback.spot_radius, t.root)
    assert kept > 1000 and found == kept


def test_a_plan_queued_over_another_lets_the_old_ones_lead_in_go():
    from components.players import HitPlan
    from components.rally import PlayerNumber
    from engine.ecs.schedule import SystemContext
    from engine.motion.motion_tables import MotionTables
    from systems.player_motion import lead_in_reach
    from systems.rally import _Match, _Players, _queue_hit, rally

    match = Match(seed=3)
    load_user_motion(match.inputs, DEFAULT_USER_MOTION, match.spec, 1.0 / match.world.dt)
    w = match.world
    t = w.resource(MotionTables)

    def waiting():   # players on a hit queued some way off whose lead-in is kept
        return [e for e in match.players if w.get(e, HitPlan.start_tick) > w.tick + 60 and w.get(e, HitPlan.lead_in) >= 0]

    while not waiting():
        match.step()
    e = waiting()[0]
    ctx = SystemContext(w, rally)   # the rally's own view of the world, as it queues a receiver's hit
    m = _Match(ctx, _Players(ctx), int(w.get(e, PlayerNumber.match)))
    hit = 0
    _queue_hit(ctx, m, int(w.get(e, PlayerNumber.number)), hit, 30.0, m.ground(int(w.get(e, PlayerNumber.number))) +
               np.array([0.3, 0.0, 0.0]), w.tick + 200, int(match.db.hits.S_B_first[hit]))
    assert w.get(e, HitPlan.lead_in) == -1    # the old plan's is let go ...
    match.step()
    spot = w.get(e, Player.spot)              # ... and the new plan's found
    assert w.get(e, HitPlan.lead_in) == lead_in_reach(
        t.positions, t.clip_first, int(w.get(e, HitPlan.first)), t.playback.early_entry_frames,
        float(w.get(e, HitPlan.yaw)), w.get(e, HitPlan.pivot), w.get(e, HitPlan.anchor), float(spot[0]), float(spot[1]),
        t.playback.spot_radius, t.root)


def test_a_winner_is_aimed_beside_the_receiver_not_through_it():
    from systems.rally import _beside

    body = np.array([1.0, 0.0, 2.0])
    foot = np.array([1.3, 0.4, 2.4])                       # 0.5 m out from the root on the ground plane
    aimed = _beside(body, foot, 1.0)
    assert np.allclose(aimed, [1.3 + 0.6, 0.4, 2.4 + 0.8])  # a metre further out, at the same height
    assert np.allclose(_beside(body, body + [0.0, 0.5, 0.0], 1.0), body + [1.0, 0.5, 0.0])   # straight above: +x


def test_a_winner_lies_where_it_lands_until_the_next_serve():
    """After a winner passes its receiver the ball comes down once and lies on the sand
    (out of flight, still) until the next serve takes it, instead of bouncing on among the
    players."""
    from components.ball import BallBounced

    match = Match(seed=7)
    w = match.world
    radius = match.sport.physics.radius
    track, bounces = [], []
    while not any(p["point_to"] is not None and p.get("arrived_tick", 1 << 30) + 1.0 * 120 < w.tick
                  for p in match.passes):
        assert w.tick < 20_000, "no winner"
        match.step()
        track.append((w.tick, w.get(match.ball, Position.value).copy(), bool(w.get(match.ball, Ball.in_flight))))
        bounces += w.events(BallBounced).current()["tick"].tolist()
    winner = next(p for p in match.passes if p["point_to"] is not None)
    after = [(t, p, f) for t, p, f in track if t > winner["arrival_tick"] and t < winner["arrival_tick"] + 1.4 * 120]
    lying = [k for k, (_, _, f) in enumerate(after) if not f]
    assert lying and lying == list(range(lying[0], len(after)))     # down once, then out of flight for good
    rest = np.array([p for _, p, _ in after[lying[0]:]])
    assert np.allclose(rest, rest[0]) and rest[0][1] == pytest.approx(radius)
    assert len([t for t in bounces if winner["arrival_tick"] <= t <= after[-1][0]]) == 1


def test_an_attack_no_reception_meets_clear_of_the_receiver_is_a_winner(monkeypatch):
    """When every flight the planner tries would take the ball through somebody (the body
    check made to say so), an attack becomes a winner, aimed beside the receiver (who lets
    it pass); in the paper's scenes, which have no winners, every pass is still played."""
    import systems.rally as rally
    from game.config import DATA_DIR

    real = rally._clearest

    def through_somebody(ctx, m, sides, launch, found, request):
        gap, flight = real(ctx, m, sides, launch, found, request)
        return (gap if sides[2] == -1 else -0.05), flight   # (sides[2]: the receiver; -1 for a winner)

    monkeypatch.setattr(rally, "_clearest", through_somebody)
    for sport, winners in ((None, True), (DATA_DIR / "sports" / "paper_six.toml", False)):
        match = Match(seed=7, sport_file=sport)
        match.run(4000)
        teams = [p.team for p in match.sport.players]
        arrivals = {p["arrival_tick"] for p in match.passes}
        attacks = [p for p in match.passes if p["launch_tick"] in arrivals   # not the serves (planned unchecked)
                   and teams[p["passer"]] != teams[p["receiver"]] and "arrived_tick" in p]
        assert len(attacks) >= 3
        assert all((p["point_to"] == teams[p["passer"]]) if winners else p["contact_error"] is not None
                   for p in attacks), sport


def test_a_pass_that_cannot_be_passed_on_is_still_met_and_the_serve_waits_for_it(monkeypatch):
    """When no flight on from the receiver can be made (the planner made to find none for
    one pass), the ball in flight is not taken away for the next serve: the receiver meets
    it, it lies where it lands, and the serve comes restart_delay_seconds after it arrived."""
    import systems.rally as rally
    from components.rally import RallyRules

    real, failed = rally._planned_reception, []

    def none_once(ctx, *args):   # every reception planned on the first planning tick from 600 on: no flight
        if ctx.tick >= 600 and failed in ([], [ctx.tick]):
            failed[:] = [ctx.tick]
            return None
        return real(ctx, *args)

    monkeypatch.setattr(rally, "_planned_reception", none_once)
    match = Match(seed=7)
    w = match.world
    track = []
    while not failed or not any(p["launch_tick"] > failed[0] for p in match.passes):
        assert w.tick < 6000
        match.step()
        track.append((w.tick, w.get(match.ball, Position.value).copy(), bool(w.get(match.ball, Ball.in_flight)),
                      bool(w.get(match.ball, Ball.dead))))
    last = next(p for p in match.passes if p["launch_tick"] <= failed[0] < p["arrival_tick"])   # in flight then
    serve = next(p for p in match.passes if p["launch_tick"] > failed[0])
    assert last["contact_error"] is not None and abs(last["contact_error"]) <= 0.02
    delay = int(w.resource(RallyRules).restart_delay_seconds / w.dt)
    assert serve["launch_tick"] >= last["arrival_tick"] + delay
    flight = [p for t, p, f, _ in track if last["launch_tick"] < t <= last["arrival_tick"]]
    assert max(np.linalg.norm(np.diff(flight, axis=0), axis=1)) < 0.5   # never moved away mid-flight
    down = [(p, d) for t, p, f, d in track if last["arrival_tick"] + 60 <= t < serve["launch_tick"] - 200]
    assert down and all(d for _, d in down) and np.allclose([p for p, _ in down], down[0][0])   # lies still


def test_a_serve_is_checked_against_the_bodies_and_an_ace_passes_beside_its_receiver(monkeypatch, tmp_path):
    """A serve's flight is checked against every body as a pass's is, and one that is not
    returned (an ace: here every serve, sent over the net and never returned) is aimed
    beside its receiver: the ball never comes within what qa counts of her body."""
    import systems.rally as rally
    from components.rally import PlayerNumber
    from game.config import DATA_DIR

    source = (DATA_DIR / "sports" / "footvolley.toml").read_text()
    sport = tmp_path / "aces.toml"
    sport.write_text(source.replace('motions = "../motions/', f'motions = "{DATA_DIR}/motions/')
                     .replace("order = [0, 1, 2, 3]", "order = [0, 2, 1, 3]").replace("winner_chance = 0.3", "winner_chance = 1.0"))
    checked = []
    real = rally._clearest

    def recorded(ctx, m, sides, launch, found, request):
        checked.append((launch, sides[2]))   # (sides[2]: the receiver playing it, -1 for a winner)
        return real(ctx, m, sides, launch, found, request)

    monkeypatch.setattr(rally, "_clearest", recorded)
    match = Match(seed=7, sport_file=sport)
    w = match.world
    radius, joints = match.sport.physics.radius, len(match.db.joint_names)
    nearest: dict[int, float] = {}   # launch tick -> the ball's least distance to its receiver's joints
    while len([p for p in match.passes if "arrived_tick" in p]) < 4:
        assert w.tick < 6000
        match.step()
        ball = w.get(match.ball, Position.value)
        for p in match.passes:
            if p["launch_tick"] < w.tick <= p["arrival_tick"]:
                row = int(np.flatnonzero(w.column(PlayerNumber.number) == p["receiver"])[0])
                gap = float(np.linalg.norm(w.column(DrawnPose.joints)[row, :joints] - ball, axis=1).min())
                nearest[p["launch_tick"]] = min(nearest.get(p["launch_tick"], np.inf), gap)
    aces = [p for p in match.passes if "arrived_tick" in p]
    assert all(p["point_to"] is not None for p in aces)                         # none returned
    assert all((p["launch_tick"], -1) in checked for p in aces)                  # each checked, as a winner
    assert min(nearest[p["launch_tick"]] for p in aces) > radius + 0.04          # none near its receiver


def test_a_world_plans_at_most_its_budget_of_kicks_a_tick_and_none_too_late(monkeypatch):
    """Four matches started together, a budget of one kick a tick: the serves and passes
    wait their turn (the longest-waiting first), each at the latest until the tick before
    its ball leaves, and every match plays on with exact contacts."""
    import dataclasses

    import game.match
    from components.rally import PlanBudget, Rally
    from game.config import load_engine

    engine = dataclasses.replace(load_engine(), plan=PlanBudget(kicks_per_tick=1))
    monkeypatch.setattr(game.match, "load_engine", lambda: engine)
    m = Match(seed=2, matches=4)
    m.run(2400)
    by_tick: dict[int, list[dict]] = {}
    for p in m.passes:
        by_tick.setdefault(p["planned_tick"], []).append(p)
        assert p["planned_tick"] < p["launch_tick"]                        # planned before its ball leaves
    assert min(p["planned_tick"] for p in m.passes) == 0
    assert sorted({p["planned_tick"] for p in m.passes})[:4] == [0, 1, 2, 3]   # the four serves, one a tick
    for tick, kicks in by_tick.items():   # more than one only for passes that could not wait
        assert len([p for p in kicks if p["launch_tick"] - tick > 1]) <= 1, tick
    played = [p for p in m.passes if p.get("arrived_tick") is not None and p["contact_error"] is not None]
    assert len(played) >= 20 and all(p["hit_frame_error"] == 0 and p["contact_error"] <= 0.02 for p in played)
    assert min(int(m.world.get(match, Rally.passes)) for match, _, _ in m.matches) >= 5


def test_the_body_check_trades_a_flight_through_somebody_for_the_first_retry_that_clears():
    """clearest_flight on a hand-built standing body (tests/motion/test_planned_bodies'):
    a flat half-second flight goes through it, a one-second lob clears it by far. The lob is
    found among the retry times and kept; a flight that clears is kept as found; a time
    that comes back to one already checked is not checked again; with none clearing, the
    clearest is kept."""
    from engine.ball.pass_planning import FlightRequest
    from engine.ball.trajectory import Rule
    from engine.motion.motion_tables import chain_reach, root_offsets
    from game.config import load_sport
    from systems.rally import clearest_flight, flight_clearance
    from tests.motion.test_planned_bodies import BONES, LEG, PARENTS, bodies, frames

    phys = load_sport().physics._replace(net_height=0.0)
    request = FlightRequest.of([-5.0, 0.5, 0.0], [5.0, 0.5, 0.0], 1, 480, 1 / 120, 0, phys, 60.0,
                               Rule.BOUNCE_FRACTION, 0.5, [1.0, 0.0, 0.0])
    b = bodies(players=1)   # standing at the origin, 1 m tall, on frame 0 from tick 0
    standing = (b.first, b.last, b.start_tick, b.yaw, b.pivot, b.anchor, b.correction, b.corrected_by, b.lift,
                b.lift_leg, b.lift_ticks)
    unused_plan = (0, 0, -1, 0.0, np.zeros(3), np.zeros(3), 0.0, -1, np.zeros(3, np.int64))   # (no receiver plays it)
    legs = np.zeros((2, 3), np.bool_)
    body = (frames(20), PARENTS, BONES, 0, chain_reach(PARENTS, np.array([0.0, 1.0, 1.0]), 0),
            *root_offsets(frames(20), 0), LEG.legs, LEG.moves_with_ankle, LEG.params.max_reach, LEG.slack)
    margin = 0.1

    def check(found_ticks, shifts):
        travel, flight = request.solve(found_ticks)
        fresh = tuple(a.copy() for a in standing)
        return clearest_flight(flight.p0, flight.v0, travel, np.array(shifts, np.int64), request.args, 0, 0, fresh, -1,
                               unused_plan, 0, 0, legs, body, margin)

    def clearance(ticks):
        travel, flight = request.solve(ticks)
        sides = (-1, unused_plan, travel, 0, 0, legs, np.zeros(1, np.int64), np.zeros(1, np.int64), np.zeros((1, 3), np.bool_))
        return flight_clearance(flight.p0, flight.v0, travel, 0, 0, tuple(a.copy() for a in standing), sides, body, phys,
                                1 / 120, margin)

    assert clearance(60) < 0.0 and clearance(120) == margin            # through the body; over it
    gap, which, ticks, _, _ = check(60, [])
    assert which == -1 and gap == clearance(60)                        # no retries: the found one, as it is
    gap, which, ticks, v0, _ = check(60, [0, 60, 90])
    assert (gap, which, ticks) == (margin, 1, 120)                     # 60 + 0 is the found one again: skipped
    assert np.array_equal(v0, request.solve(120)[1].v0)
    assert check(120, [60])[:2] == (margin, -1)                        # clear as found: kept
    gap, which, ticks, _, _ = check(60, [1, 2])                         # neither clears: the clearer
    assert which in (0, 1) and gap == max(clearance(61), clearance(62)) and ticks == 61 + which
