"""Engine benchmarks; prints numbers, asserts nothing. Run: .venv/bin/python -m benches.bench_engine (or ./run bench)

1. Per-tick overhead of the schedule with 10 empty systems (aim: <= 30 us).
2. The position-velocity system (systems/integrate.py) over 1e3 .. 1e6 entities, through the
   whole path (context, cached query, one numba call), in ns per entity (aim: <= 2 ns at 1e5).
"""


import numpy as np

from benches.timing import figure, per_call
from components.body import Position, Velocity
from engine.ecs import Schedule, World, system
from systems.integrate import integrate


def empty_systems_overhead() -> float:
    systems = []
    for i in range(10):
        @system(reads=(Position,), name=f"empty_{i}")
        def empty(ctx):
            pass
        systems.append(empty)
    schedule = Schedule(("input", "sensor", "hit", "plan", "motion", "ball", "rules", "extract"))
    for i, s in enumerate(systems):
        schedule.add(schedule.phases[i % len(schedule.phases)], s)
    bound = schedule.bind(World())
    return per_call(bound.run_tick, 2000)[0]


def integrate_ns_per_entity(n: int) -> float:
    world = World()
    rng = np.random.default_rng(0)
    world.spawn_batch(n, {Position: {"value": rng.normal(size=(n, 3))}, Velocity: {"value": rng.normal(size=(n, 3))}})
    bound = Schedule(("motion",)).add("motion", integrate).bind(world)
    bound.run_tick()  # compile / load from cache
    inner = max(3, 2_000_000 // n)
    return per_call(bound.run_tick, inner, 15)[0] / n * 1e9


def main():
    figure("engine: per-tick overhead, 10 empty systems in 8 phases", f"{empty_systems_overhead() * 1e6:.1f} us", "30 us")
    for n in (1_000, 10_000, 100_000, 1_000_000):
        figure(f"engine: position-velocity system, {n:>9,} entities", f"{integrate_ns_per_entity(n):.2f} ns/entity",
               "2 ns at 1e5")


if __name__ == "__main__":
    main()
