"""The sensor commands: `sensors`, `record`, and `--sensor` on simulate and play; a
capture replays the run it was recorded in, bit for bit, in a new process."""

import dataclasses
import json
import socket
import subprocess
import sys

import numpy as np
import pytest

from engine.sensors.capture import read_capture
from game.match import Match
from game.user_input import UserInput
from tests.support import ROOT, run_cli
from tests.support.devices import FakeClock, FakeJoyCon, hid_info, joycon_counts
from tests.support.synthetic import imu_signal, imu_track, real_kick

TICKS = 600


@pytest.fixture(scope="module")
def joycon_capture(tmp_path_factory):
    """A live Joy-Con run recorded to a capture: (its path, the live run's hash and kicks)."""
    track = imu_track(real_kick("10_01", (1, 801)))
    t, acc, gyro = imu_signal(track.position, track.frames, track.fps, 200.0)
    clock = FakeClock()
    device = FakeJoyCon(clock, "R")
    device.play(joycon_counts(acc, gyro, np.random.default_rng(5)), 0.05)
    path = tmp_path_factory.mktemp("capture") / "kick.fvcap"
    match = Match(seed=4)
    user = UserInput(match, "joycon:R", record_capture=str(path), hid_opener=lambda info: device,
                     enumerate_fn=lambda: [hid_info(0x057E, 0x2007, True)])
    for _ in range(TICKS):
        clock.now = match.world.tick / 120
        user.pump(clock.now)
        match.step()
    user.close()
    return path, match.world.state_hash(), match.user_kicks


def simulate_json(*args):
    out = run_cli("simulate", "--ticks", TICKS, "--seed", 4, "--json", *args)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


@pytest.mark.synthetic
def test_a_capture_holds_set_up_and_data(joycon_capture):
    path, _, kicks = joycon_capture
    header, chunks = read_capture(path)
    assert header["sensor"] == "joycon:R" and header["transport"] == "hid" and header["product_id"] == 0x2007
    assert {c.kind for c in chunks} == {0}            # reads only: a Joy-Con has no feature reports
    replies = [c.data[14] for c in chunks if c.data[0] == 0x21]
    assert replies == [0x10, 0x10, 0x40, 0x41, 0x03]  # the set-up's replies, in order, before the data
    assert all(c.data[0] == 0x30 for c in chunks[len(replies):])
    assert len(kicks) == 1


@pytest.mark.synthetic
def test_replaying_a_capture_reproduces_the_live_run_in_a_new_process(joycon_capture, tmp_path):
    path, live_hash, live_kicks = joycon_capture
    renamed = tmp_path / "kick.bin"  # a capture is known by its content, not its name
    renamed.write_bytes(path.read_bytes())
    first = simulate_json("--sensor", f"replay:{path}")
    second = simulate_json("--sensor", f"replay:{renamed}")
    assert first["state_hash"] == second["state_hash"] == live_hash
    assert [(k["clip"], k["variant"], k["foot"]) for k in first["user_kicks"]] == \
        [(k["clip"], k["variant"], k["foot"]) for k in live_kicks]
    assert first["sensor"]["frames"] > 0 and first["sensor"]["dropped"] == 0
    assert first["sensor"]["connected"] and first["sensor"]["message"] == "connected"  # read before it closed


@pytest.mark.synthetic
def test_record_from_a_capture_writes_a_capture_that_replays_the_same(joycon_capture, tmp_path):
    path, live_hash, _ = joycon_capture
    again = tmp_path / "again.fvcap"
    out = run_cli("record", "--sensor", f"replay:{path}", "--out", again, "--json")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["frames"] > 0 and summary["dropped"] == 0 and not (tmp_path / "again.fvcap.part").exists()
    assert simulate_json("--sensor", f"replay:{again}")["state_hash"] == live_hash


@pytest.mark.synthetic
@pytest.mark.parametrize("fail_at", [1, 40])
def test_record_stopped_by_an_error_leaves_no_part_file(joycon_capture, tmp_path, monkeypatch, fail_at):
    """An error mid-record: what came is kept as a valid capture (nothing when nothing came),
    never a .part, and the error is not swallowed."""
    from engine.sensors.capture import read_capture
    from engine.sensors.sources import Source
    from game.recording import record

    path, _, _ = joycon_capture
    real, calls = Source.poll, []

    def failing(self, now):
        calls.append(now)
        if len(calls) == fail_at:
            raise RuntimeError("the machine ran out of something")
        return real(self, now)

    monkeypatch.setattr(Source, "poll", failing)
    out = tmp_path / "stopped.fvcap"
    with pytest.raises(RuntimeError, match="ran out"):
        record(f"replay:{path}", str(out), None, None)
    assert not (tmp_path / "stopped.fvcap.part").exists()
    if fail_at == 1:
        assert not out.exists()
    else:
        header, chunks = read_capture(out)
        assert header["sensor"] == "joycon:R" and chunks


