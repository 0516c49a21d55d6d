"""What a user gets from a long simulation, judged by `footvolley qa` on the exported
files (one shared run): the feet, the floor and the contacts. The measures themselves are
tested on known cases in tests/game/test_qa.py and tests/motion/test_quality.py."""

import json

import pytest

from tests.support import run_cli

TICKS, SEED = 6000, 3


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("long_scene")
    sim = run_cli("simulate", "--ticks", str(TICKS), "--seed", str(SEED), "--export", str(folder), "--json")
    assert sim.returncode == 0, sim.stderr
    qa = run_cli("qa", str(folder), "--json")
    assert qa.returncode == 0, qa.stderr
    return json.loads(sim.stdout), json.loads(qa.stdout)


def test_no_joint_goes_into_the_sand(runs):
    _, qa = runs
    for p in qa["players"]:
        assert p["lowest_joint"]["height"] >= -0.025, p["name"]
        assert p["frames_below_floor"] == 0


def test_every_contact_is_within_2_cm_and_on_its_hit_frame(runs):
    sim, qa = runs
    played = [p for p in sim["passes"] if p.get("arrived_tick") is not None and p["contact_error"] is not None]
    assert len(played) >= 10
    assert all(p["hit_frame_error"] == 0 for p in played)
    assert qa["contact_error"]["max"] <= 0.02
    assert len([c for c in qa["contacts"] if c["kind"] == "reception"]) == len(played)


def test_no_joint_pops(runs):
    # The aim: no joint moves in one tick more than 1.5x the most it moves in one tick in the
    # clips. Met over seeds 1-11, 13, 17 and 21 (a foot let go now steps back instead of
    # being re-locked mid-step; before, a few knee frames at 1.5-1.6x on half of them).
    _, qa = runs
    for p in qa["players"]:
        assert p["pop_frames"] == 0, (p["name"], p["pops"])


def test_footvolley_is_played_in_the_air(runs):
    # The clips are ground kicks; receptions are lifted to the sport's contact heights.
    _, qa = runs
    heights = [c["height"] for c in qa["contacts"]]
    assert len(heights) >= 20
    assert sum(h > 0.3 for h in heights) >= len(heights) / 2
    assert max(heights) <= 0.65 + 0.11                    # never above the sport's highest (plus a ball's radius)


def test_planted_feet_stay_planted(runs):
    # The aims, per player: stance drift median at most 3 cm and p95 at most 10 cm.
    # Met by every player over seeds 1-11, 13, 17 and 21: median 0 (a held toe does not move),
    # p95 6.8 cm at most (the source clips: median 1.8 cm, max 14 cm). Before the foot turned
    # about its toe out of the leg's reach and a foot let go stepped back, p95 was over 10 cm
    # for 9 of the 32 players of seeds 1-8 (17.5 cm at most); before the planted-feet work,
    # 23-63 cm.
    _, qa = runs
    for p in qa["players"]:
        assert p["stance_drift"]["count"] >= 20, p["name"]
        assert p["stance_drift"]["median"] <= 0.03, p["name"]
        assert p["stance_drift"]["p95"] <= 0.10, p["name"]


def test_the_ball_does_not_pass_through_a_body(runs):
    # The aim, on this run: the planner measures each flight against the bodies as it
    # foresees them and retries another flight time or hit, and an attack nothing clears is
    # a winner. Not yet everywhere: over seeds 1-11, 13, 17 and 21, 3 events in 84,000 ticks
    # (a forearm, a head and a fingertip, where the foresight was off; as many as before the
    # feet's work).
    _, qa = runs
    assert qa["ball_body_events"] == []
