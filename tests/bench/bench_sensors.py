"""Sensor ingest benchmark; prints numbers. Run: .venv/bin/python tests/bench/bench_sensors.py

Per frame: decoding (bytes to samples) and ingesting (samples into the input queue) for
each source kind; per IMU sample: the kick estimator. Then the latency from the frame that
completes a user's kick to the matched clip, in ticks, on the real clips played as a
30 Hz Kinect.
"""

import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from engine.sensors import dualshock, joycon, skeleton  # noqa: E402
from engine.sensors.framing import cobs_encode  # noqa: E402
from engine.sensors.imu import encode_imf1  # noqa: E402
from engine.sensors.imu_kicks import ImuKickEstimator  # noqa: E402
from engine.sensors.sources import DualShockSource, ImuSerialSource, JoyConSource, SkeletonSource  # noqa: E402
from engine.sensors.transports import SerialTransport, UdpTransport  # noqa: E402
from game.config import load_sensors  # noqa: E402
from game.match import Match  # noqa: E402
from game.schedule import input_queue  # noqa: E402
from game.sensor_feed import SensorFeed  # noqa: E402
from tests.support.devices import (
    DS4_CAL,  # noqa: E402
    JOYCON_CAL,  # noqa: E402
)
from tests.support.synthetic import body_tracker_frames, imu_signal, imu_track, real_kick  # noqa: E402

CONFIG = load_sensors()


def best_of(fn, n: int, repeats: int = 5) -> float:
    """Microseconds per call, the median of `repeats` runs of n calls."""
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(n):
            fn(k)
        runs.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(runs)


def skeleton_cost():
    kick = real_kick("10_01", (1, 801))
    frames = body_tracker_frames(kick, skeleton.KINECT_V2)
    wire = [cobs_encode(skeleton.encode(f)) + b"\x00" for f in frames]
    source = SkeletonSource("bench", SerialTransport("loop://", 115200), CONFIG.source)
    decode = best_of(lambda k: source.decode(wire[k % len(wire)]), 2000, 1)  # times go on: one pass
    source = SkeletonSource("bench", SerialTransport("loop://", 115200), CONFIG.source)
    feed = SensorFeed(source, CONFIG, "right", 0.9, 0.8)
    queue = input_queue()
    samples = [source.decode(w) for w in wire]
    feed.leveller.floor = 0.0

    def ingest(k):
        for s in samples[k % len(samples)]:
            queue.push("user_joints", np.concatenate([[s.t], s.joints.reshape(-1)]), tick=k)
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
    feed = SensorFeed(source, CONFIG, "right", match.world.resources["kick_matcher"].leg_length, 0.8)
    arrivals, k, tick_costs = [], 0, []
    t0_device = frames[0].t_us * 1e-6
    while match.world.tick < 120 * 8 and k < len(frames):
        now = match.world.tick / 120
        while k < len(frames) and frames[k].t_us * 1e-6 - t0_device <= now:
            samples = source.decode(cobs_encode(skeleton.encode(frames[k])) + b"\x00")
            for s in samples:
                timed = feed.leveller.push(s.t, s.joints)
                for t, j in timed:
                    match.inputs.push("user_joints", np.concatenate([[t - t0_device], j.reshape(-1)]),
                                      tick=match.world.tick)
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


def main():
    decode, udp_decode, push = skeleton_cost()
    print(f"SKF1 Kinect v2 frame, serial (COBS + CRC + joints): decode {decode:.1f} us")
    print(f"SKF1 Kinect v2 frame, UDP datagram:               decode {udp_decode:.1f} us")
    print(f"one sample into the input queue:                  ingest {push:.1f} us")
    jc, pad, serial_imu, per_sample = imu_costs()
    print(f"Joy-Con 0x30 report (3 samples):                  decode {jc:.1f} us")
    print(f"DualShock 4 Bluetooth report (CRC-32):            decode {pad:.1f} us")
    print(f"IMF1 serial frame (4 samples):                    decode {serial_imu:.1f} us")
    print(f"IMU kick estimator, per sample:                   {per_sample:.1f} us")
    latency, costs = kick_latency()
    print(f"kick to matched clip: {latency} ticks after the deciding frame enters "
          f"(the tick that matches costs {', '.join(f'{c * 1e3:.2f} ms' for c in costs)})")


if __name__ == "__main__":
    main()
