"""Inputs for fuzzing the decoders: valid frames made by the project's own encoders, then
mutated (bytes flipped, inserted, deleted, cut short) and, where a frame carries a
checksum, given the right checksum again, so the mutation reaches the parser behind it.
Shared by tests/sensors/test_sensor_fuzz.py (bounded, in the suite) and benches/fuzz.py
(1e5+ inputs per decoder)."""

from __future__ import annotations

import os
import random
import struct
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine.sensors import dualshock, joycon, skeleton
from engine.sensors.framing import FrameError, Splitter, cobs_decode, cobs_encode, crc16_ccitt, crc32_ps, nmea_checksum
from engine.sensors.imu import decode_imf1, encode_imf1, format_mpu6050_line, parse_mpu6050_line
from tests.support import ROOT
from tests.support.devices import DS4_CAL, JOYCON_CAL


def mutate(data: bytes, rng: random.Random, edits: int) -> bytes:
    """`data` with `edits` random byte edits: flip, insert, delete, or cut the tail."""
    out = bytearray(data)
    for _ in range(edits):
        kind = rng.randrange(4)
        at = rng.randrange(len(out) + 1)
        if kind == 0 and out:
            out[min(at, len(out) - 1)] = rng.randrange(256)
        elif kind == 1:
            out[at:at] = bytes([rng.randrange(256)]) * rng.choice((1, 1, 1, 8, 300))
        elif kind == 2 and out:
            del out[at:at + rng.randrange(1, 5)]
        elif out:
            del out[at:]
    return bytes(out)


def with_crc16(body: bytes) -> bytes:
    return body + struct.pack("<H", crc16_ccitt(body))


def with_crc32_ps(body: bytes) -> bytes:
    return body + struct.pack("<I", crc32_ps(body))


def with_nmea(line: bytes) -> bytes:
    """A text sentence $BODY*HH with its checksum made right again."""
    body = line.strip().lstrip(b"$").split(b"*")[0]
    return b"$" + body + b"*%02X\r\n" % nmea_checksum(body)


@dataclass(frozen=True)
class Target:
    """One decoder under fuzz: valid inputs, how a mutated one gets its checksum back, and the call."""
    name: str
    valid: Callable[[random.Random], bytes]
    reseal: Callable[[bytes], bytes]
    decode: Callable[[bytes], object]


def _skeleton_frame(rng: random.Random, layout: int) -> skeleton.SkeletonFrame:
    n = skeleton.LAYOUTS[layout].joints
    pos = np.array([[rng.uniform(-2, 2), rng.uniform(0, 2), rng.uniform(1, 4)] for _ in range(n)])
    return skeleton.SkeletonFrame(layout, skeleton.NATIVE, 0, rng.randrange(65536), rng.randrange(1 << 40),
                                  np.arange(n), pos, np.full(n, 2, np.uint8))


def _skf1_binary(rng: random.Random) -> bytes:
    return skeleton.encode(_skeleton_frame(rng, rng.choice(sorted(skeleton.LAYOUTS))), int16_mm=rng.random() < 0.5)


def _skf1_text(rng: random.Random) -> bytes:
    return skeleton.encode_text(_skeleton_frame(rng, rng.choice(sorted(skeleton.LAYOUTS))))


def _imf1(rng: random.Random) -> bytes:
    raw = np.array([[rng.randrange(-30000, 30000) for _ in range(6)] for _ in range(rng.randrange(1, 6))])
    return encode_imf1(1, rng.randrange(65536), rng.randrange(1 << 40), 2048, 16, raw)


def _mpu(rng: random.Random) -> bytes:
    return format_mpu6050_line([rng.randrange(-32768, 32768) for _ in range(6)])


def _joycon(rng: random.Random) -> bytes:
    raw = np.array([[rng.randrange(-30000, 30000) for _ in range(6)] for _ in range(3)])
    return joycon.encode_full_report(rng.randrange(256), raw)


_DS4_BT = dualshock.LAYOUTS[("ds4", True)]


def _ds4_bt(rng: random.Random) -> bytes:
    return dualshock.encode_report(_DS4_BT, rng.randrange(65536), [rng.randrange(-9000, 9000) for _ in range(3)],
                                   [rng.randrange(-9000, 9000) for _ in range(3)])


def _cobs(rng: random.Random) -> bytes:
    return cobs_encode(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300))))


def _split(data: bytes) -> object:
    return Splitter(b"\x00", 1024).feed(data)


def _same(data: bytes) -> bytes:
    return data


_DS4_BT_CAL_LAYOUT = dualshock.LAYOUTS[("ds4", True)]


def _joycon_cal(rng: random.Random) -> bytes:
    return JOYCON_CAL.encode()


def _ds4_cal(rng: random.Random) -> bytes:
    return DS4_CAL.encode(_DS4_BT_CAL_LAYOUT)


