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
from collections.abc import Callable

from benches.timing import figure
from tests.support.fuzzing import FILE_TARGETS, TARGETS, file_outcome, one_file_input, one_input, outcome


def run(name: str, inputs: Callable[[], bytes], judge: Callable[[bytes], str], count: int, unit: str,
        refused: str) -> None:
    """Judge `count` inputs; print what was taken, what refused with `refused`, the slowest."""
    counts: Counter[str] = Counter()
    slowest = 0.0
    for _ in range(count):
        data = inputs()
        t0 = time.perf_counter()
        try:
            counts[judge(data)] += 1
        except Exception:
            print(f"{name}: {data[:200]!r}... raised", file=sys.stderr)
            raise
        slowest = max(slowest, time.perf_counter() - t0)
    figure(f"fuzz: {name}, {count:,} {unit}", f"{counts['ok']:,} taken, {counts[refused]:,} refused with {refused}, "
           f"slowest {slowest * 1e3:.2f} ms", "0 other exceptions")


def main() -> None:
    per = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    per_file = int(sys.argv[2]) if len(sys.argv) > 2 else 10_000
    for target in TARGETS:
        rng = random.Random(f"fuzz:{target.name}")
        outcome(target, target.valid(rng))  # compile first
        run(target.name, lambda t=target, r=rng: one_input(t, r), lambda d, t=target: outcome(t, d), per, "inputs",
            "FrameError")
    with tempfile.TemporaryDirectory() as folder:
        for ft in FILE_TARGETS:
            rng, valid = random.Random(f"fuzz:{ft.name}"), ft.valid()
            run(ft.name, lambda v=valid, r=rng: one_file_input(v, r), lambda d, t=ft: file_outcome(t, d, folder),
                per_file, "files", ft.error.__name__)


if __name__ == "__main__":
    main()
