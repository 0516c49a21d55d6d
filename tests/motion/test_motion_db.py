import json
import shutil
import warnings
from dataclasses import replace

import numpy as np
import pytest

from engine.motion import motion_db
from engine.motion.bvh import read_bvh
from engine.motion.kinematics import central_velocity, motion_positions
from engine.motion.motion_edit import crop, turn
from engine.motion.pose_features import pose_features
from engine.motion.transitions import pose_distance
from game.config import load_motions
from tests.support import ROOT, motions_variant, run_cli


@pytest.fixture(scope="module")
def spec():
    return load_motions()


@pytest.fixture(scope="module")
def db(spec):
    return motion_db.build(spec)


def test_counts_and_variants(db, spec):
    c = db.counts()
    sources = [x for x in spec.clips if x.derived_from is None]
    assert c["clips"] == 2 * len(spec.clips)
    assert c["variants"] == c["clips"] * len(spec.directions)
    assert c["derived_clips"] == 2 * (len(spec.clips) - len(sources))
    # Every kick clip (source, derived and mirrored) has at least one hit section.
    kick_clips = {i for i, n in enumerate(db.clip_names) if not n.startswith("10_04")}
    assert kick_clips <= set(db.hits.clip.tolist())
    # Each variant's yaw turns its clip's forward direction onto the variant's direction.
    turned = (db.clips.forward_yaw[db.variants.clip] + db.variants.yaw - db.variants.direction + 180) % 360 - 180
    assert np.allclose(turned, 0, atol=1e-9)
    assert np.all(db.clips.derived[db.hits.clip[db.hits.kick_class == 0]])  # every toss is a derived, slower kick


def test_a_pose_row_holds_the_runtime_skeleton_and_a_bigger_one_is_refused(db, spec):
    """Players' pose rows are exactly the runtime skeleton's width (MAX_JOINTS: no padding for
    the motion systems to stream); a database with more joints is one clear error."""
    from components.players import MAX_JOINTS
    from engine.motion.errors import MotionError
    from engine.motion.motion_tables import MotionTables

    assert len(db.joint_names) == MAX_JOINTS
    with pytest.raises(MotionError, match=f"the skeleton has {MAX_JOINTS} joints; players hold at most {MAX_JOINTS - 1}"):
        MotionTables(db, spec.playback, spec.transition, MAX_JOINTS - 1)


def test_the_nearest_variant_is_the_nearest_direction_across_the_wrap(db):
    rows = np.flatnonzero(db.variants.clip == 2)
    row_at = {float(d): int(r) for r, d in zip(rows, db.variants.direction[rows])}   # every 45 degrees
    assert db.nearest_variant(2, 30.0) == row_at[45.0]
    assert db.nearest_variant(2, -170.0) == row_at[180.0]      # 10 degrees away, across the wrap
    assert db.nearest_variant(2, 530.0) == row_at[180.0]       # 530 = 170: any turn, wrapped
    assert db.nearest_variant(2, 22.5) == row_at[0.0]          # a tie: the first of them


def test_classes_follow_the_speed_thresholds(db, spec):
    for v, k in zip(db.hits.v_max, db.hits.kick_class):
        top = spec.classes[k][1]
        low = spec.classes[k - 1][1] if k else 0.0
        assert low < v <= top


def test_transitions_are_the_brute_force_minimum(db, spec):
    tp = spec.transition
    rng = np.random.default_rng(0)
    n = db.links.clip.shape[0]
    for _ in range(6):
        i, j = rng.choice(n, 2, replace=False)
        a0, a1, b0, b1 = db.links.first[i], db.links.last[i], db.links.first[j], db.links.last[j]
        best = np.inf
        for a in range(a0, a1 - tp.window_frames + 2, tp.stride_frames):
            for b in range(b0, b1 - tp.window_frames + 2, tp.stride_frames):
                best = min(best, sum(pose_distance(db.feat_pos, db.feat_vel, a + k, b + k, tp.position_weight,
                                                   tp.velocity_weight) for k in range(tp.window_frames)))
        assert db.T_cost[i, j] == pytest.approx(best, rel=1e-12)
        a, b = db.T_from[i, j], db.T_to[i, j]
        assert a0 <= a and a + tp.window_frames - 1 <= a1 and b0 <= b and b + tp.window_frames - 1 <= b1
    assert np.all(np.isinf(np.diag(db.T_cost)))


