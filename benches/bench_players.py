"""Player motion benchmark; prints numbers. Run: .venv/bin/python -m benches.bench_players (or ./run bench)

The motion system (transition stepping, inertialization, placement) for one 6-player match
and for 1,000 matches (6,000 players) in one world, per tick.
"""


import numpy as np

from benches.timing import figure, per_call
from components.players import MAX_JOINTS
from engine.ecs import Schedule, World
from engine.motion import motion_db
from engine.motion.foot_ik import FootTables
from engine.motion.motion_tables import MotionTables
from game.config import load_engine, load_motions
from game.players import player_components
from systems.player_motion import player_motion

SPOTS = [(-4.0, -2.0), (-4.0, 2.0), (4.0, -2.0), (4.0, 2.0), (-8.0, 0.0), (8.0, 0.0)]


def per_tick(matches: int, ticks: int) -> tuple[float, float]:
    spec = load_motions()
    db = motion_db.cached(spec)[0]
    tables = MotionTables(db, spec.playback, spec.transition, MAX_JOINTS)
    feet = FootTables(db, spec.foot_lock, float(db.clips.fps[0]))
    world = World()
    world.insert_resource(tables)
    world.insert_resource(feet)
    world.insert_resource(load_engine().cores)
    for m in range(matches):
        for i, s in enumerate(SPOTS):
            world.spawn(player_components(tables, feet, i % 2, np.array(s) + (30.0 * m, 0.0), 90.0 if s[0] < 0 else -90.0))
    bound = Schedule(("motion",)).add("motion", player_motion).bind(world)
    for _ in range(50):
        bound.run_tick()
    return per_call(bound.run_tick, 1, ticks)


def main():
    best, med = per_tick(1, 2000)
    figure("players: motion system, one 6-player match", f"best {best * 1e6:.1f} us, median {med * 1e6:.1f} us per tick",
           "none (part of the match's 100 us)")
    best, med = per_tick(1000, 100)
    figure("players: motion system, 1,000 matches (6,000 players)",
           f"best {best * 1e3:.2f} ms, median {med * 1e3:.2f} ms per tick", "none (part of the match's 8.3 ms)")


if __name__ == "__main__":
    main()
