"""Trajectory solves: fast path against the reference, the roots and the rules, every failure,
and the tick-stepped ball in the world against the plan."""

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from engine.ball.ballistics import BallPhysics, sample_path
from engine.ball.trajectory import (
    Rule,
    SolveFailure,
    Status,
    Trajectory,
    solve,
    solve_fast,
    solve_reference,
    solve_reference_all,
)

PAPER = BallPhysics(9.8, 0.2, 0.7, 0.75, 0.11, 0.0, 0.0, 0.2)
DT = 1 / 120


def test_three_roots_and_each_rule_picks_its_own():
    p0, target = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.3, 12.0])
    frac = {f: solve(p0, target, 2.0, 1, PAPER, 40.0, Rule.BOUNCE_FRACTION, f) for f in (0.0, 0.6, 1.0)}
    t1 = sorted(r.first_bounce_time for r in frac.values())
    assert len(set(np.round(t1, 6))) == 3  # a spike down, the natural pass, a lob
    assert frac[0.0].v0[1] < 0 < frac[0.6].v0[1] < frac[1.0].v0[1]
    least = solve(p0, target, 2.0, 1, PAPER, 40.0, Rule.LEAST_SPEED)
    speeds = [np.linalg.norm(r.v0) for r in frac.values()]
    assert np.linalg.norm(least.v0) == pytest.approx(min(speeds), rel=1e-12)
    down = solve(p0, target, 2.0, 1, PAPER, 40.0, Rule.HIT_DIRECTION, direction=(0.0, -1.0, 0.3))
    assert down.first_bounce_time == pytest.approx(frac[0.0].first_bounce_time, rel=1e-9)


def requests():
    return st.tuples(
        st.floats(-6, 6), st.floats(0.2, 1.6), st.floats(-6, 6),     # launch
        st.floats(-10, 10), st.floats(0.2, 1.6), st.floats(-10, 10),  # target
        st.integers(30, 360),                                         # ticks of flight
        st.integers(0, 2),                                            # bounces
        st.floats(0.05, 0.95))                                        # bounce fraction


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(requests())
def test_fast_path_and_reference_agree_to_a_micrometre(req):
    x0, y0, z0, x1, y1, z1, ticks, n, f = req
    p0, target, T = np.array([x0, y0, z0]), np.array([x1, y1, z1]), ticks * DT
    status, v0, t1 = solve_fast(p0, target, T, n, PAPER, 60.0, 0, f, np.zeros(3))
    assume(status == 0)
    ref_status, u = solve_reference_all(p0, target, T, n, PAPER, 60.0, 0, f, np.zeros(3))
    assert ref_status == 0
    # Same launch, so the same path to within a micrometre all the way.
    fast_path, _ = sample_path(p0, v0, PAPER, DT, ticks)
    ref_path, _ = sample_path(p0, u, PAPER, DT, ticks)
    assert np.abs(fast_path - ref_path).max() < 1e-6
    assert np.linalg.norm(ref_path[-1] - target) < 1e-6


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(requests())
def test_the_stepped_ball_arrives_on_the_planned_tick_with_the_planned_bounces(req):
    x0, y0, z0, x1, y1, z1, ticks, n, f = req
    p0, target = np.array([x0, y0, z0]), np.array([x1, y1, z1])
    result = solve(p0, target, ticks * DT, n, PAPER, 60.0, Rule.BOUNCE_FRACTION, f)
    assume(isinstance(result, Trajectory))
    path, bounces = sample_path(p0, result.v0, PAPER, DT, ticks)
    assert np.linalg.norm(path[-1] - target) < 1e-3
    assert int(bounces.sum()) == n
    if n:  # and it bounces on the tick the plan says
        tick_of_bounce = int(np.flatnonzero(bounces)[0])
        assert tick_of_bounce == int(np.ceil(result.first_bounce_time / DT - 1e-9))