def test_features_do_not_change_when_a_clip_is_turned(spec):
    m = crop(read_bvh(ROOT / "data" / "mocap" / "10_03.bvh"), 1, 362)
    sk = m.skeleton
    args = (sk.index(spec.root), sk.index(spec.left_hip), sk.index(spec.right_hip),
            np.array([sk.index(b) for b in spec.feature_bones]))

    def features(motion):
        pos, _ = motion_positions(motion, spec.metres_per_unit)
        return pose_features(pos, central_velocity(pos, motion.fps), *args)

    p0, v0, _ = features(m)
    p1, v1, _ = features(turn(m, 135.0, pivot_xz=(4.0, -2.0)))
    assert np.abs(p1 - p0).max() < 1e-9 and np.abs(v1 - v0).max() < 1e-7


def test_cache_loads_rebuilds_on_change_and_survives_corruption(tmp_path, monkeypatch, spec):
    monkeypatch.setenv("FOOTVOLLEY_CACHE_DIR", str(tmp_path / "cache"))
    first, path, built = motion_db.cached(spec)
    assert built and path.exists()
    again, path2, built2 = motion_db.cached(spec)
    assert not built2 and path2 == path and np.array_equal(again.T_cost, first.T_cost)

    tuned = replace(spec, transition=replace(spec.transition, window_frames=10))
    _, path3, built3 = motion_db.cached(tuned)
    assert built3 and path3 != path  # a parameter is part of the key

    clips_dir = tmp_path / "mocap"
    shutil.copytree(ROOT / "data" / "mocap", clips_dir)
    moved = replace(spec, clips=tuple(replace(c, path=str(clips_dir / (c.path.rsplit("/", 1)[1]))) for c in spec.clips))
    assert moved.fingerprint() == spec.fingerprint()  # same bytes, same key
    target = clips_dir / "10_04.bvh"
    target.write_text(target.read_text().replace("Frame Time: .0083333", "Frame Time: .0083334"))
    assert moved.fingerprint() != spec.fingerprint()  # a changed clip rebuilds

    path.write_bytes(b"PK\x03\x04garbage")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rebuilt, _, built4 = motion_db.cached(spec)
    assert built4 and any("corrupt motion database cache" in str(w.message) for w in caught)
    assert np.array_equal(rebuilt.T_cost, first.T_cost)


def test_db_and_analyze_commands(tmp_path):
    import os

    env_dir = tmp_path / "cache"
    os.environ["FOOTVOLLEY_CACHE_DIR"] = str(env_dir)
    try:
        built = run_cli("db", "build", "--json")
        info = run_cli("db", "info", "--json")
    finally:
        del os.environ["FOOTVOLLEY_CACHE_DIR"]
    assert built.returncode == 0 and info.returncode == 0, built.stderr + info.stderr
    b, i = json.loads(built.stdout), json.loads(info.stdout)
    assert b["built_now"] and not i["built_now"] and b["cache"] == i["cache"]
    assert i["variants"] == 8 * i["clips"] and i["transitions"] > 0 and i["bytes_on_disk"] > 0

    plot = tmp_path / "fig2.png"
    r = run_cli("analyze", ROOT / "data" / "mocap" / "10_05.bvh", "--json", "--plot", plot)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["frames"] == 437 and out["fps"] == pytest.approx(120, abs=1e-3)
    assert [k["foot"] for k in out["kicks"]] == ["right"]
    lo, hi = out["kicks"][0]["S_H"]
    assert lo <= 304 <= hi and out["S_H"] == [[lo, hi]] and out["feet"]["right"]["S_H"] == [[lo, hi]]
    assert set(out["feet"]) == {"left", "right"} and out["feet"]["left"]["S_H"] == []   # both feet looked at
    assert all(x in out["feet"]["right"] for x in ("F_H", "F_S", "S_B", "S_L"))
    assert all(a > hi or b < lo for a, b in out["S_L"])          # no link section overlaps the kick
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_analyze_finds_a_left_foot_kick_without_being_told(tmp_path, spec):
    """10_05 mirrored is a left-foot kick; analyze looks at both feet unless --bone says one."""
    from engine.motion.bvh import read_bvh, write_bvh
    from engine.motion.motion_edit import mirror

    left = tmp_path / "left_kick.bvh"
    write_bvh(mirror(read_bvh(ROOT / "data" / "mocap" / "10_05.bvh"), spec.mirror_prefixes), left)
    out = json.loads(run_cli("analyze", left, "--frames", "1,436", "--json").stdout)
    assert [(k["foot"], k["bone"]) for k in out["kicks"]] == [("left", "LeftToeBase_End")]
    lo, hi = out["kicks"][0]["S_H"]
    assert lo <= 304 <= hi
    only_right = json.loads(run_cli("analyze", left, "--frames", "1,436", "--bone", "RightToeBase_End",
                                    "--json").stdout)
    assert only_right["kicks"] == [] and list(only_right["feet"]) == ["right"]


