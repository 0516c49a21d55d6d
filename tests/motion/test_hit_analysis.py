"""Hit sections on synthetic curves and on the real CMU kicks."""

import dataclasses

import numpy as np
import pytest

from engine.motion.hit_analysis import HitParams, find_hits, landing_counts, link_sections, merge_close_peaks, motion_vector
from game.config import load_motions

# Fastest toe-tip frame of each kick: facts from data/mocap/README.md (not computed here).
FASTEST = {"10_01": 598, "10_02": 351, "10_03": 137, "10_05": 304, "10_06": 412}
NEXT_TO = 8  # frames: "an S_B next to the fastest frame" means within this many frames (67 ms)

PARAMS = HitParams(1, 1, 0.2, 5.0, 24, 60, 0.0, 0.1, 2.0)  # a foot is down at most 0.1 m high and 2 m/s


def bump(n, centre, width, height):
    f = np.arange(n)
    return height * np.exp(-0.5 * ((f - centre) / width) ** 2)


def test_sections_of_a_synthetic_kick():
    n = 200
    height = 0.05 + bump(n, 80, 8, 0.4) + bump(n, 120, 8, 0.3)  # backswing and follow-through
    speed = 1.0 + bump(n, 100, 4, 12.0)
    fh, fs, hits = find_hits(height, speed, PARAMS)
    assert fh.tolist() == [80, 120] and fs.tolist() == [100]
    assert len(hits) == 1
    hit = hits[0]
    assert hit.S_B == (80, 100) and hit.F_S == 100 and hit.F_H == (80, 120)
    assert hit.S_H[0] < 60 and hit.S_H[1] > 140  # from lift-off to landing
    assert link_sections(0, n - 1, hits, 5) == [(0, hit.S_H[0] - 1), (hit.S_H[1] + 1, n - 1)]
    assert link_sections(0, n - 1, hits, 10) == []  # both ends are shorter than 10 frames


def test_height_threshold_min_speed_and_merge_rules():
    n = 300
    height = 0.05 + bump(n, 60, 6, 0.1) + bump(n, 200, 20, 0.5)  # first peak below threshold; one flight
    speed = bump(n, 70, 3, 4.0) + bump(n, 210, 3, 10.0) + bump(n, 225, 3, 8.0)
    fh, fs, hits = find_hits(height, speed, PARAMS)
    assert fh.tolist() == [200]  # 0.15 m peak is under the 0.2 m threshold
    assert fs.tolist() == [210]  # 4 m/s is under the minimum; 225 merged into the faster 210
    assert [h.F_S for h in hits] == [210]


def test_merge_keeps_the_faster_of_neighbours_repeatedly():
    values = np.zeros(100)
    peaks = np.array([10, 20, 28, 70], np.int64)
    values[peaks] = [5.0, 7.0, 6.0, 1.0]
    none = np.zeros(101, np.int64)  # landing_counts of a foot never down
    assert merge_close_peaks(peaks, values, 12, none).tolist() == [20, 70]
    assert merge_close_peaks(peaks, values, 5, none).tolist() == [10, 20, 28, 70]


def test_merge_keeps_both_peaks_of_two_flights():
    """Two fast peaks with the foot down between them are two strikes, however close."""
    values = np.zeros(100)
    peaks = np.array([20, 28], np.int64)
    values[peaks] = [7.0, 6.0]
    down = np.zeros(100, bool)
    down[24] = True
    assert merge_close_peaks(peaks, values, 12, landing_counts(down)).tolist() == [20, 28]


def grounded(height):
    """Frames of a synthetic curve at or under PARAMS.landed_height: where a foot touches down."""
    return np.flatnonzero(height <= PARAMS.landed_height)


def test_a_flat_topped_swing_is_cut_from_lift_off_to_landing():
    """A swing that holds its top (as a 30 Hz stream resampled to 120 Hz does between two
    samples) still runs down to the sand on both sides: the descent does not stop on the top."""
    n = 240
    height = 0.05 + np.minimum(bump(n, 120, 15, 0.6), 0.4)
    speed = 1.0 + bump(n, 110, 4, 12.0)
    p = dataclasses.replace(PARAMS, descent_epsilon=0.001)
    fh, fs, (hit,) = find_hits(height, speed, p)
    low = grounded(height)
    lift_off, landing = low[low < 120].max(), low[low > 120].min()
    assert hit.S_H[0] <= lift_off and hit.S_H[1] >= landing
    assert height[hit.S_H[0]] <= p.landed_height and height[hit.S_H[1]] <= p.landed_height


