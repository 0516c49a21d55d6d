"""Table 1 on real hit sections from the motion database, and the `pass` command."""

import json

import numpy as np
import pytest

from components.rally import KickClass
from engine.ball.ballistics import sample_path
from engine.ball.pass_planning import (
    PassPlan,
    SolvedTimes,
    ball_centre,
    choose,
    path_miss,
    plan_pass,
    solve_nearest_time,
    ticks_out_of_reach,
)
from engine.ball.trajectory import MEMO_SLOTS, FirstBounceMemo, Rule, SolveFailure
from engine.motion import motion_db
from game.config import load_motions, load_sport
from tests.support import run_cli

DT = 1 / 120


@pytest.fixture(scope="module")
def setup():
    sport = load_sport()
    db = motion_db.build(load_motions(sport.motions))
    return sport, db


def first_hit(db, clip):
    return int(np.flatnonzero(db.hits.clip == db.clip_names.index(clip))[0])


def brute_force_choice(window, target, gain, phys, max_ticks):
    best = (np.inf, -1, -1)
    for i in range(window.positions.shape[0]):
        start = ball_centre(window.positions[i], window.velocities[i], phys.radius)
        path, _ = sample_path(start, gain * window.velocities[i], phys, DT, max_ticks)
        d = np.linalg.norm(path[1:] - target, axis=1)
        j = int(np.argmin(d))
        best = min(best, (d[j], i, j + 1))
    return best


def test_table_1_between_two_real_kicks(setup):
    sport, db = setup
    phys = sport.physics._replace(net_height=0.0)  # two teammates on one side
    passer = db.hit_window(first_hit(db, "10_03"), 90.0, (-9.0, 0.0))        # facing +X
    receiver = db.hit_window(first_hit(db, "10_06_mirror"), -90.0, (-2.0, 1.0))  # facing back
    next_target = np.array([-9.0, 0.5, 3.0])
    plan = plan_pass(passer, receiver, next_target, sport.contact.gain, phys, DT, 1, 20.0, 48, 480,
                     Rule.BOUNCE_FRACTION, 0.6)
    assert isinstance(plan, PassPlan), plan
    # Step 3 and steps 1-2 picked the candidates that pass closest (checked by brute force).
    _, f_h2, _ = brute_force_choice(receiver, next_target, sport.contact.gain, phys, 480)
    assert plan.receiver_frame == f_h2
    p_h2 = ball_centre(receiver.positions[f_h2], receiver.velocities[f_h2], phys.radius)
    miss, f_h1, ticks = brute_force_choice(passer, p_h2, sport.contact.gain, phys, 480)
    assert plan.launch_frame == f_h1 and plan.miss == pytest.approx(miss, abs=1e-12)
    # Step 4: the exact flight leaves the passer's contact and meets the receiver's on the tick.
    t = plan.trajectory
    assert np.allclose(t.p0, ball_centre(passer.positions[f_h1], passer.velocities[f_h1], phys.radius))
    path, bounces = sample_path(t.p0, t.v0, phys, DT, plan.travel_ticks)
    assert np.linalg.norm(path[-1] - p_h2) < 1e-3 and int(bounces.sum()) == 1
    # The ball's centre at the receiver's hit frame is one radius from its hit bone.
    contact_error = np.linalg.norm(path[-1] - receiver.positions[f_h2]) - phys.radius
    assert abs(contact_error) < 0.02
    assert abs(plan.travel_ticks - ticks) <= 60  # near the closest approach's time