TARGETS = (
    Target("SKF1 binary", _skf1_binary, lambda b: with_crc16(b[:-2]) if len(b) >= 2 else b, skeleton.decode),
    Target("SKF1 text", _skf1_text, with_nmea, skeleton.decode_text),
    Target("IMF1", _imf1, lambda b: with_crc16(b[:-2]) if len(b) >= 2 else b, lambda b: decode_imf1(b, 200.0)),
    Target("MPU6050 text", _mpu, _same, parse_mpu6050_line),
    Target("Joy-Con 0x30", _joycon, _same, lambda b: joycon.decode_full_report(b, JOYCON_CAL, 16, 0.0)),
    Target("DualShock 4 BT", _ds4_bt, lambda b: with_crc32_ps(b[:-4]) if len(b) >= 4 else b,
           lambda b: dualshock.decode_report(b, _DS4_BT, DS4_CAL)),
    Target("Joy-Con calibration", _joycon_cal, _same, joycon.Calibration.parse),
    Target("DualShock 4 calibration", _ds4_cal, _same, lambda b: dualshock.Calibration.parse(b, _DS4_BT_CAL_LAYOUT)),
    Target("COBS", _cobs, _same, cobs_decode),
    Target("COBS splitter", _cobs, _same, _split),
)


def one_input(target: Target, rng: random.Random) -> bytes:
    """A mutated valid input (resealed half of the time), or random bytes one time in eight."""
    if rng.random() < 0.125:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(0, 200)))
    data = mutate(target.valid(rng), rng, rng.randrange(1, 4))
    return target.reseal(data) if rng.random() < 0.5 else data


def outcome(target: Target, data: bytes) -> str:
    """'ok' or 'FrameError'; anything else propagates (the property under test)."""
    try:
        target.decode(data)
    except FrameError:
        return "FrameError"
    return "ok"


# -- files: each loader, on mutations of a file the project's own writer made ------------------

@dataclass(frozen=True)
class FileTarget:
    """A loader under fuzz: a valid file's bytes, the name it must have, the call, and the
    one error type it may raise."""
    name: str
    valid: Callable[[], bytes]
    filename: str
    load: Callable[[str], object]
    error: type[Exception]


def _bvh() -> bytes:
    from engine.motion.bvh import read_bvh, write_bvh
    from engine.motion.motion_edit import crop

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "small.bvh")
        write_bvh(crop(read_bvh(ROOT / "data" / "mocap" / "10_03.bvh"), 1, 12), path)
        return Path(path).read_bytes()


def _recording() -> bytes:
    from components.user import UserJoints
    from game.schedule import input_queue

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "r.rec")
        q = input_queue()
        q.record_to(path)
        for k in range(6):
            q.push(UserJoints, tick=k, t=k / 30, joints=np.full((5, 3), 0.1 * k))
            q.drain(k)
        q.close()
        return Path(path).read_bytes()


def _capture() -> bytes:
    from engine.sensors.capture import DATA, CaptureWriter

    header = {"sensor": "skf1-serial:/dev/x", "transport": "serial", "product_id": None, "bluetooth": False}
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "c.fvcap")
        w = CaptureWriter(path, lambda: header)
        for k in range(4):
            w.write(k * 0.03, DATA, b"\x00" + cobs_encode(skeleton.encode(_skeleton_frame(random.Random(k), 1))) + b"\x00")
        w.close()
        return Path(path).read_bytes()


def _snapshot() -> bytes:
    from engine.ecs import World
    from tests.support.declarations import Pair, Ping, Slot

    w = World(seed=2)
    for k in range(4):
        w.spawn({Slot: {"value": k}, Pair: {"a": (k, k), "flag": True}})
    w.events(Ping).emit(source=3)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "s.snap")
        w.snapshot(path, {"sport": "x"})
        return Path(path).read_bytes()


def _restore(path: str) -> object:
    from engine.ecs import World

    World().restore(path, {"sport": "x"})
    return None


def _data_file(relative: str) -> Callable[[], bytes]:
    """A shipped data file, its relative paths made absolute so a copy elsewhere still loads."""
    data = str(ROOT / "data")
    return lambda: ((ROOT / "data" / relative).read_bytes()
                    .replace(b'"../motions/', f'"{data}/motions/'.encode()).replace(b'"../mocap/', f'"{data}/mocap/'.encode()))


def _check(path: str) -> object:
    from game.config import check_file

    return check_file(path)


def _file_targets() -> tuple[FileTarget, ...]:
    from engine.ecs import RecordingError, SnapshotError
    from engine.motion.bvh import BvhError, read_bvh
    from engine.sensors.capture import read_capture
    from game.config import DataError
    from game.schedule import input_queue

    return (
        FileTarget("BVH", _bvh, "clip.bvh", read_bvh, BvhError),
        FileTarget("input recording", _recording, "r.rec", lambda p: input_queue().load(p), RecordingError),
        FileTarget("capture", _capture, "c.fvcap", read_capture, RecordingError),
        FileTarget("snapshot", _snapshot, "s.snap", _restore, SnapshotError),
        *(FileTarget(f"TOML {rel}", _data_file(rel), rel, _check, DataError)
          for rel in ("engine.toml", "sensors.toml", "net.toml", "sports/footvolley.toml", "motions/footvolley.toml",
                      "teams/default.toml")),
    )


FILE_TARGETS = _file_targets()


def one_file_input(valid: bytes, rng: random.Random) -> bytes:
    """A mutated valid file, or random bytes one time in ten."""
    return mutate(valid, rng, rng.randrange(1, 4)) if rng.random() < 0.9 else rng.randbytes(200)


def file_outcome(target: FileTarget, data: bytes, folder: str) -> str:
    """'ok' or the loader's error's name; anything else propagates (the property under test).
    The file is written under `folder` with the target's name (a TOML kind is known by its folder)."""
    path = os.path.join(folder, target.filename)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    Path(path).write_bytes(data)
    try:
        target.load(path)
    except target.error as exc:
        return type(exc).__name__
    return "ok"