@pytest.mark.parametrize("args, status", [
    (((0, 1, 0), (0, 0.3, 12), 2.0, 1, 5.0), Status.TOO_FAST),
    (((0, 1, 0), (0, 0.3, 12), 2.0, -1, 40.0), Status.BAD_BOUNCES),
    (((0, 1, 0), (0, 0.3, 12), 2.0, 9, 40.0), Status.BAD_BOUNCES),
    (((0, 1, 0), (0, 0.3, 2), 0.3, 3, 400.0), Status.BAD_BOUNCES),   # three bounces in 0.3 s: impossible
    (((0, 1, 0), (0, 0.05, 12), 2.0, 1, 40.0), Status.BELOW_GROUND),
    (((0, -1, 0), (0, 0.3, 12), 2.0, 1, 40.0), Status.BELOW_GROUND),
    (((0, 1, 0), (0, float("nan"), 12), 2.0, 1, 40.0), Status.NOT_FINITE),
    (((0, 1, 0), (0, 0.3, 12), float("inf"), 1, 40.0), Status.NOT_FINITE),
    (((0, 1, 0), (0, 0.3, 12), 0.0, 1, 40.0), Status.BAD_TIME),
    (((0, 1, 0), (0, 0.3, 12), -1.0, 1, 40.0), Status.BAD_TIME),
])
def test_every_failure_kind_is_typed(args, status):
    p0, target, T, n, limit = args
    result = solve(p0, target, T, n, PAPER, limit)
    assert isinstance(result, SolveFailure) and result.status == status
    assert str(result)  # a message a user can read


def test_a_pass_through_the_net_fails_and_over_it_succeeds():
    net = PAPER._replace(net_x=0.0, net_height=2.2)
    low = solve((-4, 1, 0), (4, 1, 0), 0.6, 0, net, 60.0)  # a flat 0.6 s drive cannot clear 2.2 m
    assert isinstance(low, SolveFailure) and low.status == Status.NET
    high = solve((-4, 1, 0), (4, 1, 0), 1.6, 0, net, 60.0)
    assert isinstance(high, Trajectory)
    path, _ = sample_path(high.p0, high.v0, net, DT, 192)
    crossing = np.argmin(np.abs(path[:, 0]))
    assert path[crossing, 1] > 2.2 + net.radius


def test_the_reference_reports_no_convergence_instead_of_a_wrong_answer():
    # Started on a flight that bounces at the end, Newton follows the bounced branch, which
    # has no zero-bounce answer: the reference says so rather than returning it.
    p0, target = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.25, 0.0])
    status, _ = solve_reference(p0, target, 138 / 120, 0, PAPER, np.array([0.0, 4.98282609, 0.0]), 60.0)
    assert status == Status.NO_CONVERGENCE
    status, u = solve_reference_all(p0, target, 138 / 120, 0, PAPER, 60.0, 0, 0.5, np.zeros(3))
    assert status == Status.OK  # started from many flights, one reaches it


def test_fast_path_and_reference_agree_on_a_seeded_sweep():
    """600 random requests, a third of them with two bounces (where spike roots hide)."""
    rng = np.random.default_rng(7)
    compared = 0
    for _ in range(600):
        p0 = np.array([rng.uniform(-6, 6), rng.uniform(0.2, 1.6), rng.uniform(-6, 6)])
        target = np.array([rng.uniform(-10, 10), rng.uniform(0.2, 1.6), rng.uniform(-10, 10)])
        ticks, n, f = int(rng.integers(30, 361)), int(rng.integers(0, 3)), rng.uniform(0.05, 0.95)
        status, v0, _ = solve_fast(p0, target, ticks * DT, n, PAPER, 60.0, 0, f, np.zeros(3))
        ref_status, u = solve_reference_all(p0, target, ticks * DT, n, PAPER, 60.0, 0, f, np.zeros(3))
        assert (status == 0) == (ref_status == 0), (p0, target, ticks, n, f)
        if status == 0:
            a, _ = sample_path(p0, v0, PAPER, DT, ticks)
            b, _ = sample_path(p0, u, PAPER, DT, ticks)
            assert np.abs(a - b).max() < 1e-6, (p0, target, ticks, n, f)
            compared += 1
    assert compared > 450
