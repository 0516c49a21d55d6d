"""A footvolley match: the world assembled from the sport file, the motion database and
the user's stream, and a record of what happened (for `simulate --json`)."""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from components.ball import Ball, BallArrived
from components.body import Position, Velocity
from components.rally import SERVE, PassPlanned, PlayerNumber, Rally
from components.user import KickChoice, UserKickDetected, UserStream
from engine.ecs import NULL, InputQueue, World
from engine.ecs.rollback import SyncTest
from engine.ecs.world import WorldState
from engine.motion import motion_db
from engine.motion.foot_ik import FootTables
from engine.motion.motion_db import side_of
from engine.motion.motion_tables import MotionTables
from game.config import DATA_DIR, TEAMS_FILE, load_engine, load_motions, load_sport, load_teams
from game.config.engine import ENGINE_FILE
from game.errors import DataError
from game.players import player_components
from game.plugins import match_plugins
from game.schedule import match_schedule

DEFAULT_USER_MOTION = DATA_DIR / "user" / "default_kicks.rec"


MATCH_SPACING = 12.0  # m along the net between the courts when one world holds several matches


class Match:
    def __init__(self, seed: int = 0, sport_file: str | Path | None = None, matches: int = 1,
                 teams_file: str | Path | None = None, clips: Path | None = None,
                 seats: tuple[int, ...] | None = None):
        self.engine = load_engine()
        self.sport = load_sport(sport_file) if sport_file else load_sport()
        self.teams = load_teams(teams_file or TEAMS_FILE, self.sport)
        self.names = self.teams.names_for(self.sport)
        if teams_file is None:
            self.user_player = self.sport.user_player   # the sport's own choice
        elif self.teams.user in self.names:
            self.user_player = self.names.index(self.teams.user)
        else:
            raise DataError(f"{self.teams.path}: user: {self.teams.user} does not play in {self.sport.name} "
                            f"(its players: {', '.join(self.names)})")
        # seat k's user drives player seats[k]: the one user alone, each peer's in a network session
        self.seats = seats if seats is not None else (() if self.user_player < 0 else (self.user_player,))
        self.spec = load_motions(self.sport.motions)
        if clips is not None:   # the user's clip library joins the shipped clips
            from game.clips import with_library

            self.spec = with_library(self.spec, clips)
        self.db, _, _ = motion_db.cached(self.spec)
        self.world = World(seed=seed, dt=1.0 / self.engine.clock.tick_hz)
        w = self.world
        plugins = match_plugins(self.sport, self.db, self.spec, self.engine)
        for plugin in plugins:
            w.add_plugin(plugin)
        for k in range(matches):
            self._spawn_match(k)
        self.match, self.ball, self.players = self.matches[0]
        self.inputs = InputQueue(tuple(c for p in plugins for c in p.inputs))
        schedule = match_schedule()
        schedule.check_plugins(plugins)
        self._bound = schedule.bind(w)
        self._run_tick: Callable[..., None] = self._bound.run_tick   # SyncTest.advance under a sync test
        self.passes: list[dict] = []
        self.user_kicks: list[dict] = []
        self._by_pass: dict[int, dict[str, Any]] = {}

    def _spawn_match(self, k: int) -> None:
        """Match k's players, ball and rally, its court moved k * MATCH_SPACING along the net;
        the users drive players of match 0 only."""
        w, tables = self.world, self.world.resource(MotionTables)
        shift = np.array([0.0, k * MATCH_SPACING])
        match = w.spawn()
        first = np.array(self.sport.players[0].spot) + shift
        ball = w.spawn({Ball: {"in_flight": False}, Position: {"value": (first[0], self.sport.physics.radius, first[1])},
                        Velocity: {"value": (0.0, 0.0, 0.0)}})
        players = []
        for i, p in enumerate(self.sport.players):
            comps = player_components(tables, w.resource(FootTables), p.team, np.array(p.spot) + shift, p.home_yaw)
            comps[PlayerNumber] = {"match": match, "number": i}
            comps[KickChoice] = {"hit": -1, "d_m": float("nan"), "aim": float("nan")}
            if k == 0 and i in self.seats:
                comps[UserStream] = {"seat": self.seats.index(i)}
            players.append(w.spawn(comps))
        w.insert(match, Rally, ball=ball, state=SERVE, pending=NULL, next_hit=-1, next_dm=float("nan"),
                 next_aim=float("nan"), next_receiver=-1,
                 serve_tick=0)  # planned at once; the serve delay is the server holding the ball
        self.matches = getattr(self, "matches", []) + [(match, ball, players)]

    def step(self, timings: dict | None = None) -> None:
        self.run_inputs(self.inputs.drain(self.world.tick), timings)

    def run_inputs(self, inputs: dict, timings: dict | None = None) -> None:
        """One tick with these inputs (a network session's merged ones, or the queue's)."""
        self._run_tick(inputs, timings)
        self.inputs.next_tick = self.world.tick
        self._note_events()

    def drive(self, seats: tuple[int, ...]) -> None:
        """Before the first tick: seat k's user drives player seats[k] (a network session's
        seats, known once every peer has joined). Every peer does this the same way."""
        w = self.world
        for entity in w.query(UserStream).entities.tolist():
            w.remove(entity, UserStream)
        self.seats = seats
        for seat, number in enumerate(seats):
            w.insert(self.players[number], UserStream, seat=seat)

    def rewound(self, tick: int) -> None:
        """The world went back to `tick` (a rollback): forget what the report says happened
        from then on; simulating the ticks again says it anew."""
        self._by_pass = {k: v for k, v in self._by_pass.items() if v["planned_tick"] < tick}
        self.passes = [e for e in self.passes if e["planned_tick"] < tick]
        for entry in self.passes:
            if entry.get("arrived_tick", -1) >= tick:
                entry["contact_error"] = None
                del entry["arrived_tick"], entry["hit_frame_error"]
        self.user_kicks = [k for k in self.user_kicks if k["detected_tick"] < tick]

    def sync_test(self, depth: int) -> SyncTest:
        """From now on every tick is checked by rolling back `depth` ticks and simulating them
        again (engine.ecs.rollback); a tick that comes out differently raises DesyncError."""
        test = SyncTest(self.world, self._bound.run_tick, depth)
        self._run_tick = test.advance
        return test

    def run(self, ticks: int, trace: list | None = None) -> None:
        for _ in range(ticks):
            self.step()
            if trace is not None:
                trace.append(self.world.state_hash())

    def fingerprint(self) -> dict[str, str]:
        """What this match's state is made from: the data files' contents (a snapshot made
        from other files is refused rather than continued with the wrong numbers)."""
        def digest(path) -> str:
            return hashlib.sha256(Path(path).read_bytes()).hexdigest()

        # the motion file's bytes (its playback and foot locks change the motion, not the
        # database) and the database's key (every clip's bytes, the user's library too)
        motions = hashlib.sha256((digest(self.spec.source) + self.spec.fingerprint()).encode()).hexdigest()
        return {"engine": digest(ENGINE_FILE), "sport": digest(self.sport.path), "motions": motions,
                "teams": digest(self.teams.path), "user_player": ",".join(map(str, self.seats)) or "-1"}

    def snapshot(self, path, state: WorldState | None = None) -> None:
        """The world (or `state`, one it saved) as a snapshot file, with this match's fingerprint."""
        self.world.snapshot(path, self.fingerprint(), state)

    def restore(self, path) -> None:
        self.world.restore(path, self.fingerprint())
        self.inputs.next_tick = self.world.tick

    def score(self) -> tuple[list[int], int]:
        """(points of teams 0 and 1, rallies played to a point) of the first match."""
        return self.world.get(self.match, Rally.score).tolist(), int(self.world.get(self.match, Rally.rallies))

    def _note_events(self) -> None:
        """The report of what happened; read after the tick, never by the simulation."""
        db, w = self.db, self.world
        if not (len(w.events(PassPlanned)) or len(w.events(BallArrived)) or len(w.events(UserKickDetected))):
            return   # most ticks
        planned = w.events(PassPlanned).current()
        for i in range(planned["pending_pass"].shape[0]):
            hit = int(planned["hit"][i])
            entry: dict[str, Any] = {
                "passer": int(planned["passer"][i]), "receiver": int(planned["receiver"][i]),
                "clip": db.clip_names[int(db.hits.clip[hit])], "hit": hit, "variant": int(planned["variant"][i]),
                "direction": float(db.variants.direction[int(planned["variant"][i])]),
                "foot": side_of(db.joint_names[int(db.hits.bone[hit])], self.spec.mirror_prefixes),
                "passer_joint": db.joint_names[int(db.hits.bone[hit])],
                "receiver_joint": None if planned["receiver_joint"][i] < 0 else
                db.joint_names[int(planned["receiver_joint"][i])],
                "class": db.class_names[int(planned["kick_class"][i])],
                "D_m": None if np.isnan(planned["d_m"][i]) else float(planned["d_m"][i]),
                "aim": None if np.isnan(planned["aim"][i]) else float(planned["aim"][i]),
                "planned_tick": w.tick - 1, "launch_tick": int(planned["launch_tick"][i]),
                "arrival_tick": int(planned["arrival_tick"][i]),
                "contact_error": None, "bounces": int(planned["bounces"][i]),
                "point_to": None if planned["point_to"][i] < 0 else int(planned["point_to"][i]),
            }
            self.passes.append(entry)
            self._by_pass[int(planned["pending_pass"][i])] = entry
        arrived = w.events(BallArrived).current()
        for pending, tick, err, frames in zip(arrived["pending_pass"].tolist(), arrived["tick"].tolist(),
                                              arrived["contact_error"].tolist(), arrived["frame_error"].tolist()):
            known = self._by_pass.get(pending)
            if known is not None:
                known["contact_error"] = None if np.isnan(err) else err   # None: a winner, nobody played it
                known["arrived_tick"] = tick
                known["hit_frame_error"] = frames
        kicks = w.events(UserKickDetected).current()
        for i in range(kicks["tick"].shape[0]):
            hit = int(kicks["hit"][i])
            self.user_kicks.append({
                "player": self.players.index(int(kicks["player"][i])) if int(kicks["player"][i]) in self.players else None,
                "start_tick": int(kicks["first_frame"][i]), "end_tick": int(kicks["last_frame"][i]),
                "detected_tick": int(kicks["tick"][i]), "v_max": float(kicks["v_max"][i]),
                "foot": "left" if kicks["foot"][i] == 0 else "right",
                "clip": db.clip_names[int(db.hits.clip[hit])], "hit": hit, "variant": int(kicks["variant"][i]),
                "direction": float(db.variants.direction[int(kicks["variant"][i])]), "D_m": float(kicks["d_m"][i]),
                "aim": float(kicks["aim"][i]),
            })
