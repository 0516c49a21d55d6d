"""`--net`: a match shared with other peers (engine/net/session.py does the rollback).

    --net host[:PORT]        take seat 0 and wait for --peers players in all
    --net join:HOST:PORT     drive a player: --player N (a number or a name), else the first
                             of the teams file's `peers` nobody drives, else the first player
                             nobody drives
    --net watch:HOST:PORT    a spectator: the confirmed match, no input

A peer is admitted only if its protocol version, data files (engine, sport, motions,
teams) and simulation (the source of every module a tick runs, numpy's and numba's
versions) are the host's; the refusal names what differs, with both fingerprints. The
host's seed is the match's.
"""

from __future__ import annotations

import hashlib
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from engine.ecs.world import WorldState
from engine.net import protocol
from engine.net.endpoint import Endpoint, NetError, resolve
from engine.net.session import Role, SeatInfo, Session
from game.config.net import load_net
from game.errors import UsageError
from game.match import Match

ROOT = Path(__file__).resolve().parent.parent
SIMULATION_SOURCES = ("engine", "components", "systems", "game/match.py", "game/plugins.py", "game/schedule.py",
                      "game/players.py")


@dataclass(frozen=True)
class NetSpec:
    role: Role
    host: str
    port: int


def parse_net(text: str, default_port: int) -> NetSpec:
    """A --net value; UsageError naming what is wrong."""
    kind, _, rest = text.partition(":")
    try:
        if kind == "host":
            port = int(rest) if rest else default_port
            if not 0 <= port <= 65535:
                raise ValueError
            return NetSpec(Role.HOST, "0.0.0.0", port)
        if kind in ("join", "watch"):
            host, _, port_text = rest.rpartition(":")
            port = int(port_text)
            if not host or not 1 <= port <= 65535:
                raise ValueError
            return NetSpec(Role.PLAYER if kind == "join" else Role.SPECTATOR, host, port)
    except ValueError:
        pass
    raise UsageError(f"--net {text}: expected host[:PORT], join:HOST:PORT or watch:HOST:PORT")


