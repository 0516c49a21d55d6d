import json

from tests.support import ROOT, run_cli

SUBCOMMANDS = ("simulate", "play", "record", "sensors", "check", "schedule", "analyze", "pass", "db", "qa", "generate", "clips",
               "credits")


def test_help_lists_the_subcommands():
    r = run_cli("--help")
    assert r.returncode == 0
    for name in SUBCOMMANDS:
        assert name in r.stdout


def test_every_subcommand_answers_help():
    from game.cli import COMMANDS, build_parser

    assert set(COMMANDS) == set(SUBCOMMANDS)
    parser = build_parser()
    for name in SUBCOMMANDS:
        sub = parser._subparsers._group_actions[0].choices[name]
        assert sub.format_help().startswith("usage: footvolley " + name)


def test_simulate_json_is_deterministic_across_processes():
    a = run_cli("simulate", "--ticks", 240, "--seed", 8, "--json")
    b = run_cli("simulate", "--ticks", 240, "--seed", 8, "--json")
    assert a.returncode == b.returncode == 0
    ja, jb = json.loads(a.stdout), json.loads(b.stdout)
    assert ja == jb
    assert ja["ticks"] == 240 and ja["seed"] == 8 and len(ja["state_hash"]) == 32


def test_bad_flags_exit_with_status_2_and_one_message():
    for args in (["simulate", "--ticks", "-3"], ["simulate", "--ticks", "5", "--user-motion", "/nonexistent.bvh"],
                 ["simulate"], ["frobnicate"]):
        r = run_cli(*args)
        assert r.returncode == 2, args
        assert "error" in r.stderr
    r = run_cli("simulate", "--ticks", 10, "--snapshot", "x.snap", "--snapshot-at", 50)
    assert r.returncode == 2 and "--snapshot-at 50" in r.stderr
    assert not (ROOT / "x.snap").exists()


def test_schedule_prints_phases_in_order_with_each_system_s_resources():
    r = run_cli("schedule")
    assert r.returncode == 0
    phases = [line for line in r.stdout.splitlines() if line.startswith("[")]
    assert phases == ["[input]", "[sensor]", "[plan]", "[motion]", "[ball]", "[rules]"]  # no phase without systems
    rally = next(line for line in r.stdout.splitlines() if line.strip().startswith("rally:"))
    assert ("resources BallPhysics, ContactModel, FirstBounceMemo, FlightChoice, FootTables, MotionTables, PlanBudget, "
            "RallyRules" in rally)


def test_credits_carry_the_cmu_acknowledgement():
    r = run_cli("credits")
    assert r.returncode == 0
    assert "The data used in this project was obtained from mocap.cs.cmu.edu." in r.stdout
    assert "The database was created with funding from NSF EIA-0196217." in r.stdout
