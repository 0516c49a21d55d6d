"""`simulate --export DIR`: the generated scene as an animator takes it into a DCC tool.
One BVH per player (the drawn motion, fitted to the clips' skeleton: engine/motion_fit),
the ball's track as CSV and JSON, and scene.json: what the files are (fps, units, the
players and their files) and every pass (who kicked, with which bone, when it left and
arrived), so `footvolley qa` can judge the scene from the files alone. Recorded after
every tick, outside the simulation; BVH frame k and ball row k are world tick
first_tick + k."""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from components.ball import Ball
from components.body import Position
from components.players import DrawnPose
from engine.ecs.atomic import atomic_path
from engine.motion.bvh import Skeleton, write_bvh
from engine.motion.motion_fit import fit_motion
from game.errors import UsageError


class SceneRecorder:
    def __init__(self, match):
        self.match = match
        self.players = [int(e) for e in match.players]
        self.first_tick = match.world.tick + 1   # the world's tick after the first captured step
        self.joints: list[np.ndarray] = []
        self.ball: list[tuple] = []

    def capture(self) -> None:
        """The drawn poses and the ball now (call after each tick)."""
        w, m = self.match.world, self.match
        n = len(m.db.joint_names)
        self.joints.append(np.stack([w.get(e, DrawnPose.joints)[:n] for e in self.players]))
        x, y, z = w.get(m.ball, Position.value)
        self.ball.append((w.tick, round(w.tick * w.dt, 9), float(x), float(y), float(z),
                          int(bool(w.get(m.ball, Ball.in_flight)))))

    def write(self, folder: str | os.PathLike) -> list[str]:
        m = self.match
        players = [ScenePlayer(name=m.names[k], team=m.sport.players[k].team) for k in range(len(self.players))]
        keys = ("passer", "receiver", "class", "launch_tick", "arrival_tick", "passer_joint", "receiver_joint",
                "bounces")
        return write_scene(folder, np.stack(self.joints), self.ball, SceneInfo(
            skeleton=m.db.skeleton(), metres_per_unit=m.spec.metres_per_unit, dt=m.world.dt,
            first_tick=self.first_tick, sport=m.sport.name, ball_radius=m.sport.physics.radius, players=players,
            passes=[{k: p[k] for k in keys} for p in m.passes]))


@dataclass(frozen=True)
class ScenePlayer:
    name: str
    team: int


@dataclass(frozen=True)
class SceneInfo:
    """What scene.json says about the files beside it."""
    skeleton: Skeleton
    metres_per_unit: float
    dt: float
    first_tick: int             # BVH frame k and ball row k are this tick + k
    sport: str
    ball_radius: float
    players: list[ScenePlayer]
    passes: list[dict]          # per pass: passer, receiver (numbers), class, launch and arrival ticks,
                                # passer_joint and receiver_joint (names; None: nobody plays it), bounces


def write_scene(folder: str | os.PathLike, poses: np.ndarray, ball_rows: list[tuple], scene: SceneInfo) -> list[str]:
    """A BVH per player from poses (ticks, players, joints, 3; metres), ball.csv and
    ball.json from ball_rows (tick, time, x, y, z, in_flight), and scene.json."""
    out = Path(folder)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--export {folder}: not a folder")
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for k, player in enumerate(scene.players):
        motion = fit_motion(poses[:, k], scene.skeleton, scene.metres_per_unit, scene.dt)
        path = out / f"player_{k}_{player.name}.bvh"
        write_bvh(motion, path)
        written.append(str(path))
    header = ("tick", "time", "x", "y", "z", "in_flight")
    csv_path, json_path, scene_path = out / "ball.csv", out / "ball.json", out / SCENE_FILE
    with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(ball_rows)
    with atomic_path(json_path) as tmp, open(tmp, "w") as f:
        json.dump({"fps": 1.0 / scene.dt, "units": "metres, Y up", "radius": scene.ball_radius,
                   "columns": list(header), "rows": [list(r) for r in ball_rows]}, f)
    manifest = {"format": SCENE_FORMAT, "fps": 1.0 / scene.dt, "first_tick": scene.first_tick,
                "frames": int(poses.shape[0]), "metres_per_unit": scene.metres_per_unit, "sport": scene.sport,
                "ball_radius": scene.ball_radius, "ball": csv_path.name,
                "players": [{"name": p.name, "team": p.team, "file": Path(written[k]).name}
                            for k, p in enumerate(scene.players)],
                "passes": scene.passes}
    with atomic_path(scene_path) as tmp, open(tmp, "w") as f:
        json.dump(manifest, f, indent=1)
    return written + [str(csv_path), str(json_path), str(scene_path)]


def simulate_scene(ticks: int, seed: int, sport_file: str | None = None, teams_file: str | None = None,
                   user_motion: str | None = None, clips: Path | None = None):
    """`simulate --ticks T --seed S [--sport F] [--teams F] [--user-motion F] [--clips DIR] --export DIR`
    up to writing: the match as the run left it and its recorded scene. The user's player
    is driven by `user_motion` (default: the shipped recording)."""
    from game.match import Match
    from game.user_input import UserInput

    match = Match(seed=seed, sport_file=sport_file, teams_file=teams_file, clips=clips)
    user = UserInput(match, None, user_motion)
    scene = SceneRecorder(match)
    try:
        for _ in range(ticks):
            user.pump(None)
            match.run(1)
            scene.capture()
    finally:
        match.inputs.close()
        user.close()
    return match, scene


def export_scene(folder: str | os.PathLike, ticks: int, seed: int, sport_file: str | None = None) -> list[str]:
    """A fresh scene for `footvolley qa`: simulate_scene written into `folder`."""
    return simulate_scene(ticks, seed, sport_file)[1].write(folder)


SCENE_FILE = "scene.json"
SCENE_FORMAT = "footvolley-scene/1"