def test_the_closest_candidate_is_the_brute_force_one_over_the_net_and_on_the_ground(setup):
    """The search skips ticks and stops early; it finds what following every candidate over
    every tick finds: real windows of every kick class, the net up, targets in the air, on
    the ground and far off (balls kicked into the sand that roll for seconds)."""
    sport, db = setup
    phys, gain = sport.physics, sport.contact.gain
    hits = [int(np.flatnonzero(db.hits.kick_class == c)[k]) for c in range(3) for k in (0, -1)]
    for hit in hits:
        for facing, stand, target in ((90.0, (-6.0, 0.0), (4.0, 0.5, 1.0)), (90.0, (-6.0, 1.0), (-2.0, 0.11, -1.5)),
                                      (0.0, (-3.0, -2.0), (-3.5, 1.2, 6.0))):
            window = db.hit_window(hit, facing, stand)
            miss, row, ticks = brute_force_choice(window, np.array(target), gain, phys, 480)
            assert choose(window, target, gain, phys, DT, 480) == (row, ticks, pytest.approx(miss, abs=1e-9)), (hit, target)


def test_a_path_miss_is_what_the_ground_plane_gives_and_no_flown_ball_comes_nearer(setup):
    """path_miss bounds how near a ball can come, so closest_candidate may skip a launch whose
    bound is past its best: known answers (a ball kicked at the point, one kicked away, one
    that the net sends back towards a point behind it), and over many flown balls (drag,
    bounces, the net) no tick of a path is nearer than its bound."""
    sport, _ = setup
    phys = sport.physics
    net = phys.net_x
    assert path_miss(np.array([net - 5.0, 0.3, 0.0]), np.array([4.0, 3.0, 0.0]), np.array([net - 2.0, 0.0, 0.0]),
                     phys) == pytest.approx(0.0)
    assert path_miss(np.array([net - 5.0, 0.3, 1.0]), np.array([-4.0, 3.0, 0.0]), np.array([net - 2.0, 0.0, 4.0]),
                     phys) == pytest.approx(np.hypot(3.0, 3.0))
    into_net = np.array([net - 3.0, 0.3, 0.0]), np.array([8.0, 0.5, 2.0])   # low: it meets the net at z = 0.75
    behind = np.array([net - 0.3, 0.11, 0.75 + 0.075 / phys.net_restitution])   # on its way back, 0.3 m from the net
    assert path_miss(*into_net, behind, phys) == pytest.approx(0.0, abs=1e-12)
    assert path_miss(*into_net, behind, phys._replace(net_height=0.0)) > 0.4   # no net: it flies on past
    path, _ = sample_path(*into_net, phys, DT, 240)   # (and it does come back there off the net)
    assert path[:, 0].max() <= net + 1e-9 and np.hypot(*(path[:, [0, 2]] - behind[[0, 2]]).T).min() < 0.01
    rng = np.random.default_rng(5)
    for _ in range(300):
        p = np.array([net + rng.uniform(-6.0, 6.0), rng.uniform(0.11, 1.5), rng.uniform(-4.0, 4.0)])
        v = rng.uniform(-12.0, 12.0, 3)
        target = np.array([net + rng.uniform(-6.0, 6.0), rng.uniform(0.0, 2.0), rng.uniform(-4.0, 4.0)])
        path, _ = sample_path(p, v, phys, DT, 480)
        assert np.linalg.norm(path - target, axis=1).min() >= path_miss(p, v, target, phys) - 1e-9


def test_a_request_asked_again_at_other_times_is_answered_as_afresh_and_solved_once_per_time(setup):
    """The body check asks one request (launch, target, limits) at several preferred times;
    with SolvedTimes a time is solved once, and every answer is the one a fresh search gives."""
    sport, db = setup
    phys, flight = sport.physics, sport.flight
    passer = db.hit_window(first_hit(db, "10_03"), 90.0, (-6.0, 0.0))
    p0 = ball_centre(passer.positions[7], passer.velocities[7], phys.radius)
    target = np.array([4.0, 0.6, 1.0])   # over the net
    request = (p0, target)
    limits = (48, 480, DT, flight.bounces, phys, 20.0, flight.rule, flight.bounce_fraction, passer.velocities[7])
    solved = SolvedTimes.up_to(480)
    for preferred in (480, 300, 324, 276, 348, 300, 40, 600):
        again = solve_nearest_time(*request, preferred, *limits, solved=solved)
        afresh = solve_nearest_time(*request, preferred, *limits)
        assert type(again) is type(afresh)
        if isinstance(afresh, SolveFailure):
            assert again.status == afresh.status
        else:
            assert again[0] == afresh[0] and np.array_equal(again[1].v0, afresh[1].v0), preferred
    tried = int((solved.status >= 0).sum())
    assert 0 < tried < 480 - 48
    solve_nearest_time(*request, 324, *limits, solved=solved)   # a time asked before: nothing solved again
    assert int((solved.status >= 0).sum()) == tried


