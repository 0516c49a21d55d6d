"""Soak: a long match, twice (not in CI): `python -m benches.soak [minutes of game time]`.

Once with the shipped default user, once with a noisy sensor replayed from a capture
(real kicks sent as SKF1 frames over serial, with line noise, corrupted frames and dropped
frames). Prints wall time, peak memory, and what must never happen: a NaN in the state, a
ball off the court, a pass that arrived without being met."""

from __future__ import annotations

import dataclasses
import os
import resource
import sys
import tempfile
import time

import numpy as np

from benches.timing import figure
from components.ball import Ball
from components.body import Position
from components.rally import Rally
from engine.sensors import skeleton
from engine.sensors.capture import DATA, CaptureWriter
from engine.sensors.framing import cobs_encode
from game.match import DEFAULT_USER_MOTION, Match
from game.user_input import UserInput
from game.user_motion import load_user_motion
from tests.support.synthetic import body_tracker_frames, real_kick

CONTACT_TOLERANCE = 0.02  # m: a received pass meets the receiver's foot within this (the contact test's bound)
NAN_MEANS_NONE = {"d_m", "next_dm"}  # D_m of a kick the tactics chose: NaN on purpose


def noisy_capture(path: str, seconds: float, seed: int = 5) -> int:
    """A capture of `seconds` of a body tracker kicking again and again, with noise bytes,
    bit flips and missing frames; returns the frames written."""
    rng = np.random.default_rng(seed)
    lap = body_tracker_frames(real_kick("10_01", (1, 801)), skeleton.KINECT_V2)
    lap_seconds = (lap[-1].t_us - lap[0].t_us) * 1e-6 + 1.0
    header = {"sensor": "skf1-serial:/dev/soak", "transport": "serial", "product_id": None, "bluetooth": False}
    writer = CaptureWriter(path, lambda: header)
    written, k = 0, 0
    while True:
        n, f = divmod(k, len(lap))
        frame = lap[f]
        t = (frame.t_us - lap[0].t_us) * 1e-6 + n * lap_seconds
        if t > seconds:
            break
        k += 1
        if rng.random() < 0.02:
            continue                                  # lost on the wire
        data = bytearray(b"\x00" + cobs_encode(skeleton.encode(dataclasses.replace(
            frame, seq=k & 0xFFFF, t_us=frame.t_us + int(n * lap_seconds * 1e6)))) + b"\x00")
        if rng.random() < 0.02:
            data[rng.integers(1, len(data) - 1)] ^= 0x40   # a bit flip: its CRC or COBS refuses it
        if rng.random() < 0.01:
            data += rng.integers(1, 256, int(rng.integers(1, 80))).astype(np.uint8).tobytes()  # line noise
        writer.write(t, DATA, bytes(data))
        written += 1
    writer.close()
    return written


def soak(ticks: int, sensor: str | None) -> dict:
    match = Match(seed=1)
    user = None
    if sensor is None:
        load_user_motion(match.inputs, DEFAULT_USER_MOTION, match.spec, 1.0 / match.world.dt)
    else:
        user = UserInput(match, sensor=sensor)
    w = match.world
    court = match.sport.court
    nans = off_court = 0
    t0 = time.perf_counter()
    for tick in range(ticks):
        if user is not None:
            user.pump()
        match.step()
        if tick % 1200 == 0:  # every 10 s of game time: the whole state
            for store in w._stores.values():
                for name, col in store.columns.items():
                    if name in NAN_MEANS_NONE:
                        continue
                    live = col[:store.count]
                    if live.dtype.kind == "f" and np.isnan(live).any():
                        nans += 1
            q = w.query(Ball, Position)
            pos = w.column(Position.value)[q.rows[Position]]
            far = (np.abs(pos[:, 0]) > court.length) | (np.abs(pos[:, 2]) > court.width) | (pos[:, 1] < 0.0)
            off_court += int(far.sum())
    wall = time.perf_counter() - t0
    status = user.status.as_dict() if user is not None and user.status is not None else None
    if user is not None:
        user.close()
    arrived = [p for p in match.passes if "arrived_tick" in p]
    unmet = [p for p in arrived if p["point_to"] is None and
             (p["contact_error"] is None or abs(p["contact_error"]) > CONTACT_TOLERANCE)]
    return {"wall": wall, "passes": len(match.passes), "arrived": len(arrived), "unmet": len(unmet), "nans": nans,
            "off_court": off_court, "rallies": int(w.get(match.match, Rally.rallies)), "sensor": status,
            "kicks": len(match.user_kicks)}


def main() -> None:
    minutes = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
    ticks = int(minutes * 60 * 120)
    for label, make in (("default user", None), ("noisy replayed sensor", "capture")):
        with tempfile.TemporaryDirectory() as tmp:
            sensor = None
            if make:
                path = os.path.join(tmp, "soak.fvcap")
                frames = noisy_capture(path, minutes * 60)
                sensor = f"replay:{path}"
                print(f"soak: capture of {frames:,} frames ({os.path.getsize(path) / 1e6:.0f} MB)", flush=True)
            r = soak(ticks, sensor)
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        figure(f"soak: {label}, {minutes:g} min of game time ({ticks:,} ticks)",
               f"wall {r['wall']:.0f} s, peak memory {peak:.0f} MB (this process so far), {r['passes']} passes, "
               f"{r['rallies']} rallies, {r['kicks']} user kicks", "real time or faster")
        figure(f"soak: {label}, what must not happen",
               f"{r['nans']} NaN checks failed, {r['off_court']} balls off the court, {r['unmet']} of "
               f"{r['arrived']} arrived passes not met within {CONTACT_TOLERANCE * 100:g} cm", "0, 0, 0")
        if r["sensor"] is not None:
            s = r["sensor"]
            figure(f"soak: {label}, sensor", f"{s['frames']:,} frames, {s['dropped']:,} dropped "
                   f"({', '.join(f'{k}: {v}' for k, v in s['drops'].items())}), {s['lost']:,} lost", "none")


if __name__ == "__main__":
    main()
