"""A snapshot is checked whole before it replaces anything: a refused one is one SnapshotError
naming the file, and the world it was restored into is left exactly as it was."""

import io
import json
import zipfile

import numpy as np
import pytest

from engine.ecs import SnapshotError, World
from tests.support.declarations import Pair, Ping, Slot

PRINT = {"sport": "a" * 64, "motions": "b" * 64}


def saved(tmp_path, fingerprint=PRINT):
    w = World(seed=3)
    ids = [w.spawn({Slot: {"value": k}, Pair: {"a": (k, -k), "flag": k % 2 == 0}}) for k in range(5)]
    w.despawn(ids[1])
    w.events(Ping).emit(source=7)
    w.tick = 42
    path = tmp_path / "good.snap"
    w.snapshot(path, fingerprint)
    return path, w.state_hash()


def contents(path):
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    return arrays, json.loads(bytes(arrays["meta"]).decode())


def rewrite(tmp_path, arrays, meta=None, name="bad.snap"):
    if meta is not None:
        arrays = dict(arrays, meta=np.frombuffer(json.dumps(meta).encode(), np.uint8))
    path = tmp_path / name
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    return path


def target():
    """A world with state of its own, to see that a refused restore leaves it untouched."""
    w = World(seed=11)
    w.spawn({Slot: {"value": 99}})
    w.tick = 7
    return w, w.state_hash()


def test_a_good_snapshot_restores_the_same_state(tmp_path):
    path, expected = saved(tmp_path)
    w, _ = target()
    w.restore(path, PRINT)
    assert w.state_hash() == expected


def _wrong_dtype(arrays, meta):
    arrays["component~Slot~f.value"] = arrays["component~Slot~f.value"].astype(np.float32)


def _wrong_shape(arrays, meta):
    arrays["component~Pair~f.a"] = arrays["component~Pair~f.a"][:, :1]


def _dead_entity(arrays, meta):
    ids = arrays["component~Slot~entities"].copy()
    ids[0] = (ids[0] & 0xFFFFFFFF) + (5 << 32)   # a generation the allocator never gave that slot
    arrays["component~Slot~entities"] = ids


def _extra_key(arrays, meta):
    arrays["component~Slot~f.extra"] = np.zeros(4)


def _bad_seed(arrays, meta):
    meta["seed"] = "three"


def _bad_rng(arrays, meta):
    meta["rng"] = {"bit_generator": "MT19937"}


def _other_data(arrays, meta):
    meta["fingerprint"] = {"sport": "c" * 64, "motions": "b" * 64}


def _huge_slot_count(arrays, meta):
    arrays["alloc~generations"] = np.zeros(1 << 23, np.int64)
    arrays["alloc~alive"] = np.zeros(1 << 23, np.bool_)


@pytest.mark.parametrize("damage, message", [
    (_wrong_dtype, r"array component/Slot/f.value is float32 \(4,\), expected int64 \(4,\)"),
    (_wrong_shape, r"array component/Pair/f.a is float64 \(4, 1\), expected float64 \(4, 2\)"),
    (_dead_entity, "Slot rows name entities the allocator does not hold"),
    (_extra_key, r"Slot holds \[.*'f.extra'.*\], expected"),
    (_bad_seed, "metadata seed: expected int"),
    (_bad_rng, "metadata rng: not a PCG64 state"),
    (_other_data, "made with other data files \\(motions bbbbbbbbbbbb, sport cccccccccccc\\); this game runs "
                  "motions bbbbbbbbbbbb, sport aaaaaaaaaaaa"),
    (_huge_slot_count, "entity slots, more than"),
])
def test_a_damaged_snapshot_is_refused_and_the_world_left_as_it_was(tmp_path, damage, message):
    path, _ = saved(tmp_path)
    arrays, meta = contents(path)
    damage(arrays, meta)
    bad = rewrite(tmp_path, arrays, meta)
    w, before = target()
    with pytest.raises(SnapshotError, match=message) as refused:
        w.restore(bad, PRINT)
    assert "bad.snap" in str(refused.value)
    assert w.state_hash() == before and w.tick == 7


def test_a_header_claiming_a_huge_array_allocates_nothing(tmp_path):
    """A .npy header saying 2^40 float64 values (8 TiB): refused from the header alone."""
    path, _ = saved(tmp_path)
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": (1 << 40,)})
    bad = tmp_path / "huge.snap"
    with zipfile.ZipFile(path) as good, zipfile.ZipFile(bad, "w") as out:
        for name in good.namelist():
            out.writestr(name, good.read(name))
        out.writestr("component~Slot~f.big.npy", b"\x93NUMPY\x01\x00" + header.getvalue()[8:])
    w, before = target()
    with pytest.raises(SnapshotError, match="huge.snap: not a readable snapshot .*is not one a snapshot holds"):
        w.restore(bad, PRINT)
    assert w.state_hash() == before


@pytest.mark.parametrize("data", [b"", b"PK\x03\x04 not really a zip", b"\x00" * 100])
def test_a_file_that_is_no_snapshot_is_one_error(tmp_path, data):
    bad = tmp_path / "junk.snap"
    bad.write_bytes(data)
    w, before = target()
    with pytest.raises(SnapshotError, match="junk.snap: not a readable snapshot"):
        w.restore(bad, PRINT)
    assert w.state_hash() == before


def test_zip_features_numpy_cannot_read_are_one_error(tmp_path):
    """A member stored with a compression method zipfile does not know (99: AES), or one that
    claims to be encrypted: refused like any unreadable file."""
    path, _ = saved(tmp_path)
    data = bytearray(path.read_bytes())
    for flag, method in ((0, 99), (1, 0)):  # general-purpose flag bit 0: encrypted
        patched = bytearray(data)
        at = 0
        while (at := patched.find(b"PK\x01\x02", at)) >= 0:   # every central-directory entry
            patched[at + 8] |= flag
            patched[at + 10:at + 12] = method.to_bytes(2, "little") if method else patched[at + 10:at + 12]
            at += 4
        bad = tmp_path / f"zip{flag}{method}.snap"
        bad.write_bytes(bytes(patched))
        w, before = target()
        with pytest.raises(SnapshotError, match="not a readable snapshot"):
            w.restore(bad, PRINT)
        assert w.state_hash() == before
