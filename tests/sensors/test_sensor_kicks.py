"""From a kick to the matched clip through each sensor path, on data synthesised from the
real clips (marked `synthetic`): a foot IMU's samples through the estimator; Joy-Con,
DualShock and serial-IMU reports and SKF1 skeleton frames through their transports and
the game's ingest. What comes out must match what went in: foot exact, direction within
45 degrees, peak speed within 15 % from skeletons and 25 % from IMUs."""


import numpy as np
import pytest

from engine.sensors import dualshock, skeleton
from engine.sensors.framing import cobs_encode
from engine.sensors.imu import encode_imf1, from_raw
from engine.sensors.imu_kicks import ImuKickEstimator
from game.config import load_sensors
from game.match import Match
from game.user_input import UserInput
from tests.support.devices import (
    DS4_CAL,
    FakeClock,
    FakeDualShock,
    FakeJoyCon,
    PacedFirmware,
    hid_info,
    joycon_counts,
    pieces,
)
from tests.support.synthetic import (
    angle_gap,
    body_tracker_frames,
    imu_signal,
    imu_track,
    kick_direction,
    quantised,
    real_kick,
)

pytestmark = pytest.mark.synthetic
CONFIG = load_sensors()
KICKS = [("10_01", (1, 801), False), ("10_01", (1, 801), True), ("10_02", (1, 590), False),
         ("10_05", (1, 436), False), ("10_06", (1, 572), True)]


@pytest.fixture(scope="module")
def tracks():
    return {(c, m): imu_track(real_kick(c, f, m)) for c, f, m in KICKS}


@pytest.mark.parametrize("clip, frames, mirrored", KICKS)
def test_estimator_recovers_peak_speed_and_direction(tracks, clip, frames, mirrored):
    track = tracks[(clip, mirrored)]
    t, acc, gyro = imu_signal(track.position, track.frames, track.fps, 200.0)
    rng = np.random.default_rng(3)
    raw = np.column_stack([quantised(acc, 2048, np.array([0.01, -0.02, 0.015]), 20, rng),
                           quantised(gyro, 16.4, np.array([1.5, -2.0, 0.8]), 8, rng)])
    swings = ImuKickEstimator(CONFIG.body.estimator).push(from_raw(t, raw, 2048, 16.4))
    assert len(swings) == 1
    s = swings[0]
    assert s.peak_speed == pytest.approx(track.v_max, rel=0.25)
    assert angle_gap(s.direction, track.direction) <= 45.0
    assert np.linalg.norm(s.velocity[0]) == 0.0 and np.linalg.norm(s.velocity[-1]) == pytest.approx(0.0, abs=1e-9)


def test_estimator_stays_quiet_at_rest_and_drops_a_too_long_swing():
    rng = np.random.default_rng(0)
    t = np.arange(0, 4.0, 0.005)
    still = np.column_stack([rng.normal(0, 0.01, (t.size, 2)), 1 + rng.normal(0, 0.01, t.size),
                             rng.normal(0, 1.0, (t.size, 3))])
    est = ImuKickEstimator(CONFIG.body.estimator)
    from engine.sensors.imu import ImuSamples
    assert est.push(ImuSamples(t, still[:, :3], still[:, 3:], np.zeros(t.size, bool))) == []
    assert est.attitude is not None                   # calibrated by the rest
    spin = still.copy()
    spin[(t > 1.0) & (t < 3.5), 5] += 400.0           # 2.5 s of turning: no kick is that long
    est = ImuKickEstimator(CONFIG.body.estimator)
    assert est.push(ImuSamples(t, spin[:, :3], spin[:, 3:], np.zeros(t.size, bool))) == []
    assert est.rejected == 1


# -- through the game: the match's report says what the user's player will kick ----------
def run_match(sensor, seconds, before_tick=lambda now: None, until=lambda user: True, **kwargs):
    """Play a match with the user on `sensor`: until `until(user)` holds, then `seconds` more
    (each tick: `before_tick(now)`, the sensor pumped at the tick's time, one step)."""
    match = Match(seed=0)
    user = UserInput(match, sensor, **kwargs)

    def step():
        now = match.world.tick / 120
        before_tick(now)
        user.pump(now)
        match.step()

    while not until(user) and match.world.tick < 120 * 60:
        step()
    for _ in range(int(seconds * 120)):
        step()
    return match, user




