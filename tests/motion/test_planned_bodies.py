"""The planner's body check on hand-built bodies with known answers."""

import numpy as np

from engine.motion.motion_tables import chain_reach
from engine.motion.planned_bodies import PlannedBodies, least_clearance_of

PARENTS = np.array([-1, 0, 1])          # a root, a knee 1 m below it, a foot 1 m in front of the knee
BONES = np.array([1, 2])


def frames(n: int) -> np.ndarray:
    """n database frames of the same pose: root (0, 1, 0), knee (0, 0, 0), foot (0, 0, 1)."""
    return np.repeat(np.array([[[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]]), n, axis=0)


def bodies(players: int = 1, **rows) -> PlannedBodies:
    """`players` standing as frames(1)[0] now, nothing queued; `rows` replace columns."""
    cols = dict(now=np.repeat(frames(1), players, axis=0), first=np.zeros(players, np.int64),
                last=np.zeros(players, np.int64), start_tick=np.full(players, -1, np.int64),
                yaw=np.zeros(players), pivot=np.zeros((players, 3)), anchor=np.zeros((players, 3)),
                lift=np.zeros(players), raised=np.zeros((players, 3), np.bool_),
                lift_ticks=np.zeros((players, 3), np.int64), own_from=np.zeros(players, np.int64),
                own_to=np.zeros(players, np.int64), own=np.zeros((players, 3), np.bool_))
    cols.update(rows)
    return PlannedBodies(**cols)


def least(ball, b: PlannedBodies, positions=None, enough=10.0, first_tick=0) -> float:
    ball = np.asarray(ball, np.float64)
    ticks = first_tick + np.arange(ball.shape[0], dtype=np.int64)
    return least_clearance_of(ball, ticks, frames(20) if positions is None else positions, b, PARENTS, BONES, 0,
                              chain_reach(PARENTS, np.array([0.0, 1.0, 1.0]), 0), enough)


def test_a_standing_body_is_measured_to_its_nearest_bone():
    assert np.isclose(least([[0.3, 0.5, 0.0], [5.0, 5.0, 5.0]], bodies()), 0.3)       # beside the shin
    assert np.isclose(least([[0.0, 0.2, 1.5]], bodies()), np.hypot(0.2, 0.5))         # past the toe
    assert least([[0.3, 0.5, 0.0]], bodies(), enough=0.2) == 0.2                      # clear by enough: enough


def test_a_far_ball_is_never_nearer_than_the_body_allows():
    # 3 m above the root: the foot is at most 2 m (chain_reach) from the root
    assert chain_reach(PARENTS, np.array([0.0, 1.0, 1.0]), 0) == 2.0
    assert np.isclose(least([[0.0, 4.0, 0.0]], bodies()), 3.0)


def test_a_queued_hit_is_placed_turned_and_held_on_its_last_frame():
    positions = frames(20)
    positions[10:, 2] = [1.0, 0.0, 0.0]            # from frame 10 on the foot points along +x
    b = bodies(first=np.array([5]), last=np.array([12]), start_tick=np.array([100]), yaw=np.array([90.0]),
               anchor=np.array([[2.0, 0.0, 0.0]]))
    # R(90) takes +x to -z: from tick 105 the foot is at (2, 0, -1); before tick 100 the body stands as now
    foot_turned = [[2.0, 0.0, -1.0]]
    assert np.isclose(least(foot_turned, b, positions, first_tick=105), 0.0)
    assert np.isclose(least(foot_turned, b, positions, first_tick=200), 0.0)     # held on frame 12
    assert np.isclose(least(foot_turned, b, positions, first_tick=99), np.hypot(2.0, 1.0))   # the shin, now


def test_own_bones_are_left_out_only_on_their_samples():
    b = bodies(own_from=np.array([1]), own_to=np.array([2]), own=np.array([[False, False, True]]))
    near_toe = [0.0, 0.1, 1.0]
    assert np.isclose(least([near_toe], b), 0.1)
    assert np.isclose(least([[9.0, 9.0, 9.0], near_toe], b), 1.0)     # sample 1: the foot left out, the shin 1 m


def test_the_lift_raises_its_leg_by_the_displacement_map():
    b = bodies(lift=np.array([0.5]), raised=np.array([[False, False, True]]), lift_ticks=np.array([[0, 10, 20]]))
    above_toe = [0.0, 0.5, 1.0]
    assert np.isclose(least([above_toe], b, first_tick=10), 0.0)                  # the peak: the toe raised 0.5 m
    assert np.isclose(least([above_toe], b, first_tick=20), 0.5)                  # the map's end: as played


def test_every_player_counts():
    now = np.repeat(frames(1), 2, axis=0)
    now[1] += [3.0, 0.0, 0.0]                      # a second body 3 m along x
    assert np.isclose(least([[3.2, 0.5, 0.0]], bodies(2, now=now)), 0.2)
