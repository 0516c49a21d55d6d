"""Sensor ingest benchmark; prints numbers. Run: .venv/bin/python -m benches.bench_sensors (or ./run bench)

Per frame: tracking a camera's picture (MediaPipe Pose), and a match's tick alone and
beside a tracker in its process; decoding (bytes to samples) and ingesting
(samples into the input queue) for each source kind; per IMU sample: the kick estimator.
Then the latency from the frame that completes a user's kick to the matched clip, in
ticks, on the real clips played as a 30 Hz Kinect.
"""

import itertools
import os
import time

import numpy as np

from benches.timing import figure, per_call
from components.user import UserJoints
from engine.motion.kick_matching import KickMatcher
from engine.sensors import dualshock, joycon, skeleton
from engine.sensors.body import BodyStream
from engine.sensors.framing import cobs_encode
from engine.sensors.imu import encode_imf1
from engine.sensors.imu_kicks import ImuKickEstimator
from engine.sensors.sources import DualShockSource, ImuSerialSource, JoyConSource, SkeletonSource
from engine.sensors.transports import SerialTransport, UdpTransport
from game.config import load_sensors
from game.match import Match
from game.schedule import input_queue
from tests.support.devices import (
    DS4_CAL,
    JOYCON_CAL,
)
from tests.support.synthetic import body_tracker_frames, imu_signal, imu_track, real_kick

CONFIG = load_sensors()


def best_of(fn, n: int, repeats: int = 5) -> float:
    """Microseconds per call of fn(k), k = 0..n-1: the median of `repeats` runs of n calls."""
    calls = itertools.cycle(range(n))
    return per_call(lambda: fn(next(calls)), n, repeats)[1] * 1e6


def skeleton_cost():
    kick = real_kick("10_01", (1, 801))
    frames = body_tracker_frames(kick, skeleton.KINECT_V2)
    wire = [cobs_encode(skeleton.encode(f)) + b"\x00" for f in frames]
    source = SkeletonSource("bench", SerialTransport("loop://", 115200), CONFIG.source)
    decode = best_of(lambda k: source.decode(wire[k % len(wire)]), 2000, 1)  # times go on: one pass
    source = SkeletonSource("bench", SerialTransport("loop://", 115200), CONFIG.source)
    feed = BodyStream(source, CONFIG.body, "right", 0.9, 0.8)
    queue = input_queue()
    samples = [source.decode(w) for w in wire]
    feed.leveller.floor = 0.0

    def ingest(k):
        for s in samples[k % len(samples)]:
            queue.push(UserJoints, tick=k, t=s.t, joints=s.joints)
    push = best_of(ingest, len(samples), 5)
    udp = SkeletonSource("bench", UdpTransport("127.0.0.1", 0), CONFIG.source)
    datagrams = [skeleton.encode(f) for f in frames]
    udp_decode = best_of(lambda k: udp.decode(datagrams[k]), len(datagrams), 1)
    return decode, udp_decode, push


def imu_costs():
    src = JoyConSource("bench", SerialTransport("loop://", 1), CONFIG.source)
    src.calibration = JOYCON_CAL
    reports = [joycon.encode_full_report(k, np.full((3, 6), 100.0 + k)) for k in range(100)]
    jc = best_of(lambda k: src.decode(reports[k % 100]), 5000)

    class Pad:
        product_id, bluetooth, kind = 0x09CC, True, "hid"
    ds = DualShockSource("bench", Pad(), CONFIG.source)
    ds.layout = dualshock.LAYOUTS[("ds4", True)]
    ds.calibration = DS4_CAL
    pad_reports = [dualshock.encode_report(ds.layout, k * 750, [1, 2, 3], [4, 5, 6]) for k in range(100)]
    pad = best_of(lambda k: ds.decode(pad_reports[k % 100]), 5000)

    imf = ImuSerialSource("bench", SerialTransport("loop://", 1), CONFIG.source)
    frames = [cobs_encode(encode_imf1(1, k, k * 20_000, 2048, 16, np.zeros((4, 6)))) + b"\x00" for k in range(5000)]
    imf.decode(b"\x00")
    serial_imu = best_of(lambda k: imf.decode(frames[k]), 5000, 1)

    track = imu_track(real_kick("10_01", (1, 801)))
    t, acc, gyro = imu_signal(track.position, track.frames, track.fps, 200.0)
    from engine.sensors.imu import ImuSamples
    one = [ImuSamples(t[k:k + 1], acc[k:k + 1], gyro[k:k + 1], np.zeros(1, bool)) for k in range(t.size)]
    estimator = ImuKickEstimator(CONFIG.body.estimator)
    per_sample = best_of(lambda k: estimator.push(one[k]), t.size, 1)
    return jc, pad, serial_imu, per_sample


