import numpy as np
import pytest

from engine.ecs import Field, Input, InputQueue, RecordingError, SchemaError
from tests.support.declarations import Joints, Key

CHANNELS = (Key, Joints)


def test_drain_returns_one_ticks_records_in_arrival_order():
    q = InputQueue(CHANNELS)
    q.push(Key, tick=5, code=(1, 2))
    q.push(Joints, tick=5, value=np.ones((3, 3)))
    q.push(Key, tick=5, code=(3, 4))
    q.push(Key, tick=6, code=(9, 9))
    batch = q.drain(5)
    assert batch[Key]["code"].tolist() == [[1, 2], [3, 4]]
    assert batch[Joints]["value"].shape == (1, 3, 3)
    assert q.pending_ticks() == [6]
    assert q.drain(4)[Key]["code"].shape == (0, 2)


def test_recording_round_trip_and_partial_load(tmp_path):
    path = tmp_path / "r.rec"
    q = InputQueue(CHANNELS)
    q.record_to(path)
    for t in range(10):
        q.push(Key, tick=t, code=(t, -t))
    q.push(Key, tick=50, code=(99, 99))  # never drained: never entered the simulation, so not recorded
    for t in range(10):
        q.drain(t)
    q.close()
    replay = InputQueue(CHANNELS)
    assert replay.load(path, from_tick=4) == 6  # ticks 4..9; tick 50 was never drained
    assert replay.pending_ticks() == list(range(4, 10))
    assert replay.drain(7)[Key]["code"].tolist() == [[7, -7]]


class Key3(Input):  # a Key whose layout changed: three codes
    code = Field(np.int32, (3,))


class Extra(Input):
    value = Field(np.float64)


def recorded_key(path, code):
    """A recording of one Key record on tick 0."""
    q = InputQueue((Key,))
    q.record_to(path)
    q.push(Key, tick=0, code=code)
    q.drain(0)
    q.close()
    return path


def test_bad_recordings_are_named_errors(tmp_path):
    path = recorded_key(tmp_path / "r.rec", (1, 1))
    data = path.read_bytes()
    (tmp_path / "cut.rec").write_bytes(data[:-3])
    with pytest.raises(RecordingError, match="cut.rec: record at byte .* bad length"):
        InputQueue(CHANNELS).load(tmp_path / "cut.rec")
    (tmp_path / "magic.rec").write_bytes(b"hello")
    with pytest.raises(RecordingError, match="bad magic"):
        InputQueue(CHANNELS).load(tmp_path / "magic.rec")
    renamed = data.replace(b'"Key"', b'"Key3"', 1)   # a channel this game has, with other fields
    (tmp_path / "renamed.rec").write_bytes(renamed)
    with pytest.raises(RecordingError, match=r"recorded channel Key3 has fields \[\['code', '<i4', \[2\]\]\]"):
        InputQueue((Key3,)).load(tmp_path / "renamed.rec")
    with pytest.raises(RecordingError, match="recorded channel 'Key' is not one of Extra"):
        InputQueue((Extra,)).load(path)
    wider = InputQueue((Key, Extra))      # a newer game takes an older recording
    assert wider.load(path) == 1 and wider.drain(0)[Key]["code"].tolist() == [[1, 1]]
    (tmp_path / "old.rec").write_bytes(b'FVINPUT1\n{"channels": {"key": ["<i4", [2]]}}\n')
    with pytest.raises(RecordingError, match="old.rec: an input recording of an older format"):
        InputQueue(CHANNELS).load(tmp_path / "old.rec")
    with pytest.raises(RecordingError, match="cannot read"):
        InputQueue(CHANNELS).load(tmp_path / "missing.rec")


def test_push_checks_channel_fields_and_shape():
    q = InputQueue(CHANNELS)
    with pytest.raises(SchemaError, match="no input channel 'Extra'"):
        q.push(Extra, value=1.0)
    with pytest.raises(SchemaError, match=r"Key.code has shape \(2,\), got \(3,\)"):
        q.push(Key, code=(1, 2, 3))
    with pytest.raises(SchemaError, match=r"Key.code has shape \(2,\), got \(\)"):  # no broadcasting
        q.push(Key, code=5)
    with pytest.raises(SchemaError, match=r"Key takes \['code'\], got \['cod'\]"):
        q.push(Key, cod=(1, 2))


class SeatedKey(Input):   # Key, with a field declared after recordings of Key were made
    code = Field(np.int32, (2,))
    seat = Field(np.int64, default=3)


def test_a_recording_made_before_a_defaulted_field_was_declared_loads_with_the_default(tmp_path):
    path = recorded_key(tmp_path / "old.rec", (4, 5))
    newer = InputQueue((SeatedKey,))
    assert newer.load(_write(tmp_path / "k.rec", path)) == 1
    got = newer.drain(0)[SeatedKey]
    assert got["code"].tolist() == [[4, 5]] and got["seat"].tolist() == [3]
    newer.push(SeatedKey, tick=1, code=(1, 2))      # a defaulted field may be left out ...
    assert newer.drain(1)[SeatedKey]["seat"].tolist() == [3]
    with pytest.raises(SchemaError, match="takes"):  # ... a field without one may not
        newer.push(SeatedKey, tick=1, seat=1)


def _write(to, source):
    to.write_bytes(source.read_bytes().replace(b'"Key"', b'"SeatedKey"', 1))
    return to


def test_a_recording_says_what_it_is_about(tmp_path):
    path = tmp_path / "about.rec"
    q = InputQueue(CHANNELS)
    q.record_to(path, {"seats": [0, 4]})
    q.close()
    replay = InputQueue(CHANNELS)
    replay.load(path)
    assert replay.about == {"seats": [0, 4]}
