"""The foot lock's IK on known legs: a reachable lock moves the foot rigidly; out of the
leg's reach the foot turns about its toe (the heel rising) up to max_pivot, then falls
short; a lock letting go lifts its foot on the way back and takes hold again only once
let go."""

import numpy as np
import pytest

from engine.motion.foot_ik import leg_reach, lock_feet, pivot_on_toe, release_step

LEGS = np.array([[0, 1, 2, 3], [5, 6, 7, 8]], np.int64)   # hip, knee, ankle, toe per leg
FOOT = np.zeros((2, 10), np.bool_)
FOOT[0, 2:5] = FOOT[1, 7:10] = True                        # the ankle and below (toe, toe end)
MAX_REACH, MAX_PIVOT = 0.98, 40.0


def leg(x=0.0, knee_forward=0.05):
    """One leg standing at x: hip 0.9 m up, thigh and shin 0.42 m, foot 0.15 m forward (+z)."""
    hip = np.array([x, 0.9, 0.0])
    knee = hip + np.array([0.0, -np.sqrt(0.42 ** 2 - knee_forward ** 2), knee_forward])
    ankle = knee + np.array([0.0, -np.sqrt(0.42 ** 2 - knee_forward ** 2), -knee_forward])
    toe = ankle + np.array([0.0, -0.06, 0.14])
    return [hip, knee, ankle, toe, toe + np.array([0.0, 0.0, 0.05])]


def pose(knee_forward=0.05):
    return np.array(leg(-0.1, knee_forward) + leg(0.1, knee_forward))


def lengths(p):
    return [np.linalg.norm(p[j] - p[j - 1]) for j in (1, 2, 3, 4, 6, 7, 8, 9)]


def turn_degrees(a, b):
    return np.degrees(np.arccos(np.clip(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


def test_a_reachable_lock_moves_the_foot_rigidly():
    p = pose(knee_forward=0.15)
    before = p.copy()
    target = p[3] + np.array([0.0, 0.0, 0.04])
    pivot_on_toe(p, LEGS[0], FOOT[0], *target, MAX_REACH, MAX_PIVOT)
    assert np.allclose(p[3], target, atol=1e-9)
    assert np.allclose(p[3] - p[2], before[3] - before[2], atol=1e-12)   # the foot as it was
    assert np.allclose(lengths(p), lengths(before), atol=1e-9)


def test_out_of_the_leg_s_reach_the_foot_turns_about_its_toe():
    p = pose(knee_forward=0.1)
    before = p.copy()
    reach = leg_reach(p, 0, 1, 2, MAX_REACH)
    target = p[3] + np.array([0.0, 0.0, -0.30])     # the body 30 cm ahead of its planted toe
    rigid_ankle = target - (p[3] - p[2])
    assert np.linalg.norm(rigid_ankle - p[0]) > reach   # moved rigidly, the foot would not be reached
    pivot_on_toe(p, LEGS[0], FOOT[0], *target, MAX_REACH, MAX_PIVOT)
    assert np.allclose(p[3], target, atol=1e-9)                           # the toe stays where it is held
    assert np.linalg.norm(p[2] - p[0]) == pytest.approx(reach, abs=1e-9)  # the leg as far as it goes
    assert np.allclose(lengths(p), lengths(before), atol=1e-9)
    assert (p[2, 1] - p[3, 1]) > (before[2, 1] - before[3, 1]) + 0.01   # the heel has risen
    assert 5.0 < turn_degrees(p[3] - p[2], before[3] - before[2]) < MAX_PIVOT
    assert np.array_equal(p[0], before[0]) and np.array_equal(p[5:], before[5:])   # the hip and the other leg stay


def test_the_turn_stops_at_max_pivot_and_the_foot_falls_short():
    p = pose(knee_forward=0.1)
    before = p.copy()
    target = p[3] + np.array([0.0, 0.0, -0.5])
    pivot_on_toe(p, LEGS[0], FOOT[0], *target, MAX_REACH, MAX_PIVOT)
    assert turn_degrees(p[3] - p[2], before[3] - before[2]) == pytest.approx(MAX_PIVOT, abs=1e-6)
    assert np.linalg.norm(p[3] - target) > 0.01
    assert np.allclose(lengths(p), lengths(before), atol=1e-9)


def test_a_foot_let_go_rises_most_half_way_and_not_at_all_at_the_ends():
    assert release_step(0.2, 1.0, 0.5) == 0.0 and release_step(0.2, 0.0, 0.5) == 0.0
    assert release_step(0.2, 0.5, 0.5) == pytest.approx(0.1)
    assert release_step(0.2, 0.25, 0.5) == pytest.approx(release_step(0.2, 0.75, 0.5))
    assert release_step(0.2, 0.9, 0.5) < release_step(0.2, 0.7, 0.5) < release_step(0.2, 0.5, 0.5)


def test_a_lock_letting_go_lifts_its_foot_and_holds_again_only_once_let_go():
    p = pose(knee_forward=0.15)
    clip_toe = p[3].copy()
    target = np.array([clip_toe + [0.0, 0.0, -0.2], p[8]])   # the left lock 20 cm behind where the clip has the toe
    weight, locked = np.array([0.5, 1.0]), np.array([False, True])
    down = np.array([True, True])   # the clip plants the left foot again mid-release
    lock_feet(p, down, target, weight, locked, LEGS, FOOT, 1.0 / 18.0, MAX_REACH, 0.4, -0.02, MAX_PIVOT, 0.5)
    assert not locked[0] and weight[0] == pytest.approx(0.5 - 1.0 / 18.0)   # still letting go
    assert p[3, 1] > clip_toe[1] + 0.05                                        # in the air, not along the ground
    assert locked[1] and np.allclose(p[8], target[1], atol=1e-9)               # the held foot stays put
    weight[0] = 0.0
    p = pose(knee_forward=0.15)
    lock_feet(p, down, target, weight, locked, LEGS, FOOT, 1.0 / 18.0, MAX_REACH, 0.4, -0.02, MAX_PIVOT, 0.5)
    assert locked[0] and weight[0] == 1.0 and np.allclose(target[0], p[3])   # let go: it takes hold where it is
