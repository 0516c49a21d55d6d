"""The motion-quality measures (engine/motion/quality.py) on cases whose answers are known."""

import numpy as np

from engine.motion import quality as q


def _toe(track_xz, heights):
    out = np.zeros((len(heights), 3))
    out[:, 0], out[:, 2] = np.asarray(track_xz)[:, 0], np.asarray(track_xz)[:, 1]
    out[:, 1] = heights
    return out


def test_runs_keep_only_long_enough_stretches():
    mask = np.array([0, 1, 1, 0, 1, 1, 1, 1, 0, 1], np.bool_)
    assert q.runs(mask, 3) == [(4, 7)]
    assert q.runs(mask, 1) == [(1, 2), (4, 7), (9, 9)]


def test_a_sliding_stance_drifts_by_its_slide_and_a_still_one_not_at_all():
    # 10 frames in the air, a 20-frame stance sliding 1 cm per frame along x, 10 in the air,
    # a 20-frame stance standing still, 10 in the air.
    heights = np.r_[np.full(10, 0.3), np.full(20, 0.02), np.full(10, 0.3), np.full(20, 0.02), np.full(10, 0.3)]
    x = np.r_[np.zeros(10), np.arange(20) * 0.01, np.full(10, 0.5), np.full(20, 0.7), np.full(10, 0.9)]
    toe = _toe(np.column_stack([x, np.zeros_like(x)]), heights)
    stances = q.stances(toe, 0.05, 12)
    assert stances == [(10, 29), (40, 59)]
    np.testing.assert_allclose(q.stance_drift(toe, stances), [0.19, 0.0], atol=1e-12)
    slip = q.stance_slip(toe, stances)
    assert slip.shape == (38,) and np.isclose(slip.max(), 0.01) and np.count_nonzero(slip) == 19
    assert q.stances(toe, 0.05, 21) == []   # shorter than the minimum: no stance


def test_a_joint_that_jumps_once_pops_on_that_frame_only():
    clips = np.zeros((30, 2, 3))
    clips[:, 0, 0] = np.arange(30) * 0.01          # joint 0 moves 1 cm per frame in the clips
    clips[15:, 1, 1] = 5.0                         # a jump at a clip boundary (frame 15) does not count
    limits = q.step_limits(clips, np.array([0, 15]))
    np.testing.assert_allclose(limits, [0.01, 0.0])
    scene = np.zeros((10, 2, 3))
    scene[:, 0, 0] = np.arange(10) * 0.012         # 1.2x its limit: not a pop at 1.5
    scene[6:, 0, 2] = 0.05                         # one frame's 5 cm flip
    assert q.pop_frames(scene, limits + 1e-9, 1.5).tolist() == [6]


def test_segment_distance_is_to_the_nearest_point_of_the_segment():
    a, b = np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    points = np.array([[0.5, 0.3, 0.0], [2.0, 0.0, 0.0], [-1.0, 0.0, 1.0]])
    d = [q.segment_distance(p, a, b) for p in points]          # beside it, past its end, before its start
    np.testing.assert_allclose(d, [0.3, 1.0, np.sqrt(2.0)])
    assert np.isclose(q.segment_distance(points[0], a, a), np.hypot(0.5, 0.3))   # a zero-length bone: a point


def test_clearance_finds_the_bone_the_ball_is_in_and_respects_exclusions():
    parents = np.array([-1, 0, 1])
    body = np.zeros((3, 3, 3))
    body[:, 1] = [0.0, 1.0, 0.0]                   # a vertical bone 0 -> 1 ...
    body[:, 2] = [0.0, 1.0, 1.0]                   # ... and a horizontal one 1 -> 2
    ball = np.array([[0.05, 0.5, 0.0], [0.0, 1.0, 0.6], [3.0, 3.0, 3.0]])
    bones = q.bones_of(parents, body)
    assert bones.tolist() == [1, 2]
    c = q.clearance(ball, body, parents, bones)
    np.testing.assert_allclose(c.gap[:2], [0.05, 0.0], atol=1e-12)
    assert c.bone[:2].tolist() == [1, 2]
    excluded = np.zeros((3, 3), np.bool_)
    excluded[1, 2] = True                          # the second bone masked on frame 1: the first is 0.6 away
    assert np.isclose(q.clearance(ball, body, parents, bones, excluded).gap[1], 0.6)


def test_percentiles_of_nothing_are_none():
    assert q.percentiles(np.zeros(0)) == {"median": None, "p95": None, "max": None, "count": 0}
    s = q.percentiles(np.arange(101, dtype=float))
    assert (s["median"], s["p95"], s["max"], s["count"]) == (50.0, 95.0, 100.0, 101)
