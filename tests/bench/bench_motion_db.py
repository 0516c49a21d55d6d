"""Motion database benchmark; prints numbers. Run: .venv/bin/python tests/bench/bench_motion_db.py

Building the whole database from the shipped clips with a warm numba cache (aim <= 2 s),
and loading it from the on-disk cache (aim <= 0.2 s). Best and median of several runs.
"""

import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from engine.motion import motion_db  # noqa: E402
from game.config import load_motions  # noqa: E402


def timed(fn, runs):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def main():
    spec = load_motions()
    motion_db.build(spec)  # warm the numba cache in this process
    best, median = timed(lambda: motion_db.build(spec), 5)
    print(f"build from the shipped clips (warm numba cache): best {best:.3f} s, median {median:.3f} s")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "db.npz"
        db = motion_db.build(spec)
        motion_db.save(db, path)
        best, median = timed(lambda: motion_db.load(path), 10)
        print(f"load from the cache file ({path.stat().st_size / 1e6:.1f} MB): best {best * 1e3:.1f} ms, "
              f"median {median * 1e3:.1f} ms")
    print("counts:", db.counts())


if __name__ == "__main__":
    main()
