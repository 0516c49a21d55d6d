"""Hit sections on synthetic curves and on the real CMU kicks."""

import numpy as np
import pytest

from engine.motion.hit_analysis import HitParams, find_hits, link_sections, merge_close_peaks, motion_vector
from game.config import load_motions

# Fastest toe-tip frame of each kick: facts from data/mocap/README.md (not computed here).
FASTEST = {"10_01": 598, "10_02": 351, "10_03": 137, "10_05": 304, "10_06": 412}
NEXT_TO = 8  # frames: "an S_B next to the fastest frame" means within this many frames (67 ms)

PARAMS = HitParams(1, 1, 0.2, 5.0, 24, 60, 0.0)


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
    height = 0.05 + bump(n, 60, 6, 0.1) + bump(n, 200, 6, 0.5)  # first peak below threshold
    speed = bump(n, 70, 3, 4.0) + bump(n, 210, 3, 10.0) + bump(n, 225, 3, 8.0)
    fh, fs, hits = find_hits(height, speed, PARAMS)
    assert fh.tolist() == [200]  # 0.15 m peak is under the 0.2 m threshold
    assert fs.tolist() == [210]  # 4 m/s is under the minimum; 225 merged into the faster 210
    assert [h.F_S for h in hits] == [210]


def test_merge_keeps_the_faster_of_neighbours_repeatedly():
    values = np.zeros(100)
    peaks = np.array([10, 20, 28, 70], np.int64)
    values[peaks] = [5.0, 7.0, 6.0, 1.0]
    assert merge_close_peaks(peaks, values, 12).tolist() == [20, 70]
    assert merge_close_peaks(peaks, values, 5).tolist() == [10, 20, 28, 70]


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
