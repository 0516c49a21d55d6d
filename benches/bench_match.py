"""Whole-match benchmark; prints numbers. Run: .venv/bin/python -m benches.bench_match (or ./run bench)

One 6-player match tick, all systems, no rendering (aim <= 100 us), with the split per
system; and 1,000 concurrent 6-player matches in one world (aims: mean <= 8.3 ms per tick, issue 16's
6 ms, and p99 <= 8.3 ms), twice: from tick 120, while the first serves are still being planned,
and from tick 600, every match in play (receptions that retry for the body check cost the most).
The split is per system, the motion systems' time added up over the threads that ran their
chunks, and the motion phase's wall time: beside the rally ("motion phase, after rally" is
the main thread's share once the rally returns) and in its own place ("motion phase").
"""

import statistics
import time

from benches.timing import figure
from game.config import DATA_DIR
from game.match import DEFAULT_USER_MOTION, Match
from game.user_motion import load_user_motion

SIX = DATA_DIR / "sports" / "paper_six.toml"


def run(matches: int, warm: int, ticks: int):
    m = Match(seed=1, sport_file=SIX, matches=matches)
    load_user_motion(m.inputs, DEFAULT_USER_MOTION, m.spec, 1.0 / m.world.dt)
    m.run(warm)
    times, split = [], {}
    for _ in range(ticks):
        t0 = time.perf_counter()
        m.step(split)
        times.append(time.perf_counter() - t0)
    return times, {k: v / ticks for k, v in sorted(split.items(), key=lambda kv: -kv[1])}, len(m.passes)


def main():
    times, split, passes = run(1, 600, 6000)
    figure(f"match: one 6-player match, all systems ({passes} passes planned)",
           f"median {statistics.median(times) * 1e6:.0f} us, mean {statistics.mean(times) * 1e6:.0f} us, "
           f"p99 {sorted(times)[int(0.99 * len(times))] * 1e6:.0f} us per tick", "mean 100 us, p99 300 us")
    print("  per system (mean):", ", ".join(f"{k} {v * 1e6:.1f} us" for k, v in split.items()))
    for warm, when in ((120, "ticks 120-240, the serves"), (600, "ticks 600-720, in play")):
        times, split, passes = run(1000, warm, 120)
        figure(f"match: 1,000 6-player matches in one world, {when} ({passes} passes planned)",
               f"median {statistics.median(times) * 1e3:.2f} ms, mean {statistics.mean(times) * 1e3:.2f} ms, "
               f"p99 {sorted(times)[int(0.99 * len(times))] * 1e3:.2f} ms per tick",
               "mean 8.3 ms (issue 16: 6), p99 8.3 ms")
        print("  per system (mean):", ", ".join(f"{k} {v * 1e3:.2f} ms" for k, v in split.items()))


if __name__ == "__main__":
    main()
