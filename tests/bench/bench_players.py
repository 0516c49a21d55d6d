"""Player motion benchmark; prints numbers. Run: .venv/bin/python tests/bench/bench_players.py

The motion system (transition stepping, inertialization, placement) for one 6-player match
and for 1,000 matches (6,000 players) in one world, per tick.
"""

import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from engine.ecs import Schedule, World
from engine.motion import motion_db  # noqa: E402
from game.config import load_motions  # noqa: E402
from game.players import player_components  # noqa: E402
from systems.player_motion import MotionTables, player_motion  # noqa: E402

SPOTS = [(-4.0, -2.0), (-4.0, 2.0), (4.0, -2.0), (4.0, 2.0), (-8.0, 0.0), (8.0, 0.0)]


def per_tick(matches: int, ticks: int) -> tuple[float, float]:
    spec = load_motions()
    tables = MotionTables(motion_db.cached(spec)[0], spec.playback, spec.transition)
    world = World()
    world.resources["motion_tables"] = tables
    for m in range(matches):
        for i, s in enumerate(SPOTS):
            world.spawn(player_components(tables, i % 2, np.array(s) + (30.0 * m, 0.0), 90.0 if s[0] < 0 else -90.0))
    bound = Schedule(("motion",)).add("motion", player_motion).bind(world)
    for _ in range(50):
        bound.run_tick()
    times = []
    for _ in range(ticks):
        t0 = time.perf_counter()
        bound.run_tick()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def main():
    best, med = per_tick(1, 2000)
    print(f"motion system, one 6-player match: best {best * 1e6:.1f} us, median {med * 1e6:.1f} us per tick")
    best, med = per_tick(1000, 100)
    print(f"motion system, 1,000 matches (6,000 players): best {best * 1e3:.2f} ms, median {med * 1e3:.2f} ms per tick")


if __name__ == "__main__":
    main()