def kick_latency():
    """Ticks from the tick a kick's deciding frame enters the queue to the matched clip."""
    kick = real_kick("10_01", (1, 801))
    frames = body_tracker_frames(kick, skeleton.KINECT_V2, jitter=0.0)
    match = Match(seed=0)
    source = SkeletonSource("bench", SerialTransport("loop://", 115200), CONFIG.source)
    feed = BodyStream(source, CONFIG.body, "right", match.world.resource(KickMatcher).leg_length, 0.8)
    arrivals, k, tick_costs = [], 0, []
    t0_device = frames[0].t_us * 1e-6
    while match.world.tick < 120 * 8 and k < len(frames):
        now = match.world.tick / 120
        while k < len(frames) and frames[k].t_us * 1e-6 - t0_device <= now:
            samples = source.decode(cobs_encode(skeleton.encode(frames[k])) + b"\x00")
            for s in samples:
                timed = feed.leveller.push(s.t, s.joints)
                for t, j in timed:
                    match.inputs.push(UserJoints, tick=match.world.tick, t=t - t0_device, joints=j)
                    arrivals.append((t - t0_device, match.world.tick))
            k += 1
        before = len(match.user_kicks)
        c0 = time.perf_counter()
        match.step()
        cost = time.perf_counter() - c0
        if len(match.user_kicks) > before:
            tick_costs.append(cost)
    out = []
    for kick_report in match.user_kicks:
        # the frame that made the section final is the first sample at or after the end plus
        # the detector's look-ahead; its arrival tick is the latest arrival not after detection
        arrived = max(tick for _, tick in arrivals if tick <= kick_report["detected_tick"])
        out.append(kick_report["detected_tick"] - arrived)
    return out, tick_costs


STANCE_KICKS = ("10_01", "10_02", "10_05", "10_06")   # the shipped kicks that start with a stance to calibrate on


def kick_ready_ticks(rate: float) -> list[int]:
    """Ticks from each shipped kick's own end (its S_H's last frame in the database: the foot
    back down, cut offline from the whole clip) to the tick at which the sample that makes its
    match ready arrives, the clip streamed at `rate` Hz (both feet)."""
    from components.user import USER_WINDOW_FRAMES
    from engine.motion import motion_db
    from engine.motion.kick_matching import match_kick
    from engine.motion.online_hits import DetectorState, OnlineHitDetector
    from game.config import load_motions

    spec = load_motions()
    db, _, _ = motion_db.cached(spec)
    leg = KickMatcher(db, spec).leg_length
    cols = [db.joint_names.index(j) for j in spec.user_joints]
    out = []
    for name in [c + m for c in STANCE_KICKS for m in ("", "_mirror")]:
        clip = db.clip_names.index(name)
        frames = db.clip_frames(clip)
        own_end = int(db.hits.last[int(np.flatnonzero(db.hits.clip == clip)[0])]) - int(db.clip_start[clip])
        keep = np.arange(0, frames.stop - frames.start, 120.0 / rate).astype(int)
        detector = OnlineHitDetector(spec.hit, 120.0, spec.motion_samples, leg, spec.matching.calibration_seconds,
                                     spec.facing_seconds, DetectorState(USER_WINDOW_FRAMES))
        for t, joints in zip(keep / 120.0, db.positions[frames][keep][:, cols]):
            for kick in detector.push(t, joints):
                if match_kick(db, kick.features, spec.matching, spec.mirror_prefixes) is not None and \
                        kick.foot == ("left" if name.endswith("_mirror") else "right"):
                    out.append(round(t * 120.0) - own_end)
    return out


def tracking_ms() -> tuple[float, float] | None:
    """(median, best) ms MediaPipe Pose takes on one frame (matplotlib's 600x512 photograph of
    Grace Hopper, tracked from frame to frame as a camera's are); None without the camera extra."""
    try:
        import cv2
    except ImportError:
        return None
    from matplotlib import cbook

    from engine.sensors.camera import PoseTracker

    frame = cv2.imread(str(cbook.get_sample_data("grace_hopper.jpg", asfileobj=False)))
    tracker = PoseTracker()
    best, median = per_call(lambda: tracker.track(frame), inner=5, repeats=7)
    return median * 1e3, best * 1e3


