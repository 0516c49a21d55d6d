"""Motion database benchmark; prints numbers. Run: .venv/bin/python -m benches.bench_motion_db (or ./run bench)

Building the whole database from the shipped clips with a warm numba cache (aim <= 2 s),
and loading it from the on-disk cache (aim <= 0.2 s). Best and median of several runs.
"""

import tempfile
from pathlib import Path

from benches.timing import figure, per_call
from engine.motion import motion_db
from game.config import load_motions


def main():
    spec = load_motions()
    motion_db.build(spec)  # warm the numba cache in this process
    best, median = per_call(lambda: motion_db.build(spec), 1, 5)
    figure("motion db: build from the shipped clips (warm numba cache)", f"best {best:.3f} s, median {median:.3f} s",
           "2 s")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "db.npz"
        db = motion_db.build(spec)
        motion_db.save(db, path)
        best, median = per_call(lambda: motion_db.load(path), 1, 10)
        figure(f"motion db: load from the cache file ({path.stat().st_size / 1e6:.1f} MB)",
               f"best {best * 1e3:.1f} ms, median {median * 1e3:.1f} ms", "200 ms")
    print("counts:", db.counts())


if __name__ == "__main__":
    main()
