"""Sports and teams are data: every shipped file validates, every sport plays 2,000 ticks,
and a bad file is one error naming the file and the key."""


import numpy as np
import pytest

from components.players import DrawnPose
from game.config import DATA_DIR, DataError, check_file, load_sport, load_teams
from game.match import DEFAULT_USER_MOTION, Match
from game.user_motion import load_user_motion
from tests.support import run_cli

SPORTS = sorted((DATA_DIR / "sports").glob("*.toml"))
TEAMS = sorted((DATA_DIR / "teams").glob("*.toml"))


def test_the_shipped_sports_are_the_issue_s():
    assert {p.stem for p in SPORTS} >= {"footvolley", "jokgu", "sepak_takraw", "paper_three", "paper_six"}


@pytest.mark.parametrize("path", SPORTS, ids=lambda p: p.stem)
def test_every_sport_plays_2000_ticks(path):
    match = Match(seed=3, sport_file=path, teams_file=DATA_DIR / "teams" / "default.toml"
                  if load_sport(path).name not in ("jokgu", "sepak_takraw") else DATA_DIR / "teams" / "seoul_bangkok.toml")
    load_user_motion(match.inputs, DEFAULT_USER_MOTION, match.spec, 1.0 / match.world.dt)
    match.run(2000)
    arrived = [p for p in match.passes if p["contact_error"] is not None]
    assert len(arrived) >= 3
    assert max(abs(p["contact_error"]) for p in arrived) <= 0.02
    assert all(p["bounces"] <= match.sport.rules.bounces_allowed for p in match.passes)
    teams = {p.team for p in match.sport.players}
    if len(teams) > 1:                                 # the ball crosses the net
        assert any(p["class"] == "attack" for p in match.passes)
    joints = match.world.column(DrawnPose.joints)
    assert np.isfinite(joints).all()


@pytest.mark.parametrize("path", SPORTS + TEAMS + [DATA_DIR / "engine.toml", DATA_DIR / "sensors.toml", DATA_DIR / "net.toml"],
                         ids=lambda p: p.name)
def test_every_shipped_data_file_validates(path):
    assert check_file(path)


def test_check_command(tmp_path):
    ok = run_cli("check", *SPORTS, *TEAMS)
    assert ok.returncode == 0 and ok.stdout.count("ok ") == len(SPORTS) + len(TEAMS)
    bad = tmp_path / "sports" / "broken.toml"
    bad.parent.mkdir()
    text = (DATA_DIR / "sports" / "footvolley.toml").read_text()
    bad.write_text(text.replace('motions = "../motions/footvolley.toml"',
                                f'motions = "{DATA_DIR / "motions" / "footvolley.toml"}"')
                   .replace("net_height = 2.2", "net_height = -1"))
    out = run_cli("check", bad)
    assert out.returncode == 2 and out.stdout == ""
    assert str(bad) in out.stderr and "court.net_height: expected a number in [0" in out.stderr


def sport_variant(tmp_path, old, new):
    text = (DATA_DIR / "sports" / "footvolley.toml").read_text()
    assert old in text, old
    path = tmp_path / "sport.toml"
    path.write_text(text.replace(old, new, 1).replace('"../motions/', f'"{DATA_DIR}/motions/'))
    return path


@pytest.mark.parametrize("old, new, message", [
    ("touches_per_side = 3", "touches_per_side = 1", "rally.order: a side kicks 2 times in a row; the rules allow 1"),
    ("bounces = 0 ", "bounces = 1 ", "rules.bounces_allowed: trajectory.bounces (1) is more"),
    ("attack = { seconds = [1.2, 1.7]", "attack = { seconds = [1.7, 1.2]",
     "flights.attack.seconds: expected [low, high] s with 0 <= low <= high <= 60, got [1.7, 1.2]"),
    ("toss = { seconds = [1.0, 1.8], apex = [2.0, 4.5] }", "toss = { seconds = [1.0, 1.8] }", "flights.toss.apex: missing"),
    ("spot = [-6.0, 1.5]", "spot = [-9.0, 1.5]", "players[1].spot: expected a point on the 16 x 8 m court"),
    ("surface = [214, 196, 150]", "surface = [214, 196, 350]", "court.surface: expected three integers from 0 to 255"),
])
def test_bad_sport_files_name_file_and_key(tmp_path, old, new, message):
    path = sport_variant(tmp_path, old, new)
    with pytest.raises(DataError) as info:
        load_sport(path)
    assert str(path) in str(info.value) and message in str(info.value)


def test_teams_name_the_players_and_the_user(tmp_path):
    sport = load_sport(DATA_DIR / "sports" / "jokgu.toml")
    teams = load_teams(DATA_DIR / "teams" / "seoul_bangkok.toml", sport)
    assert teams.names_for(sport)[:3] == ["Jisoo", "Minho", "Hana"]
    match = Match(seed=0, sport_file=DATA_DIR / "sports" / "sepak_takraw.toml",
                  teams_file=DATA_DIR / "teams" / "seoul_bangkok.toml")
    assert match.names[match.user_player] == "Jisoo" and match.user_player == 0
    small = tmp_path / "teams.toml"
    small.write_text('user = "A"\n[[teams]]\nname = "x"\ncolour = [1, 2, 3]\nplayers = ["A"]\n'
                     '[[teams]]\nname = "y"\ncolour = [1, 2, 3]\nplayers = ["B"]\n')
    with pytest.raises(DataError, match=r"teams\[0\].players: jokgu needs 4, got 1"):
        load_teams(small, sport)
    wrong_user = tmp_path / "teams2.toml"
    wrong_user.write_text(small.read_text().replace('user = "A"', 'user = "Z"'))
    with pytest.raises(DataError, match="user: expected one of the players"):
        load_teams(wrong_user)