def ticks_beside_a_tracker(pairs: int = 60, ticks: int = 500, fps: float = 30.0) -> dict | None:
    """One match's tick beside a camera's tracker as the game runs it (its own process on its
    own core, data/sensors.toml's tracker_cores; each tick also reads what it has tracked),
    tracking the photograph as a 30 fps camera delivers it, against the same match without
    it: the tracker's process frozen (SIGSTOP) and not read. The machine's speed drifts by
    more than the tracker could change a tick, so short blocks of `ticks` ticks alternate
    (beside, without; then without, beside) `pairs` times: the ratio beside / without of
    each pair's medians (their median and quartiles; 1.0: no worse), and of all the ticks'
    mean and p99. Also what a read costs a tick when nothing has been tracked, the
    tracker's frames per second and ms a frame. None without the camera extra."""
    try:
        import cv2  # noqa: F401 - the camera extra
    except ImportError:
        return None
    import signal
    from functools import partial

    from benches.paced_camera import PacedPhotograph
    from engine.sensors.camera import CameraTransport

    match = Match(seed=0)
    match.run(240)

    def block(camera=None) -> np.ndarray:
        out = np.empty(ticks)
        for k in range(ticks):
            t0 = time.perf_counter()
            match.step()
            if camera is not None:
                camera.read(t0)
            out[k] = time.perf_counter() - t0
        return out

    camera = CameraTransport(0, False, CONFIG.source.min_visibility, tracker_cores=CONFIG.source.tracker_cores,
                             check_seconds=CONFIG.source.check_seconds, capture=partial(PacedPhotograph, fps))
    camera.open()
    tracker = camera._running.process.pid
    beside, without = [], []
    try:
        # its graph starts on the first frame (a second or so): not timed; on the clock the blocks read by, so a
        # tracker that dies first is an error check_seconds later, not a wait for ever
        while not camera.read(time.perf_counter()):
            time.sleep(0.01)
        for _ in range(4):            # a second or more of frames tracked beside the game
            block(camera)
        rate, ms = camera.tracking_fps, camera.tracking_seconds * 1e3
        for k in range(2 * pairs):
            running = (k % 4) in (0, 3)
            os.kill(tracker, signal.SIGCONT if running else signal.SIGSTOP)
            (beside if running else without).append(block(camera if running else None))
        os.kill(tracker, signal.SIGSTOP)
        time.sleep(0.1)
        camera.read(time.perf_counter())   # what was sent before it stopped
        read_us = per_call(lambda: camera.read(time.perf_counter()), inner=10_000, repeats=5)[0] * 1e6
    finally:
        os.kill(tracker, signal.SIGCONT)   # (a frozen tracker would never see close's stop)
        camera.close()
    pair = np.median(beside, axis=1) / np.median(without, axis=1)
    everything_beside, everything_without = np.concatenate(beside), np.concatenate(without)
    return {"median": float(np.median(pair)), "quartiles": np.percentile(pair, [25, 75]),
            "mean": float(everything_beside.mean() / everything_without.mean()),
            "p99": float(np.percentile(everything_beside, 99) / np.percentile(everything_without, 99)),
            "without_us": float(np.median(everything_without) * 1e6), "read_us": read_us, "fps": rate, "ms": ms}


def main():
    tracked = tracking_ms()
    figure("sensors: a camera frame (600x512) through MediaPipe Pose, on one thread",
           "no camera extra" if tracked is None else f"{tracked[0]:.1f} ms median, {tracked[1]:.1f} best",
           "33 ms (a 30 fps camera)")
    beside = ticks_beside_a_tracker()
    figure("sensors: the tracker's process beside a match, tracking a 30 fps camera's frames",
           "no camera extra" if beside is None else f"{beside['fps']:.1f} frames/s, {beside['ms']:.1f} ms a frame",
           "30 fps, 50 ms from frame to queue")
    figure("sensors: one match's tick beside that tracker / without it (frozen), in alternating blocks",
           "no camera extra" if beside is None else
           f"median {beside['median']:.3f}x (quartiles of the blocks {beside['quartiles'][0]:.2f}-"
           f"{beside['quartiles'][1]:.2f}), mean {beside['mean']:.3f}x, p99 {beside['p99']:.2f}x "
           f"(without: median {beside['without_us']:.0f} us; a read with nothing tracked {beside['read_us']:.2f} us)",
           "no worse beside: 1.0x")
    decode, udp_decode, push = skeleton_cost()
    figure("sensors: SKF1 Kinect v2 frame, serial (COBS + CRC + joints), decode", f"{decode:.1f} us", "20 us with ingest")
    figure("sensors: SKF1 Kinect v2 frame, UDP datagram, decode", f"{udp_decode:.1f} us", "20 us with ingest")
    figure("sensors: one sample into the input queue, ingest", f"{push:.1f} us", "20 us with decode")
    jc, pad, serial_imu, per_sample = imu_costs()
    figure("sensors: Joy-Con 0x30 report (3 samples), decode", f"{jc:.1f} us", "20 us with ingest")
    figure("sensors: DualShock 4 Bluetooth report (CRC-32), decode", f"{pad:.1f} us", "20 us with ingest")
    figure("sensors: IMF1 serial frame (4 samples), decode", f"{serial_imu:.1f} us", "20 us with ingest")
    figure("sensors: IMU kick estimator, per sample", f"{per_sample:.1f} us", "none")
    latency, costs = kick_latency()
    figure("sensors: kick to matched clip, ticks after the deciding frame enters",
           f"{latency} (the tick that matches costs {', '.join(f'{c * 1e3:.2f} ms' for c in costs)})", "1 tick")
    for rate in (120.0, 30.0):
        ready = kick_ready_ticks(rate)
        figure(f"sensors: shipped kicks at {rate:.0f} Hz, ticks from the foot back down to the match",
               f"p50 {np.percentile(ready, 50):.0f}, p95 {np.percentile(ready, 95):.0f} (each: {ready})", "4 ticks")


if __name__ == "__main__":
    main()
