"""Ball flight and pass planning benchmarks; prints numbers. Run: .venv/bin/python tests/bench/bench_ball.py

One exact solve (aim <= 20 us), the whole Table 1 planning of one pass (all S_B candidates
and the exact solve; aim <= 200 us), and the ball system over 1e5 balls (aim <= 5 ns per
ball per tick).
"""

import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from components.ball import Ball  # noqa: E402
from components.body import Position, Velocity  # noqa: E402
from engine.ball.pass_planning import plan_pass  # noqa: E402
from engine.ball.trajectory import solve_fast, solve_reference_all  # noqa: E402
from engine.ecs import Schedule, World
from engine.motion import motion_db  # noqa: E402
from game.config import load_motions, load_sport  # noqa: E402
from systems.ball_flight import ball_flight  # noqa: E402

DT = 1 / 120


def per_call(fn, inner, repeats=7):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - t0) / inner)
    return min(times), statistics.median(times)


def main():
    sport = load_sport()
    phys = sport.physics._replace(net_height=0.0)
    rng = np.random.default_rng(0)
    requests = [(np.array([rng.uniform(-8, -2), rng.uniform(0.2, 1.2), rng.uniform(-3, 3)]),
                 np.array([rng.uniform(2, 8), rng.uniform(0.2, 1.2), rng.uniform(-3, 3)]),
                 rng.integers(90, 240) * DT) for _ in range(64)]
    for p0, t, T in requests:
        solve_fast(p0, t, T, 1, phys, 60.0, 0, 0.6, np.zeros(3))
    it = iter(requests * 1000)
    best, med = per_call(lambda: solve_fast(*next(it)[:2], 1.5, 1, phys, 60.0, 0, 0.6, np.zeros(3)), 500)
    print(f"one exact solve, fast path (1 bounce): best {best * 1e6:.1f} us, median {med * 1e6:.1f} us")
    p0, t, T = requests[0]
    solve_reference_all(p0, t, T, 1, phys, 60.0, 0, 0.6, np.zeros(3))
    best, med = per_call(lambda: solve_reference_all(p0, t, T, 1, phys, 60.0, 0, 0.6, np.zeros(3)), 20)
    print(f"one exact solve, reference (multi-start Newton + CG, all roots): best {best * 1e3:.2f} ms, "
          f"median {med * 1e3:.2f} ms")

    db = motion_db.build(load_motions(sport.motions))
    hit = lambda name: int(np.flatnonzero(db.hit_clip == db.clip_names.index(name))[0])  # noqa: E731
    passer = db.hit_window(hit("10_03"), 90.0, (-9.0, 0.0))
    receiver = db.hit_window(hit("10_06_mirror"), -90.0, (-2.0, 1.0))
    args = (passer, receiver, np.array([-9.0, 0.5, 3.0]), sport.contact.gain, phys, DT, 1, 20.0, 48, 480)
    plan = plan_pass(*args)
    best, med = per_call(lambda: plan_pass(*args), 100)
    print(f"Table 1 for one pass ({passer.positions.shape[0]} + {receiver.positions.shape[0]} S_B candidates, "
          f"exact solve at {plan.travel_ticks} ticks): best {best * 1e6:.0f} us, median {med * 1e6:.0f} us")

    n = 100_000
    world = World()
    world.resources["ball_physics"] = sport.physics
    world.spawn_batch(n, {Ball: {"in_flight": np.ones(n, bool)},
                          Position: {"value": np.column_stack([rng.uniform(-8, 8, n), rng.uniform(1, 4, n),
                                                               rng.uniform(-8, 8, n)])},
                          Velocity: {"value": rng.normal(0, 5, (n, 3))}})
    bound = Schedule(("ball",)).add("ball", ball_flight).bind(world)
    bound.run_tick()
    best, med = per_call(bound.run_tick, 20)
    print(f"ball system, {n:,} balls in flight (with bounces and the net): best {best / n * 1e9:.2f} ns, "
          f"median {med / n * 1e9:.2f} ns per ball per tick")


if __name__ == "__main__":
    main()
