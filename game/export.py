"""`simulate --export DIR`: the generated scene as an animator takes it into a DCC tool.
One BVH per player (the drawn motion, fitted to the clips' skeleton: engine/motion_fit)
and the ball's track as CSV and JSON. Recorded after every tick, outside the simulation."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np

from components.ball import Ball
from components.body import Position
from components.players import DrawnPose
from engine.ecs.atomic import atomic_path
from engine.motion.bvh import write_bvh
from engine.motion.motion_fit import fit_motion
from game.errors import UsageError


class SceneRecorder:
    def __init__(self, match):
        self.match = match
        self.players = [int(e) for e in match.players]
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
        out = Path(folder)
        if out.exists() and not out.is_dir():
            raise UsageError(f"--export {folder}: not a folder")
        out.mkdir(parents=True, exist_ok=True)
        m = self.match
        skeleton = m.db.skeleton()
        poses = np.stack(self.joints)             # (ticks, players, joints, 3)
        written = []
        for k in range(len(self.players)):
            motion = fit_motion(poses[:, k], skeleton, m.spec.metres_per_unit, m.world.dt)
            path = out / f"player_{k}_{m.names[k]}.bvh"
            write_bvh(motion, path)
            written.append(str(path))
        header = ("tick", "time", "x", "y", "z", "in_flight")
        csv_path, json_path = out / "ball.csv", out / "ball.json"
        with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(header)
            writer.writerows(self.ball)
        with atomic_path(json_path) as tmp, open(tmp, "w") as f:
            json.dump({"fps": 1.0 / m.world.dt, "units": "metres, Y up", "radius": m.sport.physics.radius,
                       "columns": list(header), "rows": [list(r) for r in self.ball]}, f)
        return written + [str(csv_path), str(json_path)]