def test_a_follow_through_bump_under_the_threshold_stays_in_the_kick():
    """The foot dips low but fast between the swing and a 0.12 m follow-through bump (10_06's
    shape): not a landing, so S_H runs to where the foot is down after the bump."""
    n = 260
    height = 0.02 + bump(n, 100, 8, 0.45) + bump(n, 140, 7, 0.12)
    speed = 1.0 + bump(n, 115, 12, 10.0)
    p = dataclasses.replace(PARAMS, descent_epsilon=0.001)
    fh, fs, (hit,) = find_hits(height, speed, p)
    assert fh.tolist() == [100]  # the bump is no F_H
    dip = 100 + int(np.argmin(height[100:140]))
    assert height[dip] <= p.landed_height and speed[dip] > p.landed_speed  # low but fast
    assert hit.S_H[1] >= grounded(height)[grounded(height) > 140].min()


def test_a_landing_between_two_strikes_makes_two_hits():
    """Two flights, each with its height and speed peak, nearer than the merge distance and
    the peak gap: two hits, because the foot is down between them (before, the slower speed
    peak was merged away and both height peaks joined the faster)."""
    n = 220
    height = 0.05 + bump(n, 80, 5, 0.4) + bump(n, 130, 5, 0.4)
    speed = 1.0 + bump(n, 85, 3, 10.0) + bump(n, 125, 3, 9.0)
    p = dataclasses.replace(PARAMS, merge_peaks_frames=60, descent_epsilon=0.001)
    fh, fs, hits = find_hits(height, speed, p)
    assert fh.tolist() == [80, 130] and fs.tolist() == [85, 125]
    assert [h.F_S for h in hits] == [85, 125] and [h.F_H for h in hits] == [(80,), (130,)]
    assert hits[0].S_H[1] < hits[1].S_H[0]


def test_no_speed_peak_no_hit():
    height = 0.05 + bump(100, 50, 5, 0.5)
    fh, fs, hits = find_hits(height, np.ones(100), PARAMS)
    assert fh.tolist() == [50] and fs.tolist() == [] and hits == []


def test_motion_vector_ignores_turning_and_root_travel():
    rng = np.random.default_rng(1)
    foot = np.cumsum(rng.normal(size=(40, 3)) * 0.02, axis=0)
    root = np.cumsum(rng.normal(size=(40, 3)) * 0.01, axis=0)
    base = motion_vector(foot, root, np.array([0.0, 1.0]), 16)
    assert base.shape == (16, 3) and np.all(base[0] == 0)
    a = np.deg2rad(70)
    rot = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    shift = np.array([5.0, 0.0, -3.0])
    turned = motion_vector(foot @ rot.T + shift, root @ rot.T + shift, np.array([np.sin(a), np.cos(a)]), 16)
    assert np.allclose(turned, base, atol=1e-12)


@pytest.fixture(scope="module")
def database():
    from engine.motion import motion_db

    return motion_db.build(load_motions())


@pytest.mark.parametrize("clip", sorted(FASTEST))
@pytest.mark.parametrize("mirrored", [False, True])
def test_real_kicks_have_an_S_H_around_the_fastest_frame(database, clip, mirrored):
    db = database
    name = clip + ("_mirror" if mirrored else "")
    ci = db.clip_names.index(name)
    start, first = int(db.clip_start[ci]), int(db.clips.file_first[ci])
    rows = np.flatnonzero(db.hits.clip == ci)
    fastest = FASTEST[clip]
    inside = [r for r in rows if db.hits.first[r] - start + first <= fastest <= db.hits.last[r] - start + first]
    assert len(inside) == 1, f"{name}: no single S_H holds frame {fastest}"
    r = inside[0]
    s_b = (db.hits.S_B_first[r] - start + first, db.hits.S_B_last[r] - start + first)
    gap = 0 if s_b[0] <= fastest <= s_b[1] else min(abs(fastest - s_b[0]), abs(fastest - s_b[1]))
    assert gap <= NEXT_TO, f"{name}: S_B {s_b} is {gap} frames from {fastest}"
    bone = db.joint_names[db.hits.bone[r]]
    assert bone == ("LeftToeBase_End" if mirrored else "RightToeBase_End")


def test_the_walk_has_no_hit_and_one_link_section(database):
    ci = database.clip_names.index("10_04")
    assert not np.any(database.hits.clip == ci)
    assert int(np.sum(database.links.clip == ci)) == 1