def simulation_fingerprint() -> str:
    """A digest of everything a tick runs: our simulation's source files and the versions of
    the libraries that compute it."""
    import numba
    import numpy

    h = hashlib.blake2b(digest_size=16)
    h.update(f"numpy {numpy.__version__} numba {numba.__version__}".encode())
    for name in SIMULATION_SOURCES:
        where = ROOT / name
        files = sorted(where.rglob("*.py")) if where.is_dir() else [where]
        for f in files:
            h.update(str(f.relative_to(ROOT)).encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def fingerprint(match: Match) -> dict[str, str]:
    """What two peers must share: the data files' digests and the simulation's."""
    data = {k: v for k, v in match.fingerprint().items() if k != "user_player"}
    return {**data, "simulation": simulation_fingerprint()}


def source_files(match: Match) -> dict[str, str]:
    return {"sport": str(match.sport.path), "teams": str(match.teams.path)}


def differences(ours: dict[str, str], theirs: Any, our_files: dict[str, str], their_files: Any) -> str | None:
    """What differs between two fingerprints, both values (and files) named; None if nothing."""
    if not isinstance(theirs, dict):
        return "no fingerprint"
    their_files = their_files if isinstance(their_files, dict) else {}
    wrong = []
    for key in sorted(set(ours) | set(theirs)):
        if ours.get(key) != theirs.get(key):
            where = f" ({our_files[key]} / {their_files.get(key, '?')})" if key in our_files else ""
            wrong.append(f"{key} differs: the host's {str(ours.get(key))[:12]}, the peer's {str(theirs.get(key))[:12]}{where}")
    return "; ".join(wrong) or None


def player_number(text: str | None, match: Match) -> int | None:
    """--player: a number in the sport's order or a player's name."""
    if text is None:
        return None
    if text.isdigit() and int(text) < len(match.names):
        return int(text)
    if text in match.names:
        return match.names.index(text)
    raise UsageError(f"--player {text}: expected a number below {len(match.names)} or one of {', '.join(match.names)}")


class NetMatch:
    """A Match as a session's Simulation (engine.net.session)."""

    def __init__(self, match: Match):
        self.match = match
        self.world, self.inputs = match.world, match.inputs

    def run_inputs(self, inputs: dict) -> None:
        self.match.run_inputs(inputs)

    def rewound(self, tick: int) -> None:
        self.match.rewound(tick)

    def state_bytes(self, state: WorldState) -> bytes:
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "state.snapshot"
            self.match.snapshot(path, state)
            return path.read_bytes()

    def load_state_bytes(self, data: bytes) -> None:
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "state.snapshot"
            path.write_bytes(data)
            self.match.restore(path)

    def write_snapshot(self, state: WorldState, path: str) -> None:
        self.match.snapshot(path, state)


def open_session(args, build) -> tuple[Session, Match]:
    """The session --net asks for, its match built by `build(seed, seats)` (a Match with
    nobody driven yet): the host builds it first and waits for its peers, a joiner asks the
    host in and builds it with the host's seed. Ready to advance."""
    net = load_net()
    spec = parse_net(args.net, net.port)
    if spec.role is not Role.HOST and args.peers is not None:
        raise UsageError("--peers is the host's: how many players its session waits for")
    clock = time.monotonic

    def say(text: str) -> None:   # progress on stderr (the JSON, if asked for, is stdout's)
        print(f"net: {text}", file=sys.stderr, flush=True)

    if spec.role is Role.HOST:
        match = build(args.seed, ())
        endpoint = Endpoint((spec.host, spec.port))
        session = Session(Role.HOST, endpoint, net.session, match.world.dt, clock)
        ours, files = fingerprint(match), source_files(match)
        wanted = [match.names.index(n) for n in match.teams.peers if n in match.names]
        own = player_number(args.player, match)
        own = (wanted[0] if wanted else match.user_player) if own is None else own
        if own < 0:
            raise UsageError("--net host: the sport has no user player: give --player")

        def admit(hello: dict[str, Any], seats: list[SeatInfo]) -> dict[str, Any] | str:
            if hello.get("version") != protocol.VERSION:
                return f"protocol version {hello.get('version')}; this host speaks version {protocol.VERSION}"
            wrong = differences(ours, hello.get("fingerprint"), files, hello.get("files"))
            if wrong:
                return wrong
            if hello.get("role") == "watch":
                return {"name": str(hello.get("name") or "spectator")[:40]}
            taken = {s.player for s in seats}
            asked = hello.get("player")
            if isinstance(asked, int) and 0 <= asked < len(match.names):
                return {"player": asked, "name": match.names[asked]}
            free = [p for p in wanted + list(range(len(match.names))) if p not in taken]   # the teams file's first
            if not free:
                return "every player is driven"
            return {"player": free[0], "name": match.names[free[0]]}

        session.open_lobby(SeatInfo(own, match.names[own]), admit)
        session.set_welcome({"seed": match.world.seed})
        peers = args.peers or 2
        say(f"hosting on UDP port {endpoint.address[1]}; waiting for {peers - 1} more player(s)")
        seats = session.lobby(peers, say)
        match.drive(tuple(s.player for s in seats))
    else:
        probe = build(args.seed, ())   # the data files as this peer has them, for the handshake
        session = Session(spec.role, Endpoint(("0.0.0.0", 0)), net.session, probe.world.dt, clock)
        hello = {"version": protocol.VERSION, "fingerprint": fingerprint(probe), "files": source_files(probe),
                 "player": player_number(args.player, probe)}
        welcome = session.handshake(resolve(spec.host, spec.port), hello)
        seed = welcome.get("seed")
        players = [s.player for s in session.seats]
        if not (isinstance(seed, int) and seed >= 0 and len(set(players)) == len(players)
                and all(0 <= p < len(probe.names) for p in players)):
            raise NetError(f"the host {spec.host}:{spec.port} sent a welcome this peer cannot play: seed {seed!r}, "
                           f"players {players}")
        match = probe if seed == probe.world.seed else build(seed, ())
        match.drive(tuple(s.player for s in session.seats))   # the host's seats: a restored state is checked against them
        where = "watching" if spec.role is Role.SPECTATOR else f"playing {session.seats[session.local_seat].name}"
        say(f"joined {spec.host}:{spec.port}, {where}")
    session.attach(NetMatch(match))
    session.start()
    say(f"the match starts at tick {match.world.tick}")
    return session, match


def net_lines(report: dict[str, Any]) -> list[str]:
    """The HUD's lines for the session: each peer, its ping, rollbacks a second, ticks waited."""
    peers = []
    for p in report["peers"]:
        state = "you" if p["here"] else (f"{p['rtt_ms']:.0f} ms" if p["rtt_ms"] is not None else "...")
        if not p["connected"]:
            state = "gone: tactics"
        peers.append(f"{p['name']} ({state})")
    return [f"Net {report['role']}: " + ", ".join(peers) +
            f"   rollbacks {report['rollbacks_per_second']:.1f}/s, waited {report['waits']} ticks"]

