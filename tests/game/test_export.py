"""`simulate --export DIR`: a BVH per player that standard readers take and whose forward
kinematics gives back the drawn poses, and the ball's track."""

import csv
import json

import numpy as np
import pytest

from components.body import Position
from engine.motion.bvh import read_bvh
from engine.motion.kinematics import motion_positions
from game.export import SceneRecorder
from game.match import DEFAULT_USER_MOTION, Match
from game.user_motion import load_user_motion
from tests.support import run_cli

TICKS = 480


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    match = Match(seed=2)
    load_user_motion(match.inputs, DEFAULT_USER_MOTION, match.spec, 1.0 / match.world.dt)
    recorder = SceneRecorder(match)
    for _ in range(TICKS):
        match.step()
        recorder.capture()
    folder = tmp_path_factory.mktemp("export")
    return match, recorder, recorder.write(folder)


def test_each_player_bvh_gives_back_the_drawn_poses(scene):
    """The shown skeleton is rigid (bones kept at rest length), so a BVH of the clips' skeleton
    reproduces every drawn joint: its forward kinematics gives back the drawn poses."""
    match, recorder, files = scene
    poses = np.stack(recorder.joints)
    sk = match.db.skeleton()
    for k, name in enumerate(match.names):
        motion = read_bvh(files[k])
        assert files[k].endswith(f"player_{k}_{name}.bvh")
        assert motion.frames == TICKS and motion.frame_time == pytest.approx(match.world.dt)
        assert motion.skeleton.names == sk.names
        got, _ = motion_positions(motion, match.spec.metres_per_unit)
        assert np.abs(got - poses[:, k]).max() < 1e-6


def test_ball_track_csv_and_json_agree_with_the_simulation(scene):
    match, recorder, files = scene
    with open(files[-3], newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == TICKS and rows[0]["tick"] == "1" and rows[-1]["tick"] == str(TICKS)
    last = match.world.get(match.ball, Position.value)
    assert [float(rows[-1][c]) for c in "xyz"] == pytest.approx(list(last))
    data = json.load(open(files[-2]))
    assert data["columns"] == list(rows[0]) and len(data["rows"]) == TICKS
    assert any(r[-1] == 1 for r in data["rows"])            # the ball flew


def test_simulate_export_writes_the_folder(tmp_path):
    out = run_cli("simulate", "--ticks", 120, "--export", tmp_path / "scene", "--json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert len(report["exported"]) == 4 + 3   # a BVH per player, ball.csv, ball.json, scene.json
    assert all((tmp_path / "scene").joinpath(p.split("/")[-1]).exists() for p in report["exported"])
    bad = run_cli("simulate", "--ticks", 5, "--export", tmp_path / "scene" / "ball.csv")
    assert bad.returncode == 2 and "not a folder" in bad.stderr
