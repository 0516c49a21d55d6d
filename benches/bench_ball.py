"""Ball flight and pass planning benchmarks; prints numbers. Run: .venv/bin/python -m benches.bench_ball (or ./run bench)

One exact solve (aim <= 20 us), the whole Table 1 planning of one pass (all S_B candidates
and the exact solve; aim <= 200 us), and the ball system over 1e5 balls (aim <= 5 ns per
ball per tick).
"""


import numpy as np

from benches.timing import figure, per_call
from components.ball import Ball
from components.body import Position, Velocity
from engine.ball.pass_planning import plan_pass
from engine.ball.trajectory import solve_fast, solve_reference_all
from engine.ecs import Schedule, World
from engine.motion import motion_db
from game.config import load_motions, load_sport
from systems.ball_flight import ball_flight

DT = 1 / 120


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
    figure("ball: one exact solve, fast path (1 bounce)", f"best {best * 1e6:.1f} us, median {med * 1e6:.1f} us", "20 us")
    p0, t, T = requests[0]
    solve_reference_all(p0, t, T, 1, phys, 60.0, 0, 0.6, np.zeros(3))
    best, med = per_call(lambda: solve_reference_all(p0, t, T, 1, phys, 60.0, 0, 0.6, np.zeros(3)), 20)
    figure("ball: one exact solve, reference (multi-start Newton + CG, all roots)",
           f"best {best * 1e3:.2f} ms, median {med * 1e3:.2f} ms", "none (the paper's method, for reference)")

    db = motion_db.build(load_motions(sport.motions))
    hit = lambda name: int(np.flatnonzero(db.hits.clip == db.clip_names.index(name))[0])  # noqa: E731
    passer = db.hit_window(hit("10_03"), 90.0, (-9.0, 0.0))
    receiver = db.hit_window(hit("10_06_mirror"), -90.0, (-2.0, 1.0))
    args = (passer, receiver, np.array([-9.0, 0.5, 3.0]), sport.contact.gain, phys, DT, 1, 20.0, 48, 480)
    plan = plan_pass(*args)
    best, med = per_call(lambda: plan_pass(*args), 100)
    figure(f"ball: Table 1 for one pass ({passer.positions.shape[0]} + {receiver.positions.shape[0]} S_B candidates, "
           f"exact solve at {plan.travel_ticks} ticks)", f"best {best * 1e6:.0f} us, median {med * 1e6:.0f} us", "200 us")

    n = 100_000
    world = World()
    world.insert_resource(sport.physics)
    world.spawn_batch(n, {Ball: {"in_flight": np.ones(n, bool)},
                          Position: {"value": np.column_stack([rng.uniform(-8, 8, n), rng.uniform(1, 4, n),
                                                               rng.uniform(-8, 8, n)])},
                          Velocity: {"value": rng.normal(0, 5, (n, 3))}})
    bound = Schedule(("ball",)).add("ball", ball_flight).bind(world)
    bound.run_tick()
    best, med = per_call(bound.run_tick, 20)
    figure(f"ball: ball system, {n:,} balls in flight (with bounces and the net)",
           f"best {best / n * 1e9:.2f} ns, median {med / n * 1e9:.2f} ns per ball per tick", "5 ns")


if __name__ == "__main__":
    main()
