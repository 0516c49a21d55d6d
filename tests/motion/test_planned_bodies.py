"""The planner's body check on hand-built bodies with known answers."""

from types import SimpleNamespace

import numpy as np

from engine.motion.motion_tables import FARTHEST, HIGHEST, LOWEST, WIDEST, chain_reach, root_offsets
from engine.motion.planned_bodies import PlannedBodies, corrected_share, cylinder_gap, least_clearance_of

PARENTS = np.array([-1, 0, 1])          # a root, a knee 1 m below it, a foot 1 m in front of the knee
BONES = np.array([1, 2])
# the foot tables of that body as its one leg (hip, knee, ankle, toe: the foot is its own toe), both rows alike
LEG = SimpleNamespace(legs=np.array([[0, 1, 2, 2], [0, 1, 2, 2]]),
                      moves_with_ankle=np.array([[False, False, True], [False, False, True]]),
                      params=SimpleNamespace(max_reach=0.999), slack=np.arange(20.0))   # (slack: one unit a frame)


def frames(n: int) -> np.ndarray:
    """n database frames of the same pose: root (0, 1, 0), knee (0, 0, 0), foot (0, 0, 1)."""
    return np.repeat(np.array([[[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]]), n, axis=0)


def bodies(players: int = 1, **rows) -> PlannedBodies:
    """`players` playing frame 0 of frames() on tick 0 and holding it, nothing queued;
    `rows` replace columns."""
    cols = dict(now_tick=0, first=np.zeros((players, 2), np.int64), last=np.zeros((players, 2), np.int64),
                start_tick=np.full(players, -1, np.int64), yaw=np.zeros((players, 2)),
                pivot=np.zeros((players, 2, 3)), anchor=np.zeros((players, 2, 3)), correction=np.zeros((players, 3)),
                corrected_by=np.full(players, -1, np.int64), lift=np.zeros((players, 2)),
                lift_leg=np.full((players, 2), -1, np.int64), lift_ticks=np.zeros((players, 2, 3), np.int64),
                own_from=np.zeros(players, np.int64), own_to=np.zeros(players, np.int64),
                own=np.zeros((players, 3), np.bool_))
    cols.update(rows)
    return PlannedBodies(**cols)


def least(ball, b: PlannedBodies, positions=None, enough=10.0, first_tick=0) -> float:
    ball = np.asarray(ball, np.float64)
    ticks = first_tick + np.arange(ball.shape[0], dtype=np.int64)
    return least_clearance_of(ball, ticks, frames(20) if positions is None else positions, b, PARENTS, BONES, 0,
                              chain_reach(PARENTS, np.array([0.0, 1.0, 1.0]), 0), enough, LEG)


def test_a_standing_body_is_measured_to_its_nearest_bone():
    assert np.isclose(least([[0.3, 0.5, 0.0], [5.0, 5.0, 5.0]], bodies()), 0.3)       # beside the shin
    assert np.isclose(least([[0.0, 0.2, 1.5]], bodies()), np.hypot(0.2, 0.5))         # past the toe
    assert least([[0.3, 0.5, 0.0]], bodies(), enough=0.2) == 0.2                      # clear by enough: enough


def test_a_far_ball_is_never_nearer_than_the_body_allows():
    # 3 m above the root: the foot is at most 2 m (chain_reach) from the root
    assert chain_reach(PARENTS, np.array([0.0, 1.0, 1.0]), 0) == 2.0
    assert np.isclose(least([[0.0, 4.0, 0.0]], bodies()), 3.0)


def test_a_frame_bounds_its_bones_by_where_its_joints_are_from_the_root():
    height, across, extent = root_offsets(frames(2), 0)
    assert np.allclose(height, [[0.0, -1.0, -1.0]] * 2) and np.allclose(across, [[0.0, 0.0, 1.0]] * 2)
    assert np.allclose(extent[:, [LOWEST, HIGHEST, WIDEST, FARTHEST]], [[-1.0, 0.0, 1.0, np.sqrt(2.0)]] * 2)
    # the shin first (0.3 m), then 5 cm beyond the toe: the foot, the frame's farthest and
    # widest joint, is still looked at once a nearer bone than the bound of the rest is known
    assert np.isclose(least([[0.3, 0.5, 0.0], [0.0, 0.05, 1.0]], bodies()), 0.05)
    # 5 cm over the middle of the foot bone, after the shin (0.5 m) is known: the foot bone is
    # looked at, its bound taken from its wider end (the toe, 1 m across), not the knee's 0
    assert np.isclose(least([[0.0, 0.05, 0.5]], bodies()), 0.05)
    # 0.1 m beside the middle of the shin, after the foot (0.2 m): its bound spans both its
    # ends' heights (the root's and the knee's, 1 m lower), not the knee's alone
    assert np.isclose(least([[0.0, 0.2, 1.0], [0.1, 0.5, 0.0]], bodies()), 0.1)


def test_a_point_is_measured_to_an_upright_cylinder_about_the_root():
    assert cylinder_gap(0.5, 0.2, 0.0, 1.0, 0.3) == 0.0           # inside
    assert np.isclose(cylinder_gap(1.5, 0.2, 0.0, 1.0, 0.3), 0.5)  # above it
    assert np.isclose(cylinder_gap(-0.4, 0.2, 0.0, 1.0, 0.3), 0.4)  # below it
    assert np.isclose(cylinder_gap(0.5, 0.7, 0.0, 1.0, 0.3), 0.4)  # beside it
    assert np.isclose(cylinder_gap(1.3, 0.7, 0.0, 1.0, 0.3), 0.5)  # past its rim: 0.3 up, 0.4 across


def test_a_queued_hit_is_placed_turned_and_held_on_its_last_frame():
    positions = frames(20)
    positions[10:, 2] = [1.0, 0.0, 0.0]            # from frame 10 on the foot points along +x
    b = bodies(first=np.array([[0, 5]]), last=np.array([[3, 12]]), start_tick=np.array([100]), yaw=np.array([[0.0, 90.0]]),
               anchor=np.array([[[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]]]))
    # R(90) takes +x to -z: from tick 105 the foot is at (2, 0, -1); before tick 100 frames 0-3 play at the origin
    foot_turned = [[2.0, 0.0, -1.0]]
    assert np.isclose(least(foot_turned, b, positions, first_tick=105), 0.0)
    assert np.isclose(least(foot_turned, b, positions, first_tick=200), 0.0)     # held on frame 12
    assert np.isclose(least(foot_turned, b, positions, first_tick=99), np.hypot(2.0, 1.0))   # the shin, as playing


def test_the_segment_played_now_runs_on_from_now_tick_and_holds():
    positions = frames(20)
    positions[5:, 2] = [1.0, 0.0, 0.0]             # frames 5 on: the foot along +x
    b = bodies(now_tick=50, first=np.array([[2, 0]]), last=np.array([[8, 0]]))
    foot_along_x = [[1.0, 0.0, 0.0]]
    assert np.isclose(least(foot_along_x, b, positions, first_tick=52), 1.0)     # frame 4: the foot still along +z
    assert np.isclose(least(foot_along_x, b, positions, first_tick=53), 0.0)     # frame 5
    assert np.isclose(least(foot_along_x, b, positions, first_tick=90), 0.0)     # held on frame 8


def test_own_bones_are_left_out_only_on_their_samples():
    b = bodies(own_from=np.array([1]), own_to=np.array([2]), own=np.array([[False, False, True]]))
    near_toe = [0.0, 0.1, 1.0]
    assert np.isclose(least([near_toe], b), 0.1)
    assert np.isclose(least([[9.0, 9.0, 9.0], near_toe], b), 1.0)     # sample 1: the foot left out, the shin 1 m


def test_the_lift_raises_its_leg_by_the_displacement_map():
    b = bodies(lift=np.array([[0.5, 0.0]]), lift_leg=np.array([[0, -1]]), lift_ticks=np.array([[[0, 10, 20], [0, 0, 0]]]))
    # the leg root-knee-foot raised 0.5 m at the ankle (the foot joint) by two-bone IK: the knee bends and the
    # foot ends at (0, 0.5, 1), within reach of the root (1.12 m of 2)
    at_peak = [0.0, 0.5, 1.0]
    assert np.isclose(least([at_peak], b, first_tick=10), 0.0, atol=1e-6)
    assert np.isclose(least([at_peak], b, first_tick=20), 0.5)                 # the map's end: as played


def test_each_segment_is_lifted_by_its_own_lift():
    """The playing hit's lift (KickLift) before the queued hit starts, the queued one's after."""
    b = bodies(lift=np.array([[0.5, 0.3]]), lift_leg=np.array([[0, 0]]), start_tick=np.array([30]),
               lift_ticks=np.array([[[0, 10, 20], [30, 40, 50]]]))
    assert np.isclose(least([[0.0, 0.5, 1.0]], b, first_tick=10), 0.0, atol=1e-6)   # PLAYING, its lift's peak
    assert np.isclose(least([[0.0, 0.3, 1.0]], b, first_tick=40), 0.0, atol=1e-6)   # QUEUED, its own peak
    assert np.isclose(least([[0.0, 0.5, 1.0]], b, first_tick=40), 0.2, atol=1e-6)   # not the playing one's


def test_every_player_counts():
    anchor = np.zeros((2, 2, 3))
    anchor[1, :, 0] = 3.0                           # a second body 3 m along x
    assert np.isclose(least([[3.2, 0.5, 0.0]], bodies(2, anchor=anchor)), 0.2)


def test_a_run_up_correction_is_spread_by_the_slack_as_player_motion_spreads_it():
    slack = np.array([0.0, 1.0, 2.0, 2.0, 4.0, 5.0, 6.0])
    assert corrected_share(slack, 1, 3, 5) == 0.25       # slack 1 of the 4 left after frame 1
    assert corrected_share(slack, 1, 4, 5) == 0.75
    assert corrected_share(slack, 1, 6, 5) == 1.0        # all of it from frame 5 on
    assert corrected_share(np.zeros(7), 1, 2, 5) == 1.0  # no slack left: at once
    # frame 1 drawn on tick 0 after frame 0, 1 m along x still to correct by frame 10: on tick 4
    # (frame 5) half of it is applied (one unit of slack a frame)
    b = bodies(first=np.array([[1, 0]]), last=np.array([[19, 0]]), correction=np.array([[1.0, 0.0, 0.0]]),
               corrected_by=np.array([10]))
    assert np.isclose(least([[0.5, 0.5, 0.0]], b, first_tick=4), 0.0)
    assert np.isclose(least([[1.0, 0.5, 0.0]], b, first_tick=12), 0.0)
