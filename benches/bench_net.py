"""Network-session benchmark; prints numbers. Run: .venv/bin/python -m benches.bench_net (or ./run bench)

Issue 15's figures: the in-memory snapshot and restore of one footvolley match (2 v 2) (World.save_state
and load_state: what a rollback saves every tick and loads once), a 10-tick rollback (the
restore and ten ticks simulated again: each saved, the worst case, and as two peers 100 ms
apart have it, where only the ticks past the confirmed one are saved), and `play` as the
host of a session whose peer is 100 ms away (a `simulate --net join` process through a
proxy adding 50 ms each way): frames per second with the session's rollbacks, at 1280x720
on this machine's software renderer.
"""

import argparse
import os
import statistics
import subprocess
import time

from benches.timing import figure
from game.match import DEFAULT_USER_MOTION, Match
from game.user_motion import load_user_motion
from tests.support import ROOT, cli_command, cli_env
from tests.support.udp_proxy import UdpProxy

FRAMES = 600
# A peer 50 ms away sends its input 6 ticks late: the datagram that makes a 10-tick rollback
# also confirms its first 6 ticks (two peers), whose states the session does not save again.
CONFIRMED_BY_THE_LATE_INPUT = 6


def snapshot_figures() -> None:
    m = Match(seed=1)
    load_user_motion(m.inputs, DEFAULT_USER_MOTION, m.spec, 1.0 / m.world.dt)
    m.run(900)
    w = m.world
    saves, loads, rollbacks = [], [], []
    for _ in range(200):
        t0 = time.perf_counter()
        state = w.save_state()
        t1 = time.perf_counter()
        w.load_state(state)
        saves.append(t1 - t0)
        loads.append(time.perf_counter() - t1)
    ring: list[tuple[object, dict]] = []   # the last 10 ticks' states and inputs, as a session keeps them
    confirming = []
    for tick in range(900, 4500):
        inputs = m.inputs.drain(w.tick)
        ring = (ring + [(w.save_state(), inputs)])[-10:]
        m.run_inputs(inputs)
        if tick % 60 == 0:   # the last 10 ticks simulated again, alternately saving all and the last four
            confirmed = 0 if tick % 120 == 0 else CONFIRMED_BY_THE_LATE_INPUT
            t0 = time.perf_counter()
            w.load_state(ring[0][0])
            for k, (_, again) in enumerate(ring):
                if k >= confirmed:   # the session saves only ticks past the confirmed one
                    w.save_state()
                m.run_inputs(again)
            (rollbacks if confirmed == 0 else confirming).append(time.perf_counter() - t0)
    size = sum(s.arena.nbytes for s in state.stores.values())
    figure(f"net: snapshot of one footvolley match in memory ({len(state.stores)} stores, {size / 1024:.0f} KiB)",
           f"median {statistics.median(saves) * 1e6:.0f} us", "50 us")
    figure("net: restore of it", f"median {statistics.median(loads) * 1e6:.0f} us", "50 us")
    for name, times in (("ten ticks saved and simulated again", rollbacks),
                        (f"ten simulated again, the late input confirming the first {CONFIRMED_BY_THE_LATE_INPUT}", confirming)):
        figure(f"net: a 10-tick rollback (restore, {name}), {len(times)} across a match",
               f"median {statistics.median(times) * 1e3:.2f} ms, p90 {sorted(times)[int(0.9 * len(times))] * 1e3:.2f} ms",
               "1.5 ms")


def free_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def play_with_a_distant_peer() -> None:
    os.environ.setdefault("PYGLET_HEADLESS", "1")
    from game.play import Game, _open_window

    port = free_port()
    with UdpProxy(("127.0.0.1", port), delay=0.05, jitter=0.005, loss=0.0) as proxy:
        peer = subprocess.Popen(cli_command("simulate", "--ticks", "100000", "--net", f"join:127.0.0.1:{proxy.port}"),
                                cwd=ROOT, env=cli_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            pyglet, window = _open_window(True)
            args = argparse.Namespace(seed=0, sport=None, teams=None, sensor=None, camera="broadcast", clips=None,
                                      net=f"host:{port}", peers=2, player=None)
            game = Game(pyglet, args)
            game.shown = True
            gl = pyglet.gl
            times = []
            last = time.perf_counter()
            for frame in range(FRAMES + 120):
                now = time.perf_counter()
                game.advance(game.clock.advance(now - last))
                last = now
                game.draw(game.clock.fraction)
                gl.glFinish()
                if frame >= 120:   # after the peers have met
                    times.append(time.perf_counter() - now)
            report = game.session.report()
            game.session.leave()
            window.close()
        finally:
            peer.kill()
            peer.wait()
    slow = sum(t > 1 / 60 for t in times)
    figure("net: play hosting a peer 100 ms away (1280x720, llvmpipe)",
           f"{1 / statistics.median(times):.0f} frames/s median, {len(times) / sum(times):.0f} mean, "
           f"{slow} of {len(times)} frames over 16.7 ms; rtt {report['rtt']} ms, {report['rollbacks']} rollbacks "
           f"(at most {report['max_rollback']} ticks), waited {report['waits']} ticks", "60 frames/s")


def main():
    snapshot_figures()
    play_with_a_distant_peer()


if __name__ == "__main__":
    main()
