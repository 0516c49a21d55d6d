"""The `footvolley` command line. Bad input gives one line on stderr and exit status 2."""

from __future__ import annotations

import argparse
import json
import sys

from engine import EngineError
from game.errors import DataError, UsageError


def _impulse(text: str):
    """TICK:DVX,DVY,DVZ"""
    try:
        tick, _, vec = text.partition(":")
        values = [float(v) for v in vec.split(",")]
        if len(values) != 3 or int(tick) < 0:
            raise ValueError
        return int(tick), values
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected TICK:DVX,DVY,DVZ, got {text!r}") from None


def _nonnegative(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="footvolley",
        description="Ball-sport scenes from motion capture and a user's imitated kick.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    sim = sub.add_parser("simulate", help="run the simulation headless and report its state hash")
    sim.add_argument("--ticks", type=_nonnegative, required=True, help="fixed steps to run")
    sim.add_argument("--seed", type=_nonnegative, default=0, help="seed of the world's generator (default 0)")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.add_argument("--trace", action="store_true", help="include the state hash after every tick")
    sim.add_argument("--impulse", type=_impulse, action="append", default=[], metavar="TICK:DVX,DVY,DVZ",
                     help="push an input record on a tick (repeatable)")
    sim.add_argument("--record", metavar="FILE", help="write every input record to FILE")
    sim.add_argument("--replay", metavar="FILE", help="feed the input records of FILE")
    sim.add_argument("--restore", metavar="FILE", help="start from a snapshot instead of tick 0")
    sim.add_argument("--snapshot", metavar="FILE", help="save a snapshot to FILE (see --snapshot-at)")
    sim.add_argument("--snapshot-at", type=_nonnegative, metavar="K",
                     help="tick at which --snapshot is taken (default: the end)")

    play = sub.add_parser("play", help="open the game window")
    play.add_argument("--seed", type=_nonnegative, default=0)
    play.add_argument("--headless", action="store_true", help="render offscreen (EGL), no window")
    play.add_argument("--ticks", type=_nonnegative, help="stop after this many ticks")
    play.add_argument("--screenshot", metavar="OUT.png", help="with --headless: save the last frame")

    sub.add_parser("schedule", help="print the phases and systems of a tick with the data they touch")
    return parser


def cmd_simulate(args) -> int:
    from game.session import Session

    session = Session(seed=args.seed)
    if args.restore:
        session.restore(args.restore)
    if args.replay:
        session.inputs.load(args.replay, from_tick=session.world.tick)
    if args.record:
        session.inputs.record_to(args.record)
    for tick, vec in args.impulse:
        session.inputs.push("impulse", vec, tick=tick)
    start = session.world.tick
    end = start + args.ticks
    snap_at = args.snapshot_at if args.snapshot_at is not None else end
    if args.snapshot and not start <= snap_at <= end:
        raise UsageError(f"--snapshot-at {snap_at}: outside the run's ticks {start}..{end}")
    trace = [] if args.trace else None
    try:
        while session.world.tick < end:
            if args.snapshot and session.world.tick == snap_at:
                session.world.snapshot(args.snapshot)
            session.run(1, trace)
        if args.snapshot and snap_at == end:
            session.world.snapshot(args.snapshot)
    finally:
        session.inputs.close()
    report = {
        "ticks": args.ticks,
        "seed": session.world.seed,
        "start_tick": start,
        "tick": session.world.tick,
        "state_hash": session.world.state_hash(),
        "entities": int(session.world.entities.alive.sum()),
    }
    if trace is not None:
        report["hashes"] = trace
    if args.json:
        print(json.dumps(report))
    else:
        for key, value in report.items():
            if key != "hashes":
                print(f"{key}: {value}")
    return 0


def cmd_play(args) -> int:
    from game.play import play

    return play(args)


def cmd_schedule(args) -> int:
    from game.schedule import demo_schedule

    print(demo_schedule().describe())
    return 0


COMMANDS = {"simulate": cmd_simulate, "play": cmd_play, "schedule": cmd_schedule}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except (DataError, EngineError, UsageError) as exc:
        print(f"footvolley: error: {exc}", file=sys.stderr)
        return 2
