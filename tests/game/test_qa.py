"""`footvolley qa` on a hand-built scene with a known skate, a known pop, a known ball in a
body and known contact errors (the measures on the exported files, as a user gets them)."""

import json

import numpy as np
import pytest

from engine.motion import motion_db
from game.config import load_motions
from game.export import SceneInfo, ScenePlayer, write_scene
from game.qa import event_role, run_qa
from tests.support import run_cli

TICKS = 240
RADIUS = 0.11


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    """Two players in a standing pose from the clips: A slides 20 cm along x on planted feet
    over ticks 120..239; B stands, is thrown 0.5 m for one frame (tick 150), and the ball
    flies through its chest on ticks 40..60. A pass from A's toe to B's toe, 3 cm short."""
    spec = load_motions()
    db, _, _ = motion_db.cached(spec)
    names = db.joint_names
    toes = [names.index("LeftToeBase"), names.index("RightToeBase")]
    still = int(np.flatnonzero((db.positions[:, toes, 1] < 0.04).all(axis=1))[0])  # both feet down
    pose = db.positions[still].copy()
    pose[:, [0, 2]] -= pose[names.index("Hips"), [0, 2]]
    poses = np.repeat(pose[None, None], TICKS, axis=0).repeat(2, axis=1)
    poses[:, 1, :, 0] += 3.0
    poses[120:, 0, :, 0] += np.linspace(0.0, 0.2, TICKS - 120)[:, None]
    poses[150, 1, :, 2] += 0.5
    ball = np.zeros((TICKS, 3))
    ball[:, 1] = 5.0                                            # far above everybody, unless below
    chest = poses[0, 1, names.index("Spine1")]
    ball[40:61] = chest + np.linspace(-0.6, 0.6, 21)[:, None] * np.array([0.0, 0.0, 1.0])
    toe_a, toe_b = names.index("RightToeBase_End"), names.index("LeftToeBase_End")
    ball[10] = poses[10, 0, toe_a] + np.array([0.0, RADIUS, 0.0])           # launch: touching, error 0
    ball[200] = poses[200, 1, toe_b] + np.array([0.0, RADIUS + 0.03, 0.0])  # reception: 3 cm off
    first_tick = 1
    rows = [(first_tick + k, (first_tick + k) / 120.0, *ball[k].tolist(), int(10 <= k <= 200)) for k in range(TICKS)]
    passes = [{"passer": 0, "receiver": 1, "class": "pass", "launch_tick": first_tick + 10,
               "arrival_tick": first_tick + 200, "passer_joint": "RightToeBase_End",
               "receiver_joint": "LeftToeBase_End", "bounces": 0}]
    folder = tmp_path_factory.mktemp("scene")
    write_scene(folder, poses, rows, SceneInfo(
        skeleton=db.skeleton(), metres_per_unit=spec.metres_per_unit, dt=1.0 / 120.0, first_tick=first_tick,
        sport="footvolley", ball_radius=RADIUS, players=[ScenePlayer(name="A", team=0), ScenePlayer(name="B", team=1)],
        passes=passes))
    return folder, first_tick


def test_qa_reports_the_known_skate_and_nothing_where_the_feet_hold(scene):
    report = run_qa(scene[0])
    a, b = report["players"]
    assert a["stance_drift"]["max"] == pytest.approx(0.2, abs=0.005)   # the slide, measured on the BVH
    assert b["stance_drift"]["max"] == pytest.approx(0.5, abs=0.01)    # B's one-frame throw moves its toes too
    assert report["aims"]["stance_drift_p95"]["met"] is False


def test_qa_reports_the_known_pop_and_the_ball_in_the_body(scene):
    folder, first_tick = scene
    report = run_qa(folder)
    a, b = report["players"]
    assert a["pop_frames"] == 0
    assert b["pop_frames"] == 2                              # out on tick 150 and back on 151
    assert {p["tick"] for p in b["pops"]} == {first_tick + 150, first_tick + 151}
    events = report["ball_body_events"]
    assert len(events) == 1 and events[0]["player"] == 1
    assert first_tick + 40 <= events[0]["first_tick"] <= events[0]["last_tick"] <= first_tick + 60
    assert events[0]["clearance"] < 0.0                       # the ball's centre inside the body
    assert events[0]["role"] == "receiver"                    # B receives the pass in flight
    assert report["aims"]["ball_body_events"] == {"value": 1, "aim": 0, "met": False}


def test_an_event_s_role_is_who_the_ball_went_into_for_the_pass_then_in_flight():
    passes = [{"passer": 0, "receiver": 1, "launch_tick": 10, "arrival_tick": 100},
              {"passer": 1, "receiver": 2, "launch_tick": 100, "arrival_tick": 180}]
    assert [event_role(passes, p, 50) for p in (0, 1, 2)] == ["passer", "receiver", "bystander"]
    assert event_role(passes, 1, 100) == "passer"             # its reception is the next pass's launch
    assert event_role(passes, 0, 181) == event_role(passes, 0, 5) == "dead ball"


def test_qa_reports_contact_errors_and_heights_at_both_ends_of_the_pass(scene):
    report = run_qa(scene[0])
    kick, reception = report["contacts"]
    assert (kick["kind"], reception["kind"]) == ("kick", "reception")
    assert kick["error"] == pytest.approx(0.0, abs=1e-3)
    assert reception["error"] == pytest.approx(0.03, abs=1e-3)
    assert report["kick_classes"]["pass"]["flight_seconds"]["max"] == pytest.approx(190 / 120.0)


def test_qa_reports_a_flight_outside_its_kick_class_s_window(scene):
    """The pass flies 190 ticks (1.58 s, inside footvolley's pass window) but tops out at
    5 m, over the window's 4.5 m; it never bounces."""
    report = run_qa(scene[0])
    (outside,) = report["flights_outside_window"]
    assert outside["pass"] == 0 and outside["class"] == "pass" and outside["bounces"] == 0
    assert outside["flight_seconds"] == pytest.approx(190 / 120.0) and outside["apex"] == pytest.approx(5.0)
    assert report["aims"]["flights_outside_window"] == {"value": 1, "aim": 0, "met": False}


def test_qa_cli_prints_json_and_draws_the_plot(scene, tmp_path):
    out = tmp_path / "qa.png"
    result = run_cli("qa", str(scene[0]), "--json", "--plot", str(out))
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert set(report["aims"]) == {"stance_drift_median", "stance_drift_p95", "lowest_joint", "pop_frames",
                                   "ball_body_events", "contact_error", "flights_outside_window"}
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("make, message", [
    (lambda d: None, "no scene.json"),
    (lambda d: (d / "scene.json").write_text("{"), "not a scene file"),
    (lambda d: (d / "scene.json").write_text(json.dumps({"format": "other"})), "format is not"),
    (lambda d: (d / "scene.json").write_text(json.dumps({"format": "footvolley-scene/1"})), "missing or bad entry"),
])
def test_qa_of_a_folder_that_is_no_scene_is_one_clear_error(tmp_path, make, message):
    make(tmp_path)
    result = run_cli("qa", str(tmp_path))
    assert result.returncode == 2
    assert message in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
