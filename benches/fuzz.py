"""Fuzz every decoder and file loader with many inputs (the suite runs a bounded sample of
the same): `python -m benches.fuzz [inputs per decoder] [inputs per file loader]` prints,
for each, how many inputs were taken, how many were refused with its own error type, and the
slowest one. Anything else is a bug: the exception stops the run, with the input that
raised it."""

from __future__ import annotations

import random
import sys
import tempfile
import time
from collections import Counter

from benches.timing import figure
from tests.support.fuzzing import FILE_TARGETS, TARGETS, file_outcome, mutate, one_input, outcome


def main() -> None:
    per = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    per_file = int(sys.argv[2]) if len(sys.argv) > 2 else 10_000
    for target in TARGETS:
        rng = random.Random(f"fuzz:{target.name}")
        counts: Counter[str] = Counter()
        slowest = 0.0
        outcome(target, target.valid(rng))  # compile first
        for _ in range(per):
            data = one_input(target, rng)
            t0 = time.perf_counter()
            try:
                counts[outcome(target, data)] += 1
            except Exception:
                print(f"{target.name}: {data!r} raised", file=sys.stderr)
                raise
            slowest = max(slowest, time.perf_counter() - t0)
        figure(f"fuzz: {target.name}, {per:,} inputs",
               f"{counts['ok']:,} decoded, {counts['FrameError']:,} refused with FrameError, "
               f"slowest {slowest * 1e3:.2f} ms", "0 other exceptions")

    with tempfile.TemporaryDirectory() as folder:
        for ft in FILE_TARGETS:
            rng = random.Random(f"fuzz:{ft.name}")
            valid = ft.valid()
            counts = Counter()
            slowest = 0.0
            for _ in range(per_file):
                data = mutate(valid, rng, rng.randrange(1, 4)) if rng.random() < 0.9 else rng.randbytes(200)
                t0 = time.perf_counter()
                try:
                    counts[file_outcome(ft, data, folder)] += 1
                except Exception:
                    print(f"{ft.name}: an input raised (kept in {folder})", file=sys.stderr)
                    raise
                slowest = max(slowest, time.perf_counter() - t0)
            figure(f"fuzz: {ft.name}, {per_file:,} files",
                   f"{counts['ok']:,} loaded, {counts[ft.error.__name__]:,} refused with {ft.error.__name__}, "
                   f"slowest {slowest * 1e3:.1f} ms", "0 other exceptions")


if __name__ == "__main__":
    main()
