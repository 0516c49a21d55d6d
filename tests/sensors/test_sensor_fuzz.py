"""Every decoder returns a value or raises FrameError, and every file loader returns or raises
its own error type, whatever the bytes: mutations of valid frames and files made by the
project's own writers (frames resealed with the right checksum, so the parser behind it is
reached) and random bytes. Bounded here; benches/fuzz.py runs many more."""

import random
import struct
import tempfile
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.sensors import skeleton
from engine.sensors.framing import FrameError, crc16_ccitt
from engine.sensors.imu import parse_mpu6050_line
from engine.sensors.sources import SkeletonSource
from engine.sensors.transports import SerialTransport
from game.config import load_sensors
from tests.support.fuzzing import FILE_TARGETS, TARGETS, file_outcome, one_file_input, one_input, outcome, with_nmea

SETTINGS = load_sensors().source
for _target in TARGETS:  # compile each decoder's kernels before any example is timed
    outcome(_target, _target.valid(random.Random(0)))
VALID = {t.name: t.valid() for t in FILE_TARGETS}


MEMORY_BOUND = 64 << 20  # bytes one input may make a decoder or loader allocate at its peak


def bounded(fn):
    """fn(), with the peak of what it allocated (numpy's buffers included) checked."""
    tracemalloc.start()
    try:
        result = fn()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < MEMORY_BOUND, f"{peak / 2**20:.0f} MiB for one input"
    return result


@pytest.mark.parametrize("target", TARGETS, ids=lambda t: t.name)
@given(seed=st.integers(0, 2**32 - 1))
@settings(max_examples=150, deadline=500)
def test_a_decoder_returns_or_raises_its_typed_error(target, seed):
    data = one_input(target, random.Random(seed))
    assert bounded(lambda: outcome(target, data)) in ("ok", "FrameError")


def test_a_crc_valid_frame_declaring_more_joints_than_it_carries_is_a_frame_error():
    n = skeleton.LAYOUTS[skeleton.KINECT_V2].joints
    frame = skeleton.SkeletonFrame(skeleton.CUSTOM, skeleton.NATIVE, 0, 1, 10, np.arange(4), np.zeros((4, 3)), None)
    good = skeleton.encode(frame)
    head = bytearray(good[:-2])
    struct.pack_into("<H", head, 10, n * 9)           # the joint count (HEADER: <4sBBBBHHQ): far more than the bytes
    with pytest.raises(FrameError, match="custom joint ids declared"):
        skeleton.decode(bytes(head) + struct.pack("<H", crc16_ccitt(bytes(head))))


@pytest.mark.parametrize("line, message", [
    (with_nmea(b"$SKF1,128,1,10,0,1," + b"9" * 400 + b",0,0,2*00"), "not an integer of a sensible size"),
    (b"a/g:\t" + b"9" * 400 + b"\t0\t0\t0\t0\t0\r\n", "not an integer of a sensible size"),
])
def test_a_number_of_hundreds_of_digits_is_a_frame_error(line, message):
    decode = skeleton.decode_text if line.startswith(b"$") else parse_mpu6050_line
    with pytest.raises(FrameError, match=message):
        decode(line)


def test_a_frame_no_decoder_foresaw_is_dropped_by_reason_and_the_stream_goes_on(monkeypatch):
    """A decoder bug (here: one frame raising ZeroDivisionError) costs that frame only."""
    from engine.sensors.framing import cobs_encode

    frames = [skeleton.SkeletonFrame(skeleton.KINECT_V2, skeleton.NATIVE, 0, k, 1_000 * k, np.arange(25),
                                     np.tile([0.0, 1.0, 2.0], (25, 1)), np.full(25, 2, np.uint8)) for k in range(3)]
    real = skeleton.decode

    def flaky(payload):
        got = real(payload)
        if got.seq == 1:
            raise ZeroDivisionError("a bug")
        return got

    monkeypatch.setattr(skeleton, "decode", flaky)
    source = SkeletonSource("fuzz", SerialTransport("loop://", 115200), SETTINGS)
    assert source.poll(0.0) == []                                # connects
    source.transport.write(b"\x00" + b"".join(cobs_encode(skeleton.encode(f)) + b"\x00" for f in frames))
    got = source.poll(0.01)
    assert [s.t for s in got] == pytest.approx([0.0, 0.002])     # frames 0 and 2 (1 ms apart per seq)
    assert source.status.connected and source.status.drops["undecodable (ZeroDivisionError)"] == 1


@pytest.mark.parametrize("target", FILE_TARGETS, ids=lambda t: t.name)
@given(seed=st.integers(0, 2**32 - 1))
@settings(max_examples=40, deadline=3000)
def test_a_loader_returns_or_raises_its_typed_error(target, seed):
    """BVH, input recordings, captures, snapshots and every TOML kind, mutated."""
    data = one_file_input(VALID[target.name], random.Random(seed))
    with tempfile.TemporaryDirectory() as folder:
        assert bounded(lambda: file_outcome(target, data, folder)) in ("ok", target.error.__name__)


def test_the_memory_bound_sees_numpy_buffers():
    with pytest.raises(AssertionError, match="MiB for one input"):
        bounded(lambda: np.ones(MEMORY_BOUND // 8 + 1))
    assert bounded(lambda: np.ones(1000).sum()) == 1000
