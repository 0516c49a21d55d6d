"""The `footvolley` command line. Bad input gives one line on stderr and exit status 2."""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import re
import sys
from typing import NoReturn

from engine.ecs import EngineError
from engine.ecs.rollback import DesyncError
from engine.net.session import SessionDesync
from game.config.sport import MAX_FLIGHT_SECONDS
from game.errors import DataError, UsageError


def _nonnegative(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {value}")
    return value


def _positive(text: str) -> int:
    value = _nonnegative(text)
    if value == 0:
        raise argparse.ArgumentTypeError("expected a number >= 1, got 0")
    return value


def _frame_range(text: str) -> tuple[int, int]:
    try:
        first, last = (int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected FIRST,LAST, got {text!r}") from None
    return first, last


def _point(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in metres, got {text!r}")
    return values


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def _flight_seconds(text: str) -> float:
    value = _seconds(text)
    if value > MAX_FLIGHT_SECONDS:
        raise argparse.ArgumentTypeError(f"expected at most {MAX_FLIGHT_SECONDS:g} seconds of flight, got {text!r}")
    return value


class _Parser(argparse.ArgumentParser):
    """argparse, with a bad flag reported as the CLI reports every bad input: one line, status 2."""

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


SENSOR_HELP = ("the user's sensor: replay:PATH (a capture, BVH or input recording), skf1-serial:PORT[@BAUD], "
               "skf1-udp:[HOST:]PORT, joycon[:L|R], dualshock, imu-serial:PORT[@BAUD], camera[:INDEX], video:FILE")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="footvolley",
        description="Ball-sport scenes from motion capture and a user's imitated kick.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    sim = sub.add_parser("simulate", help="play the sport's rally headless and report it")
    sim.add_argument("--ticks", type=_nonnegative, required=True, help="fixed steps to run")
    sim.add_argument("--seed", type=_nonnegative, default=0, help="seed of the world's generator (default 0)")
    sim.add_argument("--sport", metavar="FILE", help="sport file (default data/sports/footvolley.toml)")
    sim.add_argument("--teams", metavar="FILE", help="teams file: names, colours, the user's player "
                                                     "(default data/teams/default.toml; the sport's user player)")
    sim.add_argument("--user-motion", metavar="FILE",
                     help="the user's kicks: a BVH, or an input recording (default: the shipped recording)")
    sim.add_argument("--no-user", action="store_true", help="no user: every player follows the tactics")
    sim.add_argument("--sensor", metavar="SPEC", help=SENSOR_HELP + " (instead of --user-motion)")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.add_argument("--trace", action="store_true", help="include the state hash after every tick")
    sim.add_argument("--sync-test", type=_positive, metavar="D",
                     help="roll back D ticks on every tick and simulate them again: each must give the same state")
    sim.add_argument("--export", metavar="DIR", help="write the scene: a BVH per player, the ball's track (CSV, JSON)")
    sim.add_argument("--record", metavar="FILE", help="write every input record to FILE")
    sim.add_argument("--replay", metavar="FILE", help="feed the input records of FILE (instead of --user-motion)")
    sim.add_argument("--restore", metavar="FILE", help="start from a snapshot instead of tick 0")
    sim.add_argument("--snapshot", metavar="FILE", help="save a snapshot to FILE (see --snapshot-at)")
    sim.add_argument("--snapshot-at", type=_nonnegative, metavar="K",
                     help="tick at which --snapshot is taken (default: the end)")
    _clips_option(sim)
    _net_options(sim)

    play = sub.add_parser("play", help="open the game window")
    play.add_argument("--seed", type=_nonnegative, default=0)
    play.add_argument("--headless", action="store_true", help="render offscreen (EGL), no window")
    play.add_argument("--ticks", type=_nonnegative, help="stop after this many ticks")
    play.add_argument("--screenshot", metavar="OUT.png", help="with --headless: save the last frame")
    play.add_argument("--frames", metavar="DIR", help="with --headless: save frames into DIR (see --every)")
    play.add_argument("--every", type=_nonnegative, metavar="K", help="with --frames: every K-th tick (default 1)")
    play.add_argument("--sport", metavar="FILE", help="sport file (default data/sports/footvolley.toml)")
    play.add_argument("--teams", metavar="FILE", help="teams file (default data/teams/default.toml)")
    play.add_argument("--sensor", metavar="SPEC", help=SENSOR_HELP + " (default: the shipped recording)")
    _clips_option(play)
    play.add_argument("--camera", choices=("broadcast", "orbit"), default="broadcast",
                      help="the camera it starts with (V switches): following the play, or the whole court")
    _net_options(play)

    qa = sub.add_parser("qa", help="measure a scene's motion: skating, floor, pops, the ball in bodies, contacts")
    qa.add_argument("scene", nargs="?", metavar="SCENE_DIR",
                    help="a `simulate --export` folder (default: simulate a fresh scene and measure that)")
    qa.add_argument("--ticks", type=_nonnegative, default=6000, help="ticks of the fresh scene (default 6000)")
    qa.add_argument("--seed", type=_nonnegative, default=0, help="seed of the fresh scene (default 0)")
    qa.add_argument("--sport", metavar="FILE", help="sport file: the fresh scene's, and whose clips set the "
                                                    "joint-speed limits (default data/sports/footvolley.toml)")
    qa.add_argument("--json", action="store_true", help="print one JSON object (keys: README, `footvolley qa`)")
    qa.add_argument("--plot", metavar="OUT.png", help="draw the distributions")

    gen = sub.add_parser("generate", help="make many scenes unattended, on every core or on a Ray cluster")
    gen.add_argument("--scenes", type=_positive, required=True, metavar="N", help="how many scenes")
    gen.add_argument("--out", required=True, metavar="DIR", help="the library: a folder per scene, manifest.jsonl, "
                                                                 "summary.json (a rerun finishes what is missing)")
    gen.add_argument("--seed", type=_nonnegative, default=0, help="the run's seed: each scene's comes from it (default 0)")
    gen.add_argument("--ticks", type=_positive, default=6000, help="ticks per scene (default 6000, 50 s)")
    gen.add_argument("--sport", action="append", default=[], metavar="FILE",
                     help="a sport file; repeat for several (default data/sports/footvolley.toml)")
    gen.add_argument("--teams", action="append", default=[], metavar="FILE", help="a teams file; repeat for several")
    gen.add_argument("--user-motion", action="append", default=[], metavar="FILE|DIR",
                     help="the user's kicks: a BVH or input recording, or a folder of them; repeat for several "
                          "(default: the shipped recording)")
    gen.add_argument("--workers", type=_positive, default=os.cpu_count() or 1, metavar="K",
                     help="worker processes (default: every core); with a local --ray, its CPUs")
    gen.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                     help="run the scenes as Ray tasks: on a Ray started here, or on the cluster at ADDRESS")
    _clips_option(gen)
    gen.add_argument("--json", action="store_true", help="no progress bar: one JSON line per scene as it "
                                                         "finishes, then the summary")

    rec = sub.add_parser("record", help="capture a sensor's raw input to a file, for replay:FILE and for tests")
    rec.add_argument("--sensor", metavar="SPEC", required=True, help=SENSOR_HELP)
    rec.add_argument("--out", metavar="FILE", required=True, help="the capture to write (.fvcap)")
    rec.add_argument("--seconds", type=_seconds, metavar="S", help="stop after S seconds (default: Ctrl-C)")
    rec.add_argument("--frames", type=_nonnegative, metavar="N", help="stop after N good frames")
    rec.add_argument("--json", action="store_true", help="print the summary as one JSON object")

    sen = sub.add_parser("sensors", help="list connected serial ports, HID devices and cameras")
    sen.add_argument("--json", action="store_true", help="print one JSON object")

    chk = sub.add_parser("check", help="validate data files (sports, teams, motions, engine, sensors, BVH clips)")
    chk.add_argument("files", nargs="+", metavar="FILE")

    sub.add_parser("schedule", help="print the phases and systems of a tick with the data they touch")
    sub.add_parser("credits", help="who made the data and the method this game stands on")

    an = sub.add_parser("analyze", help="hit-bone analysis of one BVH clip: F_H, F_S, S_B, S_H, S_L, kicks")
    an.add_argument("clip", metavar="CLIP.bvh")
    an.add_argument("--bone", help="analyse this bone only (default: both feet's hit bones)")
    an.add_argument("--frames", type=_frame_range, metavar="FIRST,LAST", help="frame range to analyse")
    an.add_argument("--motions", metavar="FILE", help="motion data file (default data/motions/footvolley.toml)")
    an.add_argument("--json", action="store_true", help="print one JSON object")
    an.add_argument("--plot", metavar="OUT.png", help="draw the height and speed graphs with the sections")

    ps = sub.add_parser("pass", help="solve one pass: launch velocity, travel time, bounces, path")
    ps.add_argument("--from", dest="start", type=_point, required=True, metavar="X,Y,Z",
                    help="launch point in metres, Y up (with --passer: where the passer's foot meets the ball)")
    ps.add_argument("--to", dest="target", type=_point, required=True, metavar="X,Y,Z", help="target point")
    ps.add_argument("--bounces", type=_nonnegative, help="ground bounces (default: the sport's)")
    ps.add_argument("--time", type=_flight_seconds, metavar="T", help="travel time (default: least launch speed)")
    ps.add_argument("--kick", default="pass", help="kick class whose speed limit applies (default pass)")
    ps.add_argument("--passer", metavar="CLIP", help="a hit clip of the motion database: plan from its S_B")
    ps.add_argument("--sport", metavar="FILE", help="sport file (default data/sports/footvolley.toml)")
    ps.add_argument("--json", action="store_true", help="print one JSON object")
    ps.add_argument("--plot", metavar="OUT.png", help="draw the flight (with --passer: the paper's Fig. 6)")

    db = sub.add_parser("db", help="the motion database: build it, or print what it holds")
    db_sub = db.add_subparsers(dest="db_command", required=True, metavar="ACTION")
    for name, text in (("build", "build the database (always) and cache it"),
                       ("info", "print the database's counts, size and build time (building it if needed)")):
        p = db_sub.add_parser(name, help=text)
        p.add_argument("--motions", metavar="FILE", help="motion data file (default data/motions/footvolley.toml)")
        _clips_option(p)
        p.add_argument("--json", action="store_true", help="print one JSON object")

    cl = sub.add_parser("clips", help="your own clips: add a BVH from any tool, list them, remove one")
    cl_sub = cl.add_subparsers(dest="clips_command", required=True, metavar="ACTION")
    add = cl_sub.add_parser("add", help="retarget a BVH (any shipped convention and unit) into the library")
    add.add_argument("source", metavar="SOURCE.bvh")
    add.add_argument("--name", required=True, help="the clip's name in the database")
    add.add_argument("--foot", choices=("left", "right"), help="the kicking foot (default: the faster toe)")
    add.add_argument("--class", dest="kick_class", metavar="CLASS",
                     help="its kicks' class, toss, pass or attack (default: by their speed)")
    add.add_argument("--skeleton", metavar="FILE", help="its convention, a data/skeletons file (default: by its names)")
    rec_clip = cl_sub.add_parser("record", help="count down, record a sensor, and add each kick found as a clip")
    rec_clip.add_argument("--sensor", required=True, metavar="SPEC", help=SENSOR_HELP)
    rec_clip.add_argument("--name", required=True, help="the clips' names: NAME_1, NAME_2, ...")
    rec_clip.add_argument("--seconds", type=_seconds, default=10.0, help="how long to record (default 10)")
    rec_clip.add_argument("--countdown", type=_nonnegative, default=3, metavar="S",
                          help="seconds counted down before a live sensor records (default 3)")
    rec_clip.add_argument("--class", dest="kick_class", metavar="CLASS", help="the kicks' class (default: by speed)")
    for action, text in (("list", "the library's clips"), ("remove", "take a clip out of the library")):
        p = cl_sub.add_parser(action, help=text)
        if action == "remove":
            p.add_argument("name")
    for p in cl_sub.choices.values():
        p.add_argument("--clips", metavar="DIR", help="the library (default $FOOTVOLLEY_CLIPS or ~/.local/share/footvolley/clips)")
        p.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def _net_options(parser) -> None:
    parser.add_argument("--net", metavar="SPEC", help="share the match: host[:PORT], join:HOST:PORT or watch:HOST:PORT")
    parser.add_argument("--peers", type=_positive, metavar="N",
                        help="with --net host: the players in the session, the host's own among them (default 2)")
    parser.add_argument("--player", metavar="N|NAME",
                        help="with --net: the player this peer drives (default: the teams file's peers)")


def _clips_option(parser) -> None:
    parser.add_argument("--clips", nargs="?", const="", metavar="DIR",   # no folder: the user's library
                        help="join a clip library to the database (no DIR: $FOOTVOLLEY_CLIPS or "
                             "~/.local/share/footvolley/clips)")


def cmd_simulate(args) -> int:
    from game.clips import library_arg
    from game.export import SceneRecorder
    from game.match import Match
    from game.user_input import RealTime, UserInput

    if sum(x is not None for x in (args.replay, args.user_motion, args.sensor)) > 1 or (
            args.no_user and (args.user_motion or args.sensor)):
        raise UsageError("give at most one of --replay, --user-motion, --sensor, --no-user")
    if args.net:
        return _simulate_net(args)
    if args.peers is not None or args.player is not None:
        raise UsageError("--peers and --player go with --net")
    match = Match(seed=args.seed, sport_file=args.sport, teams_file=args.teams, clips=library_arg(args.clips))
    if args.restore:
        match.restore(args.restore)
    user = None
    if args.replay:
        match.inputs.load(args.replay, from_tick=match.world.tick)
        seats = match.inputs.about.get("seats")
        if seats is not None and match.world.tick == 0:   # a network session's: every peer's player driven
            match.drive(_recorded_seats(seats, len(match.players), args.replay))
    elif not args.no_user:
        user = UserInput(match, args.sensor, args.user_motion)
    if args.record:
        match.inputs.record_to(args.record)
    start = match.world.tick
    end = start + args.ticks
    snap_at = args.snapshot_at if args.snapshot_at is not None else end
    if args.snapshot and not start <= snap_at <= end:
        raise UsageError(f"--snapshot-at {snap_at}: outside the run's ticks {start}..{end}")
    trace: list[str] | None = [] if args.trace else None
    pace = RealTime(match.world.dt) if user is not None and user.live else None
    sync = match.sync_test(args.sync_test) if args.sync_test else None
    scene = SceneRecorder(match) if args.export else None
    try:
        while match.world.tick < end:
            if args.snapshot and match.world.tick == snap_at:
                match.snapshot(args.snapshot)
            if user is not None:
                user.pump(pace.wait(match.world.tick - start) if pace else None)
            match.run(1, trace)
            if scene is not None:
                scene.capture()
        if args.snapshot and snap_at == end:
            match.snapshot(args.snapshot)
    finally:
        match.inputs.close()
        # the sensor's status as the run left it: closing the source marks it disconnected
        sensor = user.status.as_dict() if user is not None and user.status is not None else None
        if user is not None:
            user.close()
    report = _run_report(match, args.ticks, start)
    if sensor is not None:
        report["sensor"] = sensor
    if sync is not None:
        report["sync_test"] = {"depth": sync.depth, "rollbacks": sync.rollbacks, "resimulated": sync.resimulated}
    if scene is not None:
        report["exported"] = scene.write(args.export)
    if trace is not None:
        report["hashes"] = trace
    if args.json:
        print(json.dumps(report))
    else:
        _print_run(report)
    return 0


def _run_report(match, ticks: int, start: int) -> dict:
    """What `simulate --json` says of a run, whatever ran it."""
    score, rallies = match.score()
    return {"ticks": ticks, "seed": match.world.seed, "sport": match.sport.name, "start_tick": start,
            "tick": match.world.tick, "state_hash": match.world.state_hash(), "score": score, "rallies": rallies,
            "passes": match.passes, "user_kicks": match.user_kicks}


def _print_run(report: dict) -> None:
    print(f"{report['sport']}: ticks {report['start_tick']}..{report['tick']}, seed {report['seed']}, "
          f"state {report['state_hash']}, score {report['score'][0]}:{report['score'][1]} "
          f"after {report['rallies']} rallies")
    for p in report["passes"]:
        err = "in flight" if p["contact_error"] is None else f"contact {p['contact_error'] * 100:+.2f} cm"
        if p["point_to"] is not None:
            err = f"a winner: point to team {p['point_to']}"
        who = "user" if p["D_m"] is not None else "tactics"
        print(f"  pass {p['passer']} -> {p['receiver']}: {p['clip']} ({p['foot']}, {p['class']}, {who}), "
              f"ticks {p['launch_tick']}..{p['arrival_tick']}, {p['bounces']} bounce(s), {err}")
    for k in report["user_kicks"]:
        print(f"  user kick ticks {k['start_tick']}..{k['end_tick']}: {k['foot']}, {k['v_max']:.1f} m/s "
              f"-> {k['clip']} at {k['direction']:g} deg, D_m {k['D_m']:.3f}")


def _recorded_seats(seats, players: int, where: str) -> tuple[int, ...]:
    if not (isinstance(seats, list) and all(isinstance(p, int) and 0 <= p < players for p in seats)
            and len(set(seats)) == len(seats)):
        raise UsageError(f"--replay {where}: bad seats in its header: {seats!r}")
    return tuple(seats)


def _simulate_net(args) -> int:
    """simulate --net: the run paced in real time, each peer's user input shared."""
    from game.clips import library_arg
    from game.match import Match
    from game.net import open_session
    from game.user_input import RealTime, UserInput

    refused = [flag for flag, value in (("--restore", args.restore), ("--replay", args.replay), ("--export", args.export),
                                        ("--sync-test", args.sync_test), ("--snapshot", args.snapshot),
                                        ("--trace", args.trace)) if value]
    if refused:
        raise UsageError(f"--net does not go with {', '.join(refused)}")
    session, match = open_session(args, lambda seed, seats: Match(seed=seed, sport_file=args.sport,
                                                                  teams_file=args.teams, clips=library_arg(args.clips),
                                                                  seats=seats))
    watching = session.local_seat < 0
    user = None if watching or args.no_user else UserInput(match, args.sensor, args.user_motion)
    if args.record:   # the confirmed input of every seat: `simulate --replay` gives this run's state
        match.inputs.record_to(args.record, {"seats": list(match.seats)})
    pace = RealTime(match.world.dt)
    frames = 0
    try:
        while not session.done(args.ticks):
            now = pace.wait(frames)
            frames += 1
            if user is not None:
                user.pump(now if user.live else None)
            session.advance(args.ticks)
        session.finish(args.ticks)
    finally:
        match.inputs.close()
        if user is not None:
            user.close()
        session.endpoint.close()
    report = dict(_run_report(match, args.ticks, 0), net=session.report())
    if args.json:
        print(json.dumps(report))
    else:
        net = report["net"]
        _print_run(report)
        print(f"  net {net['role']}: rtt {net['rtt']} ms, {net['rollbacks']} rollbacks (at most {net['max_rollback']} "
              f"ticks), waited {net['waits']} ticks, {net['resends']} input ticks sent again, "
              f"{sum(net['bad_packets'].values())} bad datagrams")
        for message in net["messages"]:
            print(f"  {message}")
    return 0


def cmd_qa(args) -> int:
    import tempfile

    from game.export import export_scene
    from game.qa import describe, plot_qa, run_qa

    with tempfile.TemporaryDirectory(prefix="footvolley-qa-") as fresh:
        if args.scene is None:
            export_scene(fresh, args.ticks, args.seed, args.sport)
        report = run_qa(args.scene or fresh, args.sport)
        if args.scene is None:
            report["scene"] = f"simulate --ticks {args.ticks} --seed {args.seed}"
    if args.plot:
        plot_qa(report, args.plot)
    print(json.dumps(report) if args.json else describe(report))
    return 0


def cmd_generate(args) -> int:
    from pathlib import Path

    from game.clips import library_arg
    from game.generate import GenerateRequest, generate

    library = library_arg(args.clips)
    request = GenerateRequest(scenes=args.scenes, out=Path(args.out), seed=args.seed, ticks=args.ticks,
                              sports=tuple(args.sport), teams=tuple(args.teams), user_motions=tuple(args.user_motion),
                              workers=args.workers, ray=args.ray, clips=None if library is None else str(library))
    say = (lambda line: print(json.dumps(line), flush=True)) if args.json else None
    try:
        report = generate(request, quiet=args.json, report_line=say)
    except KeyboardInterrupt:
        print(f"footvolley: generate stopped; the finished scenes are in {args.out}: the same command makes the rest",
              file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps(report))
    else:
        print(f"{args.out}: {report['done']} of {report['scenes']} scenes ({report['skipped']} there before), "
              f"{report['failed']} failed, {report['met']} meeting every qa aim")
        for name, d in report["qa"].items():
            print(f"  {name}: min {d['min']:.4g}, median {d['median']:.4g}, p95 {d['p95']:.4g}, max {d['max']:.4g}")
    return 1 if report["failed"] else 0   # some scenes failed (the manifest says why); a rerun tries them again


def cmd_play(args) -> int:
    from game.play import play

    return play(args)


def cmd_schedule(args) -> int:
    from game.schedule import match_schedule

    print(match_schedule().describe())
    return 0


def cmd_analyze(args) -> int:
    from game.motions import analyze_file, plot_analysis

    report = analyze_file(args.clip, args.bone, args.frames, args.motions)
    if args.plot:
        plot_analysis(report, args.plot)
    report.pop("_curves")
    if args.json:
        print(json.dumps(report))
    else:
        print(f"{report['file']}: {report['frames']} frames at {report['fps']:g} fps, "
              f"frames {report['range'][0]}..{report['range'][1]}")
        for foot, a in report["feet"].items():
            print(f"  {foot} foot ({a['bone']}):")
            for key in ("F_H", "F_S", "S_B", "S_H", "S_L"):
                print(f"    {key}: {a[key]}")
        print(f"  S_L (no foot kicking): {report['S_L']}")
        for k in report["kicks"]:
            print(f"  kick S_H {k['S_H']}: {k['class']}, {k['foot']} foot, v_max {k['v_max']:.2f} m/s")
    return 0


def cmd_pass(args) -> int:
    import numpy as np

    from game.passes import PassRequest, Unreachable, plan, plot_pass

    request = PassRequest(np.array(args.start), np.array(args.target), args.bounces, args.time, args.kick, args.passer)
    try:
        report = plan(request, args.sport)
    except Unreachable as exc:
        print(f"footvolley: unreachable: {exc}", file=sys.stderr)
        return 2
    if args.plot:
        plot_pass(report, args.plot)
    report.pop("_candidates", None)
    if args.json:
        print(json.dumps(report))
    else:
        v = report["launch_velocity"]
        print(f"launch velocity: ({v[0]:.4f}, {v[1]:.4f}, {v[2]:.4f}) m/s, {report['launch_speed']:.3f} m/s "
              f"(limit {report['speed_limit']:g} for {report['kick']})")
        print(f"travel time: {report['travel_time']:.4f} s ({report['travel_ticks']} ticks)")
        for t, b in zip(report["bounce_times"], report["bounces"]):
            print(f"bounce at {t:.4f} s: ({b[0]:.3f}, {b[1]:.3f}, {b[2]:.3f})")
        if "passer" in report:
            p = report["passer"]
            print(f"passer {p['clip']}: launch frame {p['launch_frame']} of {p['candidates']} candidates, "
                  f"closest {p['miss']:.3f} m from the target")
    return 0


def cmd_db(args) -> int:
    from game.clips import library_arg
    from game.motions import db_report

    report = db_report(args.motions, force=args.db_command == "build", clips=library_arg(args.clips))
    if args.json:
        print(json.dumps(report))
    else:
        for key, value in report.items():
            print(f"{key}: {value}")
    return 0


def cmd_record(args) -> int:
    from game.recording import record

    summary = record(args.sensor, args.out, args.seconds, args.frames)
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{summary['out']}: {summary['chunks']} chunks, {summary['frames']} frames, "
              f"{summary['dropped']} dropped, {summary['seconds']:.2f} s from {summary['sensor']}"
              + ("" if summary["connected"] else " (it never connected)"))
    return 0


def cmd_sensors(args) -> int:
    from game.recording import list_sensors

    found = list_sensors()
    if args.json:
        print(json.dumps(found))
        return 0
    print("serial ports:" if found["serial"] else "serial ports: none")
    for p in found["serial"]:
        ids = f"{p['vid']:04x}:{p['pid']:04x}" if p["vid"] is not None else "no USB id"
        print(f"  {p['device']}  {ids}  {p['description']}")
    print("HID devices:" if found["hid"] else "HID devices: none")
    for d in found["hid"]:
        known = f"  -> --sensor {d['sensor']}" if d["sensor"] else ""
        print(f"  {d['vid']:04x}:{d['pid']:04x}  {d['product']}  ({d['backend']}){known}")
    print("cameras:" if found["cameras"] else "cameras: none (or no camera extra)")
    for c in found["cameras"]:
        print(f"  {c['index']}  {c['width']}x{c['height']}  -> --sensor {c['sensor']}")
    return 0


def cmd_check(args) -> int:
    from game.config import check_file

    failed = 0
    for path in args.files:
        try:
            print(f"ok {path}: {check_file(path)}")
        except (DataError, EngineError) as exc:
            print(f"footvolley: error: {exc}", file=sys.stderr)
            failed += 1
    return 2 if failed else 0


def cmd_credits(args) -> int:
    from game.credits import CREDITS

    print(CREDITS)
    return 0


def _clips_record(args, folder) -> int:
    import time

    from game.clips import record_clips
    from game.config import load_motions

    quiet = args.json or not sys.stdout.isatty()
    if not args.sensor.startswith(("replay:", "video:")):   # a person is about to kick: give them time
        for k in range(args.countdown, 0, -1):
            if not quiet:
                print(f"{k}...", flush=True)
            time.sleep(1.0)
        if not quiet:
            print(f"stand still for a moment, then kick: recording {args.seconds:g} s", flush=True)
    clips = record_clips(args.sensor, args.name, load_motions(), folder, args.seconds, args.kick_class,
                         say=(lambda _: None) if args.json else print)
    added = [_clip_report(c) for c in clips]
    if args.json:
        print(json.dumps({"library": str(folder), "added": added}))
    else:
        for c in added:
            _print_clip(c, "a recorded kick")
    return 0


def _clip_report(clip) -> dict:
    """An added clip as `clips add` and `clips record` report it: its kicks as the database will hold them."""
    from game.motions import analyze_file

    kicks = analyze_file(str(clip.bvh), None, None, None)["kicks"]
    for k in kicks:
        k["class"] = clip.kick_class or k["class"]
    return {"name": clip.name, "file": str(clip.bvh), "frames": clip.frames, "foot": clip.foot,
            "class": clip.kick_class, "kicks": kicks}


def _print_clip(report: dict, source: str) -> None:
    print(f"{report['name']}: {report['file']} ({report['frames']} frames, {report['foot']} foot, from {source})")
    for k in report["kicks"]:
        print(f"  kick S_H {k['S_H']}: {k['class']}, {k['foot']} foot, v_max {k['v_max']:.2f} m/s")
    if not report["kicks"]:
        print("  no kick found: it joins the database as link motion only")


def cmd_clips(args) -> int:
    from game.clips import add_clip, library_dir, read_library, remove_clip
    from game.config import load_motions

    folder = library_dir(args.clips)
    if args.clips_command == "record":
        return _clips_record(args, folder)
    if args.clips_command == "add":
        report = _clip_report(add_clip(args.source, args.name, load_motions(), folder, args.foot, args.skeleton,
                                       args.kick_class))
        if args.json:
            print(json.dumps(report))
        else:
            _print_clip(report, args.source)
        return 0
    if args.clips_command == "remove":
        remove_clip(args.name, folder)
        if not args.json:
            print(f"removed {args.name} from {folder}")
        else:
            print(json.dumps({"removed": args.name, "library": str(folder)}))
        return 0
    clips = [{"name": c.name, "file": str(c.bvh), "frames": c.frames, "foot": c.foot, "class": c.kick_class,
              "source": c.source} for c in read_library(folder)]
    if args.json:
        print(json.dumps({"library": str(folder), "clips": clips}))
    else:
        print(f"{folder}: {len(clips)} clip{'s' if len(clips) != 1 else ''}")
        for c in clips:
            print(f"  {c['name']}: {c['frames']} frames, {c['foot']} foot, from {c['source']}")
    return 0


COMMANDS = {"credits": cmd_credits, "simulate": cmd_simulate, "play": cmd_play, "schedule": cmd_schedule, "analyze": cmd_analyze,
            "db": cmd_db, "pass": cmd_pass, "record": cmd_record, "qa": cmd_qa, "sensors": cmd_sensors,
            "check": cmd_check, "generate": cmd_generate, "clips": cmd_clips}


_POINT_OPTIONS = ("--from", "--to")
_NEGATIVE_POINT = re.compile(r"^-[\d.]")


def _glue_points(argv: list[str]) -> list[str]:
    """`--from -4,1,0` as `--from=-4,1,0`: argparse would take -4,1,0 for an option."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] in _POINT_OPTIONS and i + 1 < len(argv) and _NEGATIVE_POINT.match(argv[i + 1]):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(_glue_points(sys.argv[1:] if argv is None else list(argv)))
    logging.basicConfig(level=logging.WARNING, format="footvolley: %(message)s")  # sensor losses and stalls
    try:
        return COMMANDS[args.command](args)
    except SessionDesync as exc:   # two peers' confirmed states differ
        print(f"footvolley: {exc}", file=sys.stderr)
        return 1
    except DesyncError as exc:   # not bad input: the simulation broke its own determinism
        print(f"footvolley: sync test failed: {exc}", file=sys.stderr)
        return 1
    except (DataError, EngineError, UsageError) as exc:
        print(f"footvolley: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `footvolley db info | head`: the reader left early; nothing more to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