def test_analyze_bad_input_exits_2(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 1 Qrotation\n}\nMOTION\nFrames: 0\nFrame Time: 1\n")
    r = run_cli("analyze", bad)
    assert r.returncode == 2 and "bad.bvh:5: unknown channel 'Qrotation'" in r.stderr
    r = run_cli("analyze", ROOT / "data" / "mocap" / "10_05.bvh", "--bone", "Tail")
    assert r.returncode == 2 and "--bone Tail" in r.stderr
    r = run_cli("analyze", ROOT / "data" / "mocap" / "10_05.bvh", "--frames", "400,900")
    assert r.returncode == 2 and "--frames 400,900" in r.stderr


def test_a_variant_kicks_towards_its_direction(db, spec):
    from engine.motion.placement import yaw_degrees

    hit = int(np.flatnonzero(np.array(db.clip_names)[db.hits.clip] == "10_03")[0])
    clip = int(db.hits.clip[hit])
    peak = int(db.hits.peak_frame[hit] - db.clip_start[clip])
    for v in np.flatnonzero(db.variants.clip == clip):
        m = db.variant_motion(int(v))
        pos, _ = motion_positions(m, spec.metres_per_unit)
        vel = central_velocity(pos, m.fps)
        kick = float(yaw_degrees(vel[peak, db.hits.bone[hit], [0, 2]]))
        expected = db.variants.direction[v] + db.hits.kick_yaw[hit]
        assert abs((kick - expected + 180) % 360 - 180) < 1e-6


def test_a_frame_range_past_the_clip_end_is_one_error(tmp_path):

    bad = motions_variant(tmp_path, "frames = [1, 801]", "frames = [1, 9000]")
    r = run_cli("db", "build", "--motions", bad)
    assert r.returncode == 2
    assert "10_01.bvh: frames [1, 9000] outside 0..801" in r.stderr and r.stderr.count("\n") == 1


def test_placed_turns_a_clip_about_the_vertical_and_stands_it_on_the_spot(db):
    """The planner's hit windows: a pure yaw about the clip's first root point, then moved
    to the stand (written out, not through numpy's BLAS, whose kernels differ by CPU)."""
    hit = 0
    clip = int(db.hits.clip[hit])
    frames = slice(0, 40)
    bone = int(db.hits.bone[hit])
    base, base_vel = db.placed(clip, frames, bone, float(db.clips.forward_yaw[clip]), (0.0, 0.0))
    turned, turned_vel = db.placed(clip, frames, bone, float(db.clips.forward_yaw[clip]) + 90.0, (2.0, -1.0))
    # +90 degrees from +Z towards +X: (x, y, z) -> (z, y, -x), then 2 m along x and -1 m along z
    assert np.allclose(turned, np.column_stack([base[:, 2] + 2.0, base[:, 1], -base[:, 0] - 1.0]), atol=1e-12)
    assert np.allclose(turned_vel, np.column_stack([base_vel[:, 2], base_vel[:, 1], -base_vel[:, 0]]), atol=1e-12)
