"""The one timing helper of the benchmarks, and how a figure is printed beside its aim."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def per_call(fn: Callable[[], object], inner: int, repeats: int = 7) -> tuple[float, float]:
    """(best, median) seconds per call over `repeats` batches of `inner` calls."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - t0) / inner)
    return min(times), statistics.median(times)


def figure(what: str, measured: str, aim: str) -> None:
    """One line of a benchmark's report: what, the measurement, and the aim beside it."""
    print(f"{what}: {measured}   [aim {aim}]", flush=True)