def test_first_bounce_times_kept_across_requests_give_the_same_answers_and_are_found_once(setup):
    """FirstBounceMemo keeps each flight time's first-bounce roots for requests of the same
    heights (every ground kick's): a request moved along the ground is answered as afresh
    and finds nothing new to keep; a request of other heights put in the same slots is
    answered as afresh too, not with the roots kept there."""
    sport, _ = setup
    phys, flight = sport.physics, sport.flight
    limits = (48, 480, DT, 1, phys, 20.0, flight.rule, flight.bounce_fraction, np.array([1.0, 0.5, 0.0]))
    ground = (np.array([-2.4, phys.radius, 0.0]), np.array([4.0, phys.radius, 0.3]))   # a lob over the net
    moved = tuple(p + np.array([0.0, 0.0, 25.0]) for p in ground)                      # the same, 25 m along
    raised = (np.array([-2.4, 0.6, 0.0]), np.array([4.0, 0.9, 0.3]))                   # other heights
    memo = FirstBounceMemo.with_slots(MEMO_SLOTS)

    def same_as_afresh(request, preferred):
        kept = solve_nearest_time(*request, preferred, *limits, memo=memo)
        afresh = solve_nearest_time(*request, preferred, *limits)
        assert not isinstance(afresh, SolveFailure)
        assert kept[0] == afresh[0] and np.array_equal(kept[1].v0, afresh[1].v0), (request, preferred)
        assert kept[1].first_bounce_time == afresh[1].first_bounce_time

    same_as_afresh(ground, 100)
    filled = memo.keys.copy()
    assert 5 < int((~np.isnan(filled[:, 0])).sum()) < 480 - 48   # the times the search tried
    same_as_afresh(moved, 100)
    assert np.array_equal(memo.keys, filled, equal_nan=True)      # nothing new: the same times, the same heights
    same_as_afresh(raised, 100)
    assert not np.array_equal(memo.keys, filled, equal_nan=True)  # its own roots replaced the ground kick's
    same_as_afresh(ground, 100)


def test_table_1_with_a_memo_plans_the_same_pass_and_keeps_its_roots(setup):
    """plan_pass hands its memo to step 4: the same plan as without, and the times it
    solved are kept for the next request."""
    sport, db = setup
    phys = sport.physics._replace(net_height=0.0)
    passer = db.hit_window(first_hit(db, "10_03"), 90.0, (-9.0, 0.0))
    receiver = db.hit_window(first_hit(db, "10_06_mirror"), -90.0, (-2.0, 1.0))
    limits = (np.array([-9.0, 0.5, 3.0]), sport.contact.gain, phys, DT, 1, 20.0, 48, 480, Rule.BOUNCE_FRACTION, 0.6)
    memo = FirstBounceMemo.with_slots(MEMO_SLOTS)
    kept, afresh = plan_pass(passer, receiver, *limits, memo=memo), plan_pass(passer, receiver, *limits)
    assert isinstance(kept, PassPlan) and isinstance(afresh, PassPlan)
    assert (kept.launch_frame, kept.receiver_frame, kept.travel_ticks) == \
        (afresh.launch_frame, afresh.receiver_frame, afresh.travel_ticks)
    assert np.array_equal(kept.trajectory.v0, afresh.trajectory.v0)
    assert not np.isnan(memo.keys[kept.travel_ticks % MEMO_SLOTS, 0])   # its flight time's roots are kept