def free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


@pytest.mark.synthetic
def test_record_a_live_udp_bridge(tmp_path):
    from engine.sensors import skeleton
    from tests.support.synthetic import body_tracker_frames

    frames = body_tracker_frames(real_kick("10_05", (1, 436)), skeleton.KINECT_V2)[:40]
    port = free_udp_port()
    out_path = tmp_path / "bridge.fvcap"
    env_cmd = [sys.executable, "-m", "game", "record", "--sensor", f"skf1-udp:127.0.0.1:{port}", "--out",
               str(out_path), "--frames", "30", "--seconds", "60", "--json"]
    import os
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(env_cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, env=env)
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    k = 0
    while proc.poll() is None:              # the bridge keeps sending until the recorder has enough
        lap, f = divmod(k, len(frames))     # later laps later in time: a tracker's clock only goes on
        frame = dataclasses.replace(frames[f], t_us=frames[f].t_us + lap * 2_000_000)
        sender.sendto(skeleton.encode(frame) if k % 9 else b"noise", ("127.0.0.1", port))
        k += 1
        try:
            proc.wait(timeout=0.002)
        except subprocess.TimeoutExpired:
            pass
    stdout, stderr = proc.communicate()
    assert proc.returncode == 0, stderr
    summary = json.loads(stdout)
    assert summary["frames"] >= 30
    header, chunks = read_capture(out_path)
    assert header["transport"] == "udp" and len(chunks) == summary["chunks"]


def test_sensors_lists_without_opening(tmp_path):
    out = run_cli("sensors", "--json")
    assert out.returncode == 0, out.stderr
    found = json.loads(out.stdout)
    assert set(found) == {"serial", "hid", "cameras"}
    assert found["hid"] == [] and found["cameras"] == []   # no HID device or camera on this machine
    assert all(set(p) == {"device", "vid", "pid", "description"} for p in found["serial"])
    text = run_cli("sensors")
    assert "HID devices: none" in text.stdout and "cameras: none" in text.stdout


@pytest.mark.parametrize("args, message", [
    (("simulate", "--ticks", "5", "--sensor", "kinect"), "unknown source 'kinect'"),
    (("simulate", "--ticks", "5", "--sensor", "replay:/nowhere.fvcap"), "no such file"),
    (("simulate", "--ticks", "5", "--sensor", "joycon", "--user-motion", "x.bvh"), "at most one"),
    (("record", "--sensor", "joycon", "--out", "/nowhere/x.fvcap"), "no such folder"),
    (("record", "--sensor", "skf1-serial:/dev/x@fast", "--out", "x.fvcap"), "baud rate"),
])
def test_bad_sensor_flags_exit_2_with_one_line(args, message):
    out = run_cli(*args)
    assert out.returncode == 2
    assert message in out.stderr and out.stderr.count("\n") == 1


@pytest.mark.synthetic
def test_a_damaged_capture_is_refused_by_name_and_byte(joycon_capture, tmp_path):
    path, _, _ = joycon_capture
    bad = tmp_path / "cut.fvcap"
    data = path.read_bytes()
    bad.write_bytes(data[:len(data) - 7])
    out = run_cli("simulate", "--ticks", "5", "--sensor", f"replay:{bad}")
    assert out.returncode == 2 and str(bad) in out.stderr and "truncated record at byte" in out.stderr


def test_a_sensor_that_is_not_there_does_not_stop_the_game():
    out = run_cli("simulate", "--ticks", "240", "--sensor", "joycon", "--json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["tick"] == 240 and not report["sensor"]["connected"]
    assert "no HID device" in report["sensor"]["message"]


@pytest.mark.gl
@pytest.mark.synthetic
def test_play_headless_with_a_replayed_capture(joycon_capture, tmp_path):
    path, _, _ = joycon_capture
    shot = tmp_path / "shot.png"
    out = run_cli("play", "--headless", "--ticks", "400", "--sensor", f"replay:{path}", "--screenshot", shot)
    assert out.returncode == 0, out.stderr
    assert shot.stat().st_size > 1000


def test_a_live_run_is_paced_by_the_clock_it_is_given():
    from game.user_input import RealTime

    now = [100.0]
    slept = []

    def sleep(seconds):
        slept.append(seconds)
        now[0] += seconds

    pace = RealTime(1 / 120, clock=lambda: now[0], sleep=sleep)
    assert pace.wait(0) == 0.0 and slept == []          # the first tick runs at once
    now[0] += 0.001                                     # the tick took 1 ms ...
    assert pace.wait(1) == pytest.approx(1 / 120)       # ... so the next waits for its time
    assert slept == [pytest.approx(1 / 120 - 0.001)]
    now[0] += 0.05                                      # a slow frame: behind, no waiting
    assert pace.wait(2) == pytest.approx(1 / 120 + 0.05) and len(slept) == 1
