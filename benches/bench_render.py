"""Rendering benchmark; prints numbers. Run: .venv/bin/python -m benches.bench_render (or ./run bench)

Frames per second of `play` at 1280x720 on this machine's software renderer (llvmpipe,
headless EGL) with 12 players (two six-player matches in one world) drawn as capsules,
through the broadcast camera, simulation included (two 120 Hz ticks per frame), with the
split of a frame (simulation, geometry building, GL draw, plot, HUD text); and the time from `footvolley play` to its first frame with
a cold numba cache and a warm one (the motion database's own cache warm in both).
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benches.timing import figure
from game.config import DATA_DIR

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("PYGLET_HEADLESS", "1")

FRAMES = 240


def frames_per_second() -> tuple[float, float, float, dict]:
    from game.play import Game, _open_window

    pyglet, window = _open_window(True)
    args = argparse.Namespace(seed=0, sport=str(DATA_DIR / "sports" / "paper_six.toml"), teams=None, sensor=None, camera="broadcast")
    game = Game(pyglet, args, matches=2)
    assert len(game.after["players"]) == 12
    gl = pyglet.gl
    for _ in range(30):           # warm up
        game.advance(2)
        game.draw(0.5)
    gl.glFinish()
    times, sim, parts = [], [], {}
    for _ in range(FRAMES):
        t0 = time.perf_counter()
        game.advance(2)
        t1 = time.perf_counter()
        game.draw(0.5, parts)
        t2 = time.perf_counter()
        gl.glFinish()            # what the GL still had to do: the draw's share
        parts["gl_draw"] = parts.get("gl_draw", 0.0) + time.perf_counter() - t2
        times.append(time.perf_counter() - t0)
        sim.append(t1 - t0)
    window.close()
    split = {k: v / FRAMES * 1e3 for k, v in parts.items()}
    return 1.0 / statistics.median(times), 1.0 / statistics.mean(times), statistics.median(sim) * 1e3, split


def first_frame_seconds(numba_cache: str, ticks: int = 0) -> float:
    """Seconds from starting `footvolley play --headless` to its frame after `ticks` ticks saved."""
    env = dict(os.environ, NUMBA_CACHE_DIR=numba_cache, PYTHONPATH=str(ROOT))
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "game", "play", "--headless", "--ticks", str(ticks), "--screenshot",
                        os.path.join(tmp, "first.png")], check=True, env=env, cwd=ROOT, capture_output=True)
        return time.perf_counter() - t0


def main():
    median_fps, mean_fps, sim_ms, split = frames_per_second()
    figure("render: play, 1280x720, 12 players, llvmpipe, simulation included, broadcast camera",
           f"{median_fps:.0f} frames/s median, {mean_fps:.0f} mean (simulation {sim_ms:.2f} ms of each frame)", "60")
    print("  per frame (mean): " + ", ".join(f"{k} {v:.2f} ms" for k, v in split.items()))
    with tempfile.TemporaryDirectory() as cold:
        figure("render: play to the first frame, cold numba cache", f"{first_frame_seconds(cold):.2f} s", "5 s")
    with tempfile.TemporaryDirectory() as cold:
        figure("render: play to the first simulated tick, cold numba cache", f"{first_frame_seconds(cold, 1):.2f} s",
               "none (./run play compiles at set-up)")
        figure("render: play to the first frame, warm numba cache", f"{first_frame_seconds(cold):.2f} s", "1.5 s")


if __name__ == "__main__":
    main()