def test_a_ball_stays_out_of_reach_as_long_as_its_top_speed_allows():
    phys = load_sport().physics
    rolling = np.array([10.0, 0.0, 0.0])                      # 10 m/s along the sand: 1/12 m a tick at most
    assert ticks_out_of_reach(1.0, phys.radius, rolling, phys, DT) == 12
    falling = np.array([0.0, 0.0, 0.0])                       # at rest 2 m up: it can reach sqrt(2 g (2 - r))
    top = np.sqrt(2 * phys.gravity * (2.0 - phys.radius))
    assert ticks_out_of_reach(1.0, 2.0, falling, phys, DT) == int(1.0 / (top * DT))
    path, _ = sample_path(np.array([0.0, 2.0, 0.0]), falling, phys, DT, ticks_out_of_reach(1.0, 2.0, falling, phys, DT))
    assert 2.0 - path[-1, 1] <= 1.0                           # it has not come a metre nearer the ground
    assert ticks_out_of_reach(-0.1, 2.0, falling, phys, DT) == 0                     # already near enough
    assert ticks_out_of_reach(1.0, phys.radius, np.zeros(3), phys, DT) == 0          # lying still: nothing to skip


def test_table_1_reports_a_pass_it_cannot_make(setup):
    sport, db = setup
    passer = db.hit_window(first_hit(db, "10_03"), 90.0, (-9.0, 0.0))
    receiver = db.hit_window(first_hit(db, "10_02"), -90.0, (30.0, 0.0))  # 39 m away
    result = plan_pass(passer, receiver, np.array([-9.0, 0.5, 0.0]), sport.contact.gain, sport.physics, DT, 1,
                       12.0, 48, 480)
    assert isinstance(result, SolveFailure)


def test_pass_command_json_and_plot(tmp_path):
    plot = tmp_path / "fig6.png"
    r = run_cli("pass", "--from", "-9,0.11,0", "--to", "-2,0.4,1", "--passer", "10_03", "--bounces", "1", "--json",
                "--plot", plot)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) >= {"launch_velocity", "travel_time", "bounces", "path", "passer"}
    assert len(out["bounces"]) == 1 and out["passer"]["candidates"] > 5
    path = np.array(out["path"])
    assert path[0, 0] == 0 and path[-1, 0] == pytest.approx(out["travel_time"])
    assert np.linalg.norm(path[-1, 1:] - np.array([-2, 0.4, 1])) < 1e-3
    assert plot.read_bytes()[:4] == b"\x89PNG"
    # Without --time the flight keeps to the kick class's window in the sport file (footvolley's pass).
    window = load_sport().flight.windows[KickClass.PASS]
    assert window.min_seconds <= out["travel_time"] <= window.max_seconds
    assert window.min_apex <= path[:, 2].max() <= window.max_apex

    r = run_cli("pass", "--from", "-4,1,0", "--to", "4,1,1", "--time", "2", "--bounces", "0", "--json")
    out = json.loads(r.stdout)
    assert out["travel_ticks"] == 240 and out["bounces"] == []


def test_pass_command_failures_exit_2(tmp_path):
    r = run_cli("pass", "--from", "-4,1,0", "--to", "4,1,1", "--time", "0.3", "--bounces", "3")
    assert r.returncode == 2 and "no flight with that many bounces" in r.stderr
    r = run_cli("pass", "--from", "-4,1,0", "--to", "40,1,1", "--kick", "toss", "--time", "1")
    assert r.returncode == 2 and "faster than the kick allows" in r.stderr
    r = run_cli("pass", "--from", "-4,1,0", "--to", "4,-1,1")
    assert r.returncode == 2 and "closer to the ground" in r.stderr
    for bad in (["--from", "1,2", "--to", "1,2,3"], ["--from", "1,2,nan", "--to", "1,2,3"],
                ["--from", "1,2,3", "--to", "1,2,3", "--time", "-1"],
                ["--from", "1,2,3", "--to", "4,5,6", "--kick", "volley"],
                ["--from", "1,2,3", "--to", "4,5,6", "--passer", "99_99"]):
        r = run_cli("pass", *bad)
        assert r.returncode == 2 and r.stderr.strip(), bad
