"""Engine benchmarks; prints numbers, asserts nothing. Run: .venv/bin/python tests/bench/bench_engine.py

1. Per-tick overhead of the schedule with 10 empty systems (aim: <= 30 us).
2. The position-velocity system (systems/integrate.py) over 1e3 .. 1e6 entities, through the
   whole path (context, cached query, one numba call), in ns per entity (aim: <= 2 ns at 1e5).
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from components.body import Position, Velocity  # noqa: E402
from engine.ecs import Schedule, World, system  # noqa: E402
from systems.integrate import integrate  # noqa: E402


def best_of(fn, repeats: int, inner: int) -> float:
    """Best mean seconds per call over `repeats` batches of `inner` calls."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        best = min(best, (time.perf_counter() - t0) / inner)
    return best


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
    return best_of(bound.run_tick, 7, 2000)


def integrate_ns_per_entity(n: int) -> float:
    world = World()
    rng = np.random.default_rng(0)
    world.spawn_batch(n, {Position: {"value": rng.normal(size=(n, 3))}, Velocity: {"value": rng.normal(size=(n, 3))}})
    bound = Schedule(("motion",)).add("motion", integrate).bind(world)
    bound.run_tick()  # compile / load from cache
    inner = max(3, 2_000_000 // n)
    return best_of(bound.run_tick, 15, inner) / n * 1e9


def main():
    print(f"per-tick overhead, 10 empty systems in 8 phases: {empty_systems_overhead() * 1e6:.1f} us")
    for n in (1_000, 10_000, 100_000, 1_000_000):
        print(f"position-velocity system, {n:>9,} entities: {integrate_ns_per_entity(n):.2f} ns/entity")


if __name__ == "__main__":
    main()
