"""The kick's displacement map and its leg IK (engine/motion/motion_warp.py), on known cases."""

import numpy as np
import pytest

from engine.motion.motion_warp import lift_leg, reachable_lift, warp_weight


def test_the_weight_rises_to_one_on_the_peak_and_falls_back_flat():
    w = [warp_weight(t, 10, 20, 40) for t in range(0, 50)]
    assert w[20] == 1.0 and w[10] == 0.0 and w[40] == 0.0 and max(w) == 1.0
    assert w[15] == pytest.approx(0.5) and w[30] == pytest.approx(0.5)      # half-way up, half-way down
    assert all(a <= b for a, b in zip(w[10:21], w[11:21]))                  # rising ...
    assert all(a >= b for a, b in zip(w[20:41], w[21:41]))                  # ... then falling
    assert w[19] > 0.97 and w[21] > 0.99                                    # flat at the peak (zero slope)
    assert w[11] < 0.03 and w[39] < 0.01                                    # and at both ends
    assert warp_weight(5, 5, 5, 9) == 1.0                                   # a peak on the first tick


LEG = np.array([0, 1, 2, 3])   # hip, knee, ankle, toe rows


def _leg():
    """Hip at 1 m, knee 0.45 m below, ankle 0.45 m below that; toe 0.15 m ahead."""
    pose = np.array([[0.0, 1.0, 0.0], [0.0, 0.55, 0.02], [0.0, 0.10, 0.0], [0.0, 0.05, 0.15]])
    return pose, np.array([False, False, True, True])


def test_lifting_a_leg_raises_ankle_and_foot_together_and_keeps_its_bones():
    pose, foot = _leg()
    before = pose.copy()
    short = lift_leg(pose, LEG, foot, 0.3, 0.98)
    assert short == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(pose[2] - before[2], [0.0, 0.3, 0.0], atol=1e-9)
    np.testing.assert_allclose(pose[3] - pose[2], before[3] - before[2], atol=1e-12)   # the foot moves rigidly
    for a, b in ((0, 1), (1, 2)):
        assert np.linalg.norm(pose[a] - pose[b]) == pytest.approx(np.linalg.norm(before[a] - before[b]))
    assert pose[1, 2] > before[1, 2]                                       # the knee bends the way it did, forwards


def test_a_leg_asked_beyond_its_reach_stops_short_and_says_how_far():
    pose, foot = _leg()
    short = lift_leg(pose, LEG, foot, -0.5, 0.98)                  # down, through the nearly straight leg
    assert short > 0.4
    # no straighter than the leg already was (0.9 m hip to ankle; max_reach alone would bend
    # it to 0.98 x 0.9, and the knee would snap back once the IK let go)
    assert np.linalg.norm(pose[2] - pose[0]) == pytest.approx(0.9, rel=1e-3)
    bent, foot = _leg()
    bent[2] = (0.0, 0.3, 0.2)                                       # a bent leg straightens to max_reach, no more
    legs = np.linalg.norm(bent[1] - bent[0]) + np.linalg.norm(bent[2] - bent[1])
    lift_leg(bent, LEG, foot, -0.5, 0.98)
    assert np.linalg.norm(bent[2] - bent[0]) == pytest.approx(0.98 * legs, rel=1e-6)


def test_reachable_lift_keeps_the_ankle_within_reach_and_the_knee_unfolded():
    hip, leg = np.array([0.0, 1.0, 0.0]), 0.9
    ankle = np.array([0.4, 0.1, 0.0])                                      # 0.9 below, 0.4 ahead
    assert reachable_lift(hip, ankle, 0.3, leg, 1.0, 0.5) == pytest.approx(0.3)     # wanted, and reachable
    # straight under the hip the fold limit (0.45 m from the hip) caps it: 0.9 - sqrt(0.45^2 - 0.4^2)
    under = np.array([0.4, 0.1, 0.0])
    assert reachable_lift(hip, under, 2.0, leg, 1.0, 0.5) == pytest.approx(0.9 - np.sqrt(0.45 ** 2 - 0.4 ** 2))
    assert reachable_lift(hip, np.array([1.0, 0.1, 0.0]), 0.3, leg, 1.0, 0.5) == 0.0   # out of reach already
    assert reachable_lift(hip, ankle, -0.2, leg, 1.0, 0.5) == 0.0                      # never pushed down
