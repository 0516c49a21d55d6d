"""The motion kernel's foot-aware steps, each on a case with a known answer: where a
transition lands a planted foot (foot_mismatch), where it takes the player (off_goal), how
far the held feet let the body move (feet_allow), the turn back about a held foot
(pivot_within), and a landing toe planted however fast the clip sweeps it (planted_frames)."""

import numpy as np

from engine.motion.foot_ik import planted_frames
from engine.motion.transitions import foot_mismatch, off_goal
from systems.player_motion import feet_allow, pivot_within

ROOT, LEFT, RIGHT = 0, 1, 2
TOES = np.array([LEFT, RIGHT], np.int64)


def frames(*toe_pairs):
    """Frames with the root at the origin facing +Z and the two toes at (x, z) each."""
    pos = np.zeros((len(toe_pairs), 3, 3))
    for f, ((lx, lz), (rx, rz)) in enumerate(toe_pairs):
        pos[f, LEFT] = (lx, 0.03, lz)
        pos[f, RIGHT] = (rx, 0.03, rz)
    return pos, np.tile([0.0, 1.0], (len(toe_pairs), 1))


def test_foot_mismatch_is_how_far_a_landed_planted_foot_is_from_the_played_one():
    pos, facings = frames(((0.1, 0.0), (-0.1, 0.0)), ((0.1, 0.0), (-0.1, 0.25)))
    both = np.ones((2, 2), np.bool_)
    assert foot_mismatch(pos, facings, both, TOES, 0, 1, ROOT) == 0.25   # the right foot lands 25 cm ahead
    assert foot_mismatch(pos, facings, both, TOES, 0, 0, ROOT) == 0.0
    left_only = np.array([[True, False], [True, False]])
    assert foot_mismatch(pos, facings, left_only, TOES, 0, 1, ROOT) == 0.0   # a lifted foot may land anywhere
    # Each toe is read in its own frame's heading: a frame turned 90 degrees with its toes
    # turned with it matches.
    turned = pos.copy()
    turned[1, :, 0], turned[1, :, 2] = pos[0, :, 2], -pos[0, :, 0]
    facings[1] = (1.0, 0.0)
    assert abs(foot_mismatch(turned, facings, both, TOES, 0, 1, ROOT)) < 1e-12


def test_off_goal_is_where_the_clip_takes_the_root_beyond_the_tolerance():
    pos, facings = frames(((0.1, 0.0), (-0.1, 0.0)), ((0.1, 0.0), (-0.1, 0.0)))
    ahead = np.array([[0.0, 0.0], [0.0, 2.0]])   # frame 1's clip walks 2 m along its heading (+Z)
    placement = (pos, facings, ahead, ROOT, 90.0, np.zeros(3), np.array([5.0, 0.0, 0.0]))
    # Turned by yaw 90 (+Z to +X) and placed at x = 5: the walk ends at x = 7.
    assert abs(off_goal(placement, 0, 0, 1, (7.0, 0.0, 0.0)) - 0.0) < 1e-12
    assert abs(off_goal(placement, 0, 0, 1, (5.0, 0.0, 0.5)) - 1.5) < 1e-12   # 2 m away, 0.5 m tolerated


def test_held_feet_let_the_body_move_only_while_the_lock_stays_close():
    pose = np.zeros((3, 3))
    pose[LEFT] = (0.0, 0.03, 0.0)
    target = np.zeros((2, 3))                   # the left foot's lock is where it is played
    held = np.array([True, False])
    gap = 0.05
    assert feet_allow(0.01, 0.0, (held, target, pose, TOES, gap)) == 1.0    # a 1 cm move: the leg bends
    assert feet_allow(0.3, 0.0, (held, target, pose, TOES, gap)) == 0.0     # 30 cm would drag it (a quarter: 7.5)
    assert feet_allow(0.2, 0.0, (held, target, pose, TOES, gap)) == 0.25    # a quarter of 20 cm is 5 cm
    assert feet_allow(0.08, 0.0, (held, target, pose, TOES, gap)) == 0.5    # half of 8 cm is within 5 cm
    assert feet_allow(0.2, 0.0, (np.zeros(2, np.bool_), target, pose, TOES, gap)) == 1.0   # nothing held
    target[0] = (-0.1, 0.0, 0.0)                # already 10 cm off: a move that closes the gap is free
    assert feet_allow(-0.05, 0.0, (held, target, pose, TOES, gap)) == 1.0


def test_a_body_out_past_the_radius_turns_back_about_its_held_foot():
    pose = np.zeros((3, 3))
    pose[ROOT] = (1.3, 1.0, 0.1)
    pose[LEFT] = (1.3, 0.03, 0.0)
    anchor, yaw = np.array([[1.3, 0.0, 0.1]]), np.zeros(1)
    target = np.array([[1.3, 0.0, 0.0], [0.0, 0.0, 0.0]])
    foot = pose[LEFT].copy()
    pivot_within(pose, anchor, yaw, 0, 0.0, 0.0, 1.3, 10.0, np.array([True, False]), target, ROOT)
    assert np.hypot(pose[ROOT, 0], pose[ROOT, 2]) <= 1.3 + 1e-9        # back inside
    assert np.allclose(pose[LEFT], foot)                                  # the held foot did not move
    assert 0.0 < abs(yaw[0]) <= 10.0
    assert np.allclose(anchor[0, [0, 2]], pose[ROOT, [0, 2]])             # the placement turned with the pose
    untouched = pose.copy()
    pivot_within(pose, anchor, yaw, 0, 0.0, 0.0, 1.0, 10.0, np.zeros(2, np.bool_), target, ROOT)
    assert np.array_equal(pose, untouched)                                # no held foot: nothing to turn about


def test_a_landing_toe_swept_along_the_ground_is_planted():
    fps = 120.0
    z = np.concatenate([np.linspace(0.0, 0.3, 12), np.full(24, 0.3)])   # 3.3 m/s, then still
    y = np.concatenate([np.full(12, 0.03), np.full(24, 0.03)])
    pos = np.zeros((36, 1, 3))
    pos[:, 0, 1], pos[:, 0, 2] = y, z
    slow_only = planted_frames(pos, 0, fps, 0.07, 2.0, 0, 0.0)
    swept = planted_frames(pos, 0, fps, 0.07, 2.0, 0, 0.045)
    assert not slow_only[:10].any() and slow_only[14:].all()
    assert swept.all()
