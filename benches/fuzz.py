"""Fuzz every decoder with many inputs (the suite runs a bounded sample of the same):
`python -m benches.fuzz [inputs per decoder]` prints, per decoder, how many inputs decoded,
how many were refused with FrameError, and the slowest one. Anything else is a bug: the
exception stops the run, with the input that raised it."""

from __future__ import annotations

import random
import sys
import time
from collections import Counter

from benches.timing import figure
from tests.support.fuzzing import TARGETS, one_input, outcome


def main() -> None:
    per = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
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


if __name__ == "__main__":
    main()
