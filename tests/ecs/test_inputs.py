import numpy as np
import pytest

from engine.ecs import InputQueue, RecordingError, SchemaError

CHANNELS = {"key": ("<i4", (2,)), "joints": ("<f8", (3, 3))}


def test_drain_returns_one_ticks_records_in_arrival_order():
    q = InputQueue(CHANNELS)
    q.push("key", (1, 2), tick=5)
    q.push("joints", np.ones((3, 3)), tick=5)
    q.push("key", (3, 4), tick=5)
    q.push("key", (9, 9), tick=6)
    batch = q.drain(5)
    assert batch["key"].tolist() == [[1, 2], [3, 4]]
    assert batch["joints"].shape == (1, 3, 3)
    assert q.pending_ticks() == [6]
    assert q.drain(4)["key"].shape == (0, 2)


def test_recording_round_trip_and_partial_load(tmp_path):
    path = tmp_path / "r.rec"
    q = InputQueue(CHANNELS)
    q.record_to(path)
    for t in range(10):
        q.push("key", (t, -t), tick=t)
    q.push("key", (99, 99), tick=50)  # never drained: never entered the simulation, so not recorded
    for t in range(10):
        q.drain(t)
    q.close()
    replay = InputQueue(CHANNELS)
    assert replay.load(path, from_tick=4) == 6  # ticks 4..9; tick 50 was never drained
    assert replay.pending_ticks() == list(range(4, 10))
    assert replay.drain(7)["key"].tolist() == [[7, -7]]


def test_bad_recordings_are_named_errors(tmp_path):
    path = tmp_path / "r.rec"
    q = InputQueue(CHANNELS)
    q.record_to(path)
    q.push("key", (1, 1), tick=0)
    q.drain(0)
    q.close()
    data = path.read_bytes()
    (tmp_path / "cut.rec").write_bytes(data[:-3])
    with pytest.raises(RecordingError, match="cut.rec: record at byte .* bad length"):
        InputQueue(CHANNELS).load(tmp_path / "cut.rec")
    (tmp_path / "magic.rec").write_bytes(b"hello")
    with pytest.raises(RecordingError, match="bad magic"):
        InputQueue(CHANNELS).load(tmp_path / "magic.rec")
    with pytest.raises(RecordingError, match="recorded channel 'key'"):
        InputQueue(dict(CHANNELS, key=("<i4", (3,)))).load(path)
    wider = InputQueue(dict(CHANNELS, extra=("<f8", (1,))))      # a newer game takes an older recording
    assert wider.load(path) == 1 and wider.drain(0)["key"].tolist() == [[1, 1]]
    with pytest.raises(RecordingError, match="cannot read"):
        InputQueue(CHANNELS).load(tmp_path / "missing.rec")


def test_push_checks_channel_and_shape():
    q = InputQueue(CHANNELS)
    with pytest.raises(SchemaError, match="no input channel 'mouse'"):
        q.push("mouse", (0, 0))
    with pytest.raises(SchemaError, match=r"shape \(2,\)"):
        q.push("key", (1, 2, 3))
