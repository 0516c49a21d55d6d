"""Scene generation benchmark; prints numbers. Run: .venv/bin/python -m benches.bench_generate [SCENES] [TICKS]

`footvolley generate` of the same SCENES scenes (default 8) of TICKS ticks (default 6000,
the default scene: 50 s of play) with one worker, with two (this machine has two cores),
and as tasks of a local Ray with two CPUs, each into a fresh folder, in one sitting. Each
figure is wall time from the call to the last scene written, so the workers' start-up (a
fresh interpreter each, numba's cached kernels, the motion database's cache) and Ray's
start are in it.
"""

import sys
import tempfile
import time
from pathlib import Path

from benches.timing import figure
from game.generate import GenerateRequest, generate


def seconds(scenes: int, ticks: int, workers: int, ray: str | None) -> float:
    with tempfile.TemporaryDirectory(prefix="footvolley-bench-") as tmp:
        request = GenerateRequest(scenes=scenes, out=Path(tmp) / "library", seed=0, ticks=ticks, sports=(), teams=(),
                                  user_motions=(), workers=workers, ray=ray)
        t0 = time.perf_counter()
        report = generate(request, quiet=True)
        spent = time.perf_counter() - t0
    assert report["done"] == scenes, report
    return spent


def ray_start() -> float:
    """Seconds to start a local Ray with two CPUs and stop it again."""
    import ray

    from game.generate import connect_ray

    t0 = time.perf_counter()
    connect_ray("local", 2)
    ray.shutdown()
    return time.perf_counter() - t0


def main() -> None:
    scenes = int(sys.argv[1]) if len(sys.argv) > 1 else 8
    ticks = int(sys.argv[2]) if len(sys.argv) > 2 else 6000
    print(f"{scenes} scenes of {ticks} ticks ({ticks / 120:g} s of play) each, footvolley, the shipped user")
    one = seconds(scenes, ticks, 1, None)
    two = seconds(scenes, ticks, 2, None)
    ray = seconds(scenes, ticks, 2, "local")
    start = ray_start()
    figure("one worker", f"{scenes / one:.3f} scenes/s per core ({one / scenes:.1f} s a scene, {one:.1f} s in all)",
           "report it")
    figure("two workers", f"{two:.1f} s, {one / two:.2f}x one worker", "at least 1.8x")
    figure("local Ray, 2 CPUs", f"{ray:.1f} s, {ray / two - 1:+.1%} against the pool ({start:.1f} s of it Ray's own "
           f"start: {(ray - start) / two - 1:+.1%} without it)", "within 10%")


if __name__ == "__main__":
    main()