def check_kick(match, track, tolerance):
    kicks = match.user_kicks
    assert len(kicks) == 1, kicks
    k = kicks[0]
    assert k["foot"] == track.foot
    assert k["v_max"] == pytest.approx(track.v_max, rel=tolerance)
    assert angle_gap(k["direction"], track.direction) <= 45.0
    assert match.db.clip_names[match.db.hits.clip[k["hit"]]].endswith("_mirror") == (track.foot == "left")


@pytest.mark.parametrize("clip, mirrored", [("10_01", False), ("10_06", True)])
def test_joycon_kick_end_to_end(tracks, clip, mirrored):
    track = tracks[(clip, mirrored)]
    t, acc, gyro = imu_signal(track.position, track.frames, track.fps, 200.0)
    clock = FakeClock()
    side = "L" if mirrored else "R"
    device = FakeJoyCon(clock, side)
    device.play(joycon_counts(acc, gyro, np.random.default_rng(5)), 0.05)
    pid = 0x2006 if mirrored else 0x2007

    def tick(now):
        clock.now = now

    match, user = run_match(f"joycon:{side}", t[-1] + 0.5, tick, hid_opener=lambda info: device,
                            enumerate_fn=lambda: [hid_info(0x057E, pid, True)])
    assert user.status.frames > 0 and user.status.dropped == 0 and user.status.reconnects == 0
    check_kick(match, track, 0.25)


def pad_run(track, key, rate=250.0, seed=9):
    """A DualShock 4 or DualSense streaming the track at `rate`, through the match."""
    t, acc, gyro = imu_signal(track.position, track.frames, track.fps, rate)
    layout = dualshock.LAYOUTS[key]
    clock = FakeClock()
    device = FakeDualShock(clock, layout, DS4_CAL)
    rng = np.random.default_rng(seed)
    cal = DS4_CAL
    lsb_dps = (cal.gyro_plus[0] - cal.gyro_minus[0]) / (cal.speed_plus + cal.speed_minus)
    lsb_g = (cal.acc_plus[0] - cal.acc_minus[0]) / 2.0
    gyro_c = np.clip(np.round(gyro * lsb_dps + rng.normal(0, 3, gyro.shape)), -32767, 32767)
    acc_c = np.clip(np.round(acc * lsb_g + (cal.acc_plus[0] - lsb_g) + rng.normal(0, 30, acc.shape)), -32767, 32767)
    ticks = (t / layout.timestamp_seconds).round().astype(np.int64)
    for k in range(t.size):
        device.stream.append((0.05 + t[k], dualshock.encode_report(layout, int(ticks[k]), gyro_c[k], acc_c[k])))
    product = 0x0CE6 if key[0] == "dualsense" else 0x09CC
    return run_match("dualshock", t[-1] + 0.5, lambda now: setattr(clock, "now", now), hid_opener=lambda info: device,
                     enumerate_fn=lambda: [hid_info(0x054C, product, key[1])])


@pytest.mark.parametrize("key", [("dualsense", False), ("ds4", True)])
def test_pad_kick_end_to_end_clips_and_says_so(tracks, key):
    """A pad's accelerometer stops at about +-4 g (8400 counts per g in int16) and a kick
    passes 20 g: the kick is still found, with the right foot and direction, but its speed
    comes out low, and the clipped samples are counted for the HUD rather than hidden.
    (The Joy-Con at +-16 g and a serial IMU meet the 25 % bound; a pad cannot.)"""
    track = tracks[("10_05", False)]
    match, user = pad_run(track, key)
    assert user.status.frames > 0 and user.status.dropped == 0
    assert user.status.clipped > 0
    kicks = match.user_kicks
    assert len(kicks) == 1 and kicks[0]["foot"] == track.foot
    assert angle_gap(kicks[0]["direction"], track.direction) <= 45.0
    assert kicks[0]["v_max"] < track.v_max


