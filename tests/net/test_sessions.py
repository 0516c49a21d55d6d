"""Network sessions end to end: peers as separate processes on loopback, through a proxy
that delays (50 ms, jittered, so datagrams overtake each other) and drops 5%. Every run is
bounded: each peer runs a fixed number of real-time ticks, and every wait has a timeout."""

import json
import os
import signal
import socket
import struct
import subprocess

import numpy as np

from components.user import Control, KeyKick, UserJoints
from engine.ecs import InputQueue
from engine.net import protocol
from engine.net.session import SessionDesync
from tests.support import ROOT, cli_command, cli_env, run_cli
from tests.support.udp_proxy import UdpProxy

TICKS = 900          # 7.5 s of a match at 120 Hz
TIMEOUT = 180
BVH_USER = ROOT / "data" / "mocap" / "10_02.bvh"


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def peer(*args) -> subprocess.Popen:
    return subprocess.Popen(cli_command("simulate", *map(str, args), "--json"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT, env=cli_env())


def finished(p: subprocess.Popen) -> dict:
    out, err = p.communicate(timeout=TIMEOUT)
    assert p.returncode == 0, err[-2000:]
    return json.loads(out)


def wait_for_line(p: subprocess.Popen, text: str) -> list[str]:
    """Read the peer's stderr until a line holds `text` (the peer's own progress report)."""
    seen = []
    for line in p.stderr:
        seen.append(line)
        if text in line:
            return seen
    raise AssertionError(f"the peer ended without saying {text!r}: {''.join(seen)[-2000:]}")


def junk(port: int) -> int:
    """Datagrams that are not the protocol's, at the host: returns how many were sent."""
    rng = np.random.default_rng(1)
    good = protocol.header_bytes(protocol.Header(protocol.Kind.INPUTS, 0, 0, 1, 0, 0, 0, 0))
    crafted = [good[:10], good[:3] + bytes([9]) + good[4:], b"FVN", struct.pack("<I", 7) * 5]
    flood = [rng.bytes(int(n)) for n in rng.integers(1, 1400, 3000)]   # random bytes, faster than a frame reads
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for data in crafted + flood:
            s.sendto(data, ("127.0.0.1", port))
    return len(crafted) + len(flood)


def seat_records(path) -> dict[int, int]:
    """Sensor samples per seat in an input recording."""
    queue = InputQueue((UserJoints, KeyKick, Control))
    queue.load(path)
    counts: dict[int, int] = {}
    for tick in queue.pending_ticks():
        for seat in queue.drain(tick)[UserJoints]["seat"].tolist():
            counts[seat] = counts.get(seat, 0) + 1
    return counts


def test_two_peers_through_a_lossy_proxy_end_as_the_merged_record_replays(tmp_path):
    port = free_port()
    merged = tmp_path / "merged.rec"
    host = peer("--ticks", TICKS, "--seed", 5, "--net", f"host:{port}", "--record", merged)
    wait_for_line(host, "hosting on")
    with UdpProxy(("127.0.0.1", port), delay=0.05, jitter=0.02, loss=0.05, seed=2) as proxy:
        joiner = peer("--ticks", TICKS, "--seed", 5, "--net", f"join:127.0.0.1:{proxy.port}", "--user-motion", BVH_USER)
        sent = junk(port)
        wait_for_line(joiner, "the match starts")
        proxy.blackout(1.0)   # shorter than disconnect_seconds: both wait, then go on as if nothing happened
        a, b = finished(host), finished(joiner)
        assert proxy.dropped > 0 and proxy.forwarded > 0
    assert a["state_hash"] == b["state_hash"] and a["tick"] == b["tick"] == TICKS
    assert a["net"]["rollbacks"] + b["net"]["rollbacks"] > 0
    assert b["net"]["rtt"] >= 60   # two proxied legs of 50 +- 20 ms
    bad = a["net"]["bad_packets"]   # the kernel's buffer may lose some of a flood before the peer reads it
    assert bad.get("wrong version", 0) >= 1 and bad.get("truncated", 0) >= 2 and 100 < sum(bad.values()) <= sent, bad
    assert a["net"]["desyncs"] == b["net"]["desyncs"] == 0
    assert not any("not answering" in m for m in a["net"]["messages"] + b["net"]["messages"])
    assert a["net"]["waits"] > 0 and b["net"]["waits"] > 0
    counts = seat_records(merged)
    assert counts.get(0, 0) > 0 and counts.get(1, 0) > 0   # both peers' sensors are in the record
    replay = run_cli("simulate", "--ticks", TICKS, "--seed", 5, "--replay", merged, "--json", timeout=TIMEOUT)
    assert replay.returncode == 0, replay.stderr
    assert json.loads(replay.stdout)["state_hash"] == a["state_hash"]


def test_three_peers_and_a_spectator_agree(tmp_path):
    port = free_port()
    merged = tmp_path / "merged.rec"
    host = peer("--ticks", TICKS, "--seed", 7, "--net", f"host:{port}", "--peers", 3, "--record", merged)
    wait_for_line(host, "hosting on")
    with UdpProxy(("127.0.0.1", port), delay=0.05, jitter=0.02, loss=0.05, seed=3) as proxy:
        first = peer("--ticks", TICKS, "--seed", 7, "--net", f"join:127.0.0.1:{proxy.port}", "--user-motion", BVH_USER)
        second = peer("--ticks", TICKS, "--seed", 7, "--net", f"join:127.0.0.1:{proxy.port}", "--player", "Caio")
        watcher = peer("--ticks", TICKS, "--seed", 7, "--net", f"watch:127.0.0.1:{proxy.port}")
        reports = [finished(p) for p in (host, first, second, watcher)]
    assert len({r["state_hash"] for r in reports}) == 1, [r["state_hash"] for r in reports]
    assert sorted(p["name"] for p in reports[0]["net"]["peers"]) == ["Bia", "Caio", "Marta"]   # in the order they came
    assert sum(r["net"]["rollbacks"] for r in reports[:3]) > 0
    assert reports[3]["net"]["rollbacks"] == 0   # a spectator runs confirmed ticks only
    counts = seat_records(merged)
    assert all(counts.get(seat, 0) > 0 for seat in (0, 1, 2)), counts
    replay = run_cli("simulate", "--ticks", TICKS, "--seed", 7, "--replay", merged, "--json", timeout=TIMEOUT)
    assert json.loads(replay.stdout)["state_hash"] == reports[0]["state_hash"]


def test_a_peer_with_another_sport_is_refused_naming_both():
    port = free_port()
    host = peer("--ticks", 100, "--net", f"host:{port}")
    try:
        wait_for_line(host, "hosting on")
        joiner = run_cli("simulate", "--ticks", 100, "--net", f"join:127.0.0.1:{port}",
                         "--sport", "data/sports/jokgu.toml", timeout=TIMEOUT)
        assert joiner.returncode == 2
        assert "refused by the host" in joiner.stderr and "sport differs" in joiner.stderr
        assert "footvolley.toml" in joiner.stderr and "jokgu.toml" in joiner.stderr
    finally:
        host.kill()
        host.communicate()


def test_a_killed_peer_leaves_its_player_to_the_tactics_and_comes_back(tmp_path):
    port = free_port()
    ticks = 2400
    merged = tmp_path / "merged.rec"
    host = peer("--ticks", ticks, "--seed", 3, "--net", f"host:{port}", "--record", merged)
    wait_for_line(host, "hosting on")
    lost = peer("--ticks", ticks, "--seed", 3, "--net", f"join:127.0.0.1:{port}", "--user-motion", BVH_USER)
    wait_for_line(lost, "the match starts")
    wait_for_line(host, "the match starts")
    lost.send_signal(signal.SIGKILL)   # at whatever tick it has reached: the test holds for any
    lost.communicate()
    back = peer("--ticks", ticks, "--seed", 3, "--net", f"join:127.0.0.1:{port}", "--user-motion", BVH_USER)
    a, b = finished(host), finished(back)
    messages = " | ".join(a["net"]["messages"])
    assert "Bia is not answering" in messages and "Bia follows the tactics" in messages and "Bia is back" in messages
    assert a["state_hash"] == b["state_hash"] and b["tick"] == ticks
    replay = run_cli("simulate", "--ticks", ticks, "--seed", 3, "--replay", merged, "--json", timeout=TIMEOUT)
    assert json.loads(replay.stdout)["state_hash"] == a["state_hash"]


def test_a_joiner_that_loses_the_host_goes_on_alone():
    port = free_port()
    host = peer("--ticks", TICKS, "--net", f"host:{port}")
    wait_for_line(host, "hosting on")
    joiner = peer("--ticks", TICKS, "--net", f"join:127.0.0.1:{port}", "--user-motion", BVH_USER)
    wait_for_line(joiner, "the match starts")
    host.send_signal(signal.SIGKILL)
    host.communicate()
    alone = finished(joiner)
    assert alone["tick"] == TICKS
    assert alone["net"]["messages"] == ["host is not answering (2 s): the match goes on here alone, "
                                        "the others' players follow the tactics"]
    assert [p["connected"] for p in alone["net"]["peers"]] == [False, True]


def test_net_flags_are_checked_before_any_work():
    for args, text in ((("--net", "join:nowhere"), "expected host[:PORT]"),
                       (("--net", "host", "--export", "x"), "--net does not go with --export"),
                       (("--peers", "3"), "--peers and --player go with --net")):
        r = run_cli("simulate", "--ticks", 10, *args)
        assert r.returncode == 2 and text in r.stderr, r.stderr
    assert os.path.exists(ROOT / "data" / "net.toml")


def test_a_desync_stops_both_peers_naming_the_tick_and_each_writes_its_snapshot(tmp_path, monkeypatch):
    """Two peers in one process (a thread each); the joiner's world is nudged every frame
    from tick 200 on, as a system reading something outside the world would: the first
    hash compared after it (tick 240, hash_every_ticks 60) stops both."""
    import argparse
    import threading

    from components.body import Position
    from game.match import Match
    from game.net import open_session
    from game.user_input import RealTime

    monkeypatch.chdir(tmp_path)
    port = free_port()
    ends: dict[str, str] = {}

    def build(seed, seats):
        return Match(seed=seed, seats=seats)

    def run(net: str, key: str, nudge: bool) -> None:
        args = argparse.Namespace(net=net, peers=2 if key == "host" else None, player=None, seed=3)
        try:
            session, match = open_session(args, build)
            pace, frames = RealTime(match.world.dt), 0
            while not session.done(600):
                pace.wait(frames)
                frames += 1
                session.advance(600)
                if nudge and match.world.tick >= 200:
                    match.world.column(Position.value)[:, 1] += 1e-6
            ends[key] = "ended"
        except SessionDesync as exc:
            ends[key] = str(exc)

    host = threading.Thread(target=run, args=(f"host:{port}", "host", False))
    host.start()
    run(f"join:127.0.0.1:{port}", "joiner", True)
    host.join(TIMEOUT)
    assert set(ends) == {"host", "joiner"}
    for text in ends.values():
        assert text.startswith("desync at tick 240"), text
    written = sorted(p.name for p in tmp_path.glob("footvolley-desync-*"))
    assert written == ["footvolley-desync-tick240-host.snapshot", "footvolley-desync-tick240-seat1.snapshot"]
    states = [np.load(tmp_path / name) for name in written]
    differing = [k for k in states[0].files if k != "meta" and not np.array_equal(
        states[0][k], states[1][k], equal_nan=states[0][k].dtype.kind == "f")]
    assert differing == ["component~Position~f.value"] and int(states[0]["tick"][0]) == 240


def test_the_window_hosts_a_session_its_keys_cross_the_wire_and_its_hud_names_the_peers():
    import argparse

    import pyglet

    from game.play import Game, _open_window
    from game.user_input import RealTime

    port = free_port()
    joiner = peer("--ticks", 480, "--net", f"join:127.0.0.1:{port}", "--no-user")
    pyglet_mod, window = _open_window(True)
    key = pyglet.window.key
    try:
        game = Game(pyglet_mod, argparse.Namespace(seed=0, sport=None, teams=None, sensor=None, camera="broadcast",
                                                   clips=None, net=f"host:{port}", peers=2, player=None))
        game.draw(1.0)
        pace, frames = RealTime(game.match.world.dt), 0
        while game.match.world.tick < 480:
            pace.wait(frames)
            frames += 1
            game.advance(1)
            if frames == 120:
                game.key(key.SPACE)      # no pause in a shared match
                game.key(key.L)          # a typed right-foot kick: an input like a sensor's
        game.update_hud(None)
        hud = game.lines[-1].text
        game.session.finish(480)
        assert not game.paused
        assert hud.startswith("Net host: Marta (you), Bia (") and "rollbacks" in hud, hud
    finally:
        window.close()
    theirs = finished(joiner)
    typed = [k for k in theirs["user_kicks"] if k["start_tick"] == -1]
    assert typed and typed[0]["foot"] == "right"          # the host's key, played on the joiner's world
    assert theirs["tick"] == 480
