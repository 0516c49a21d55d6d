"""Deterministic-tick tests: same seed, data and inputs give the same hash at every tick."""

import json
import zipfile

import numpy as np
import pytest

from components.body import Position
from conftest import run_cli
from engine import SnapshotError, World
from game.session import Session
from helpers import Ping, Slot


def trace(seed, ticks, impulses=()):
    session = Session(seed=seed)
    for tick, vec in impulses:
        session.inputs.push("impulse", vec, tick=tick)
    hashes = []
    session.run(ticks, hashes)
    return hashes


def test_same_seed_gives_identical_hash_sequences():
    a = trace(11, 400, [(50, (0, 3, 0))])
    b = trace(11, 400, [(50, (0, 3, 0))])
    assert a == b
    assert len(set(a)) == 400  # the state really changes every tick


def test_seed_and_input_each_change_the_run():
    base = trace(11, 200)
    assert trace(12, 200)[-1] != base[-1]
    kicked = trace(11, 200, [(120, (1, 0, 0))])
    assert kicked[:120] == base[:120]  # identical until the input's tick ...
    assert kicked[120] != base[120]  # ... and different from it on


def test_hash_covers_every_column_the_generator_and_the_events():
    world = World(seed=1)
    e = world.spawn({Slot: {"value": 3}, Position: {"value": (1, 2, 3)}})
    h0 = world.state_hash()
    world.store(Position).columns["value"][0, 2] += 1e-12
    h1 = world.state_hash()
    assert h1 != h0
    world.rng.random()
    h2 = world.state_hash()
    assert h2 != h1
    world.events(Ping).emit(source=e)
    h3 = world.state_hash()
    assert h3 != h2
    world.tick += 1
    assert world.state_hash() != h3


def test_snapshot_restored_in_a_new_process_continues_bit_for_bit(tmp_path):
    snap, rec = tmp_path / "k80.snap", tmp_path / "in.rec"
    full = run_cli("simulate", "--ticks", 200, "--seed", 5, "--json", "--trace", "--snapshot", snap,
                   "--snapshot-at", 80, "--impulse", "100:0,2,0", "--impulse", "30:1,0,0", "--record", rec)
    assert full.returncode == 0, full.stderr
    hashes = json.loads(full.stdout)["hashes"]
    resumed = run_cli("simulate", "--restore", snap, "--replay", rec, "--ticks", 120, "--json", "--trace")
    assert resumed.returncode == 0, resumed.stderr
    out = json.loads(resumed.stdout)
    assert out["start_tick"] == 80 and out["seed"] == 5
    assert out["hashes"] == hashes[80:]


def test_replaying_a_recorded_input_file_reproduces_the_run(tmp_path):
    rec = tmp_path / "in.rec"
    live = run_cli("simulate", "--ticks", 300, "--seed", 2, "--json", "--record", rec,
                   "--impulse", "40:0,5,0", "--impulse", "40:-1,0,0", "--impulse", "250:0,0,3")
    replay = run_cli("simulate", "--ticks", 300, "--seed", 2, "--json", "--replay", rec)
    plain = run_cli("simulate", "--ticks", 300, "--seed", 2, "--json")
    assert live.returncode == replay.returncode == plain.returncode == 0
    assert json.loads(replay.stdout)["state_hash"] == json.loads(live.stdout)["state_hash"]
    assert json.loads(plain.stdout)["state_hash"] != json.loads(live.stdout)["state_hash"]


def test_snapshot_round_trip_in_process_and_schema_check(tmp_path):
    session = Session(seed=9)
    session.run(77)
    path = tmp_path / "s.snap"
    session.world.snapshot(path)
    expected = []
    session.run(50, expected)
    other = Session(seed=0)
    other.restore(path)
    got = []
    other.run(50, got)
    assert got == expected

    # A snapshot whose saved schema differs from the declaration is refused by name.
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(bytes(arrays["meta"]).decode())
    meta["schemas"]["component:Position"] = [["value", "<f4", [3]]]
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    bad = tmp_path / "bad.snap"
    with open(bad, "wb") as f:
        np.savez(f, **arrays)
    with pytest.raises(SnapshotError, match="component:Position was saved as"):
        Session().restore(bad)


def test_corrupt_snapshot_is_one_clear_error(tmp_path):
    junk = tmp_path / "junk.snap"
    junk.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(SnapshotError, match="junk.snap: not a readable snapshot"):
        Session().restore(junk)
    r = run_cli("simulate", "--ticks", 1, "--restore", junk)
    assert r.returncode == 2
    assert r.stderr.strip().startswith("footvolley: error:") and "junk.snap" in r.stderr
    assert r.stderr.count("\n") == 1


def test_snapshot_write_is_atomic(tmp_path):
    session = Session(seed=1)
    session.run(10)
    path = tmp_path / "s.snap"
    session.world.snapshot(path)
    before = path.read_bytes()
    session.run(10)
    session.world.snapshot(path)
    assert path.read_bytes() != before
    assert zipfile.is_zipfile(path)
    assert [p.name for p in tmp_path.iterdir()] == ["s.snap"]  # no temporary left behind


def test_atomic_path_leaves_the_old_file_on_error(tmp_path):
    from engine.atomic import atomic_path

    target = tmp_path / "data.bin"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            with open(tmp, "wb") as f:
                f.write(b"half")
            raise RuntimeError("disk full")
    assert target.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["data.bin"]