def test_serial_imu_kick_end_to_end(tracks, pty_pair):
    master, port = pty_pair
    track = tracks[("10_02", False)]
    rate = CONFIG.source.imu_rate_hz
    t, acc, gyro = imu_signal(track.position, track.frames, track.fps, rate)
    rng = np.random.default_rng(2)
    raw = np.column_stack([quantised(acc, 2048, np.array([0.02, 0.0, -0.01]), 15, rng),
                           quantised(gyro, 16, np.array([-1.0, 2.0, 0.5]), 6, rng)])
    per_frame = 4
    wire = b"\x00" + b"".join(
        cobs_encode(encode_imf1(1, k, int(round(t[k * per_frame] * 1e6)), 2048, 16, raw[k * per_frame:(k + 1) * per_frame]))
        + b"\x00" for k in range(t.size // per_frame))
    frames = t.size // per_frame
    firmware = PacedFirmware(master, pieces(wire, 97), 230400)

    def power_on(now):  # once the port is open (pyserial flushes what came before)
        if now > 0:
            firmware.pump(now)

    # The samples carry the device's clock, so when the bytes arrive does not change the kick.
    match, user = run_match(f"imu-serial:{port}@230400", 0.5, power_on, until=lambda u: u.status.frames >= frames)
    assert user.status.frames == frames and user.status.dropped == 0
    check_kick(match, track, 0.25)


# -- skeletons: positions measured, not estimated ----------------------------------------
SKELETON_KICKS = [("10_01", (1, 801), False), ("10_02", (1, 590), True), ("10_06", (1, 572), False)]


def check_skeleton_kick(match, kick):
    kicks = [k for k in match.user_kicks if k["v_max"] > 0.5 * kick.v_max]
    assert len(kicks) >= 1, match.user_kicks
    k = max(kicks, key=lambda k: k["v_max"])
    assert k["foot"] == kick.foot
    assert k["v_max"] == pytest.approx(kick.v_max, rel=0.15)
    assert angle_gap(k["direction"], kick_direction(kick)) <= 45.0


@pytest.mark.parametrize("clip, frames, mirrored, layout, text", [
    *[(c, f, m, skeleton.KINECT_V2, False) for c, f, m in SKELETON_KICKS],
    ("10_01", (1, 801), True, skeleton.MEDIAPIPE_WORLD, True),
])
def test_skeleton_over_serial_end_to_end(pty_pair, clip, frames, mirrored, layout, text):
    """Kinect v2 frames as COBS binary, MediaPipe world landmarks as the text twin; noise
    between frames and damaged frames among them."""
    master, port = pty_pair
    kick = real_kick(clip, frames, mirrored)
    sent = body_tracker_frames(kick, layout, seed=len(clip))
    rng = np.random.default_rng(1)
    wire = bytearray(b"" if text else b"\x00")      # a COBS stream opens with a delimiter
    for k, f in enumerate(sent):
        payload = bytearray(skeleton.encode_text(f) if text else skeleton.encode(f))
        if k % 17 == 5:
            payload[30] ^= 0x01                       # a frame the checksum rejects
        wire += payload if text else cobs_encode(bytes(payload)) + b"\x00"
        if k % 23 == 7:
            wire += rng.integers(1, 256, 30).astype(np.uint8).tobytes() + (b"\r\n" if text else b"\x00")   # line noise, then a delimiter
    firmware = PacedFirmware(master, pieces(bytes(wire), 97), 115200)

    def power_on(now):  # once the port is open (pyserial flushes what came before)
        if now > 0:
            firmware.pump(now)

    good = len(sent) - len(range(5, len(sent), 17))
    match, user = run_match(f"skf1-serial:{port}", 1.0, power_on, until=lambda u: u.status.frames >= good)
    assert user.status.frames == good and user.status.dropped >= len(range(5, len(sent), 17))
    check_skeleton_kick(match, kick)


def test_azure_skeleton_over_udp_end_to_end():
    """Azure Kinect frames (float32 millimetres, Y down), one datagram each. The frames
    carry the tracker's clock, so they may all be sent at once."""
    import socket

    kick = real_kick("10_05", (1, 436))
    sent = body_tracker_frames(kick, skeleton.AZURE_KINECT, seed=3, yaw=-30.0)
    out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    out.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)
    users = []

    def send_once(now):
        if now > 0 and users:                      # the first poll has bound the port
            address = ("127.0.0.1", users.pop().feed.source.transport.address[1])
            for f in sent:
                out.sendto(skeleton.encode(f, int16_mm=False), address)

    match = Match(seed=0)
    user = UserInput(match, "skf1-udp:127.0.0.1:0")
    users.append(user)
    for _ in range(int((sent[-1].t_us * 1e-6 - 5.0 + 1.0) * 120)):
        now = match.world.tick / 120
        send_once(now)
        user.pump(now)
        match.step()
    out.close()
    assert user.status.frames == len(sent) and user.status.dropped == 0
    check_skeleton_kick(match, kick)
