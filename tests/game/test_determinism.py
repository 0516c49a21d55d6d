"""Deterministic-tick tests: same seed, data and inputs give the same hash at every tick."""

import json
import zipfile

import numpy as np
import pytest

from components.body import Position
from engine.ecs import SnapshotError, World
from game.match import DEFAULT_USER_MOTION, Match
from game.user_motion import load_user_motion
from tests.support import ROOT, run_cli
from tests.support.declarations import Ping, Slot


def match(seed, user=True):
    m = Match(seed=seed)
    if user:
        load_user_motion(m.inputs, DEFAULT_USER_MOTION, m.spec, 1.0 / m.world.dt)
    return m


def trace(seed, ticks, user=True):
    hashes = []
    match(seed, user).run(ticks, hashes)
    return hashes


def test_same_seed_gives_identical_hash_sequences():
    a = trace(11, 600)
    b = trace(11, 600)
    assert a == b
    assert len(set(a)) == 600  # the state really changes every tick


def test_seed_and_user_input_each_change_the_run():
    base = match(11)
    base.run(3000)
    other_seed = match(12)
    other_seed.run(3000)
    assert other_seed.world.state_hash() != base.world.state_hash()
    assert [p["clip"] for p in other_seed.passes] != [p["clip"] for p in base.passes]  # the tactics draw
    quiet = match(11, user=False)
    quiet.run(3000)
    first_user_pass = next(i for i, p in enumerate(base.passes) if p["D_m"] is not None)
    # The user's kick is chosen when the user's player's next kick is planned: on a pass to it
    # or on its serve. The first such plan after the kick is the first the user changes.
    user, heard = base.sport.user_player, base.user_kicks[0]["detected_tick"]
    to_user = next(i for i, p in enumerate(base.passes) if p["receiver"] == user and p["arrival_tick"] > heard)
    same = min(to_user, first_user_pass)
    assert quiet.passes[:same] == base.passes[:same]  # the same until the user's kick ...
    assert quiet.passes[same:first_user_pass + 1] != base.passes[same:first_user_pass + 1]   # ... and not after
    assert quiet.passes[first_user_pass]["D_m"] is None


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
    snap, rec = tmp_path / "k1200.snap", tmp_path / "in.rec"
    full = run_cli("simulate", "--ticks", 3000, "--seed", 5, "--json", "--trace", "--snapshot", snap,
                   "--snapshot-at", 1200, "--record", rec)
    assert full.returncode == 0, full.stderr
    out = json.loads(full.stdout)
    assert any(p["D_m"] is not None for p in out["passes"])  # the user's kicks are in the run
    resumed = run_cli("simulate", "--restore", snap, "--replay", rec, "--ticks", 1800, "--json", "--trace")
    assert resumed.returncode == 0, resumed.stderr
    again = json.loads(resumed.stdout)
    assert again["start_tick"] == 1200 and again["seed"] == 5
    assert again["hashes"] == out["hashes"][1200:]


def test_replaying_a_recorded_input_file_reproduces_the_run(tmp_path):
    rec = tmp_path / "in.rec"
    clip = ROOT / "data" / "mocap" / "10_02.bvh"
    live = run_cli("simulate", "--ticks", 1200, "--seed", 2, "--json", "--record", rec, "--user-motion", clip)
    replay = run_cli("simulate", "--ticks", 1200, "--seed", 2, "--json", "--replay", rec)
    plain = run_cli("simulate", "--ticks", 1200, "--seed", 2, "--json", "--no-user")
    assert live.returncode == replay.returncode == plain.returncode == 0, live.stderr
    live_out = json.loads(live.stdout)
    assert [k["clip"] for k in live_out["user_kicks"]] == ["10_02"]  # the BVH came in as a sensor would
    assert json.loads(replay.stdout)["state_hash"] == live_out["state_hash"]
    assert json.loads(plain.stdout)["state_hash"] != live_out["state_hash"]


def test_snapshot_round_trip_in_process_and_schema_check(tmp_path):
    m = match(9)
    m.run(300)
    path = tmp_path / "s.snap"
    m.snapshot(path)
    expected = []
    m.run(400, expected)
    other = match(0)
    other.restore(path)
    got = []
    other.run(400, got)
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
        match(0).restore(bad)


def test_corrupt_snapshot_is_one_clear_error(tmp_path):
    junk = tmp_path / "junk.snap"
    junk.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(SnapshotError, match="junk.snap: not a readable snapshot"):
        match(0).restore(junk)
    r = run_cli("simulate", "--ticks", 1, "--restore", junk)
    assert r.returncode == 2
    assert r.stderr.strip().startswith("footvolley: error:") and "junk.snap" in r.stderr
    assert r.stderr.count("\n") == 1


def test_snapshot_write_is_atomic(tmp_path):
    m = match(1)
    m.run(10)
    path = tmp_path / "s.snap"
    m.snapshot(path)
    before = path.read_bytes()
    m.run(10)
    m.snapshot(path)
    assert path.read_bytes() != before
    assert zipfile.is_zipfile(path)
    assert [p.name for p in tmp_path.iterdir()] == ["s.snap"]  # no temporary left behind


def test_atomic_path_leaves_the_old_file_on_error(tmp_path):
    from engine.ecs.atomic import atomic_path

    target = tmp_path / "data.bin"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            with open(tmp, "wb") as f:
                f.write(b"half")
            raise RuntimeError("disk full")
    assert target.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["data.bin"]


def test_a_freshly_compiled_run_for_another_cpu_gives_the_same_hash_as_a_cached_one(tmp_path):
    """Kernels compiled afresh and kernels loaded from the cache lay memory out differently:
    a kernel that read past an array's end would give different results between the two.
    The fresh ones are compiled for numba's generic x86-64 CPU, the cached ones for this
    host's (numba compiles for the host by default): two peers on different processors get
    the same hash, since no kernel is compiled with fastmath (no fused or reordered
    arithmetic). Checked by hand on an AMD EPYC: generic, skylake-avx512 and the host agree."""
    import json
    import os
    import subprocess
    import sys

    from tests.support import ROOT

    def run(cache):
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        if cache:
            env["NUMBA_CACHE_DIR"], env["NUMBA_CPU_NAME"] = str(cache), "generic"
        out = subprocess.run([sys.executable, "-m", "game", "simulate", "--ticks", "600", "--seed", "3", "--json"],
                             capture_output=True, text=True, cwd=ROOT, env=env, timeout=600)
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout)["state_hash"]

    assert run(tmp_path / "cold-numba-cache") == run(None)


def test_the_match_passes_the_sync_test_over_a_rally_and_ends_where_it_would_have():
    """`simulate --sync-test 8`: every tick of a rally with the user's kicks (passes planned,
    kicks matched, balls launched and met) rolled back 8 ticks and simulated again, each tick
    the same the second time; and the run ends in the state it reaches without the test."""
    tested = run_cli("simulate", "--ticks", 1500, "--seed", 3, "--sync-test", 8, "--json")
    assert tested.returncode == 0, tested.stderr
    plain = run_cli("simulate", "--ticks", 1500, "--seed", 3, "--json")
    a, b = json.loads(tested.stdout), json.loads(plain.stdout)
    assert a["state_hash"] == b["state_hash"] and a["passes"] == b["passes"] and len(a["passes"]) >= 5
    assert a["sync_test"] == {"depth": 8, "rollbacks": 1500 - 7, "resimulated": (1500 - 7) * 8}
    assert any(p["D_m"] is not None for p in a["passes"])             # a user's kick among them


def test_a_big_world_on_every_core_has_the_serial_state(monkeypatch):
    """The motion phase cut into chunks over the cores, and started beside the rally on the
    matches it does not plan, gives tick by tick the state one core gives: each player's
    work writes only that player's rows, and the rally touches only the matches it plans."""
    import dataclasses

    import engine.ecs.row_phase
    import game.match
    from engine.ecs.row_phase import Cores
    from game.config import load_engine

    started_beside = []
    start = engine.ecs.row_phase.RowPhase.start

    def counted(phase, touching, timings):
        start(phase, touching, timings)
        started_beside.append(phase._run is not None)

    monkeypatch.setattr(engine.ecs.row_phase.RowPhase, "start", counted)
    monkeypatch.setattr(engine.ecs.row_phase.Cores, "threads", property(lambda cores: 2))   # a helper on any machine

    def run(parallel_rows):
        cores = Cores(parallel_rows=parallel_rows, beside_rows=1, chunk_of_left=3, least_chunk_rows=2, handoff_seconds=0.0001)
        engine = dataclasses.replace(load_engine(), cores=cores)
        monkeypatch.setattr(game.match, "load_engine", lambda: engine)
        m = Match(seed=4, matches=3)
        hashes = []
        m.run(500, hashes)
        return hashes, m

    (on_cores, m), (serially, _) = run(1), run(10**6)
    assert on_cores == serially
    assert len(m.passes) > 3 and len(set(on_cores)) == 500   # passes were played, and the state moved every tick
    assert sum(started_beside) > 3 and not all(started_beside)   # beside the rally on the cores; serially, never


def test_a_big_world_on_every_core_passes_the_sync_test(monkeypatch):
    """Rolled back and simulated again, a tick split over the cores and started beside the
    rally gives the state it gave the first time (the phase forgets, each tick, which players
    went through beside: a rollback runs a tick's number again)."""
    import dataclasses

    import engine.ecs.row_phase
    import game.match
    from engine.ecs.row_phase import Cores
    from game.config import load_engine

    monkeypatch.setattr(engine.ecs.row_phase.Cores, "threads", property(lambda cores: 2))
    cores = Cores(parallel_rows=1, beside_rows=1, chunk_of_left=3, least_chunk_rows=2, handoff_seconds=0.0001)
    monkeypatch.setattr(game.match, "load_engine", lambda: dataclasses.replace(load_engine(), cores=cores))
    checked, plain = Match(seed=4, matches=3), Match(seed=4, matches=3)
    test = checked.sync_test(4)
    checked.run(400)
    plain.run(400)
    assert test.rollbacks == 400 - 3 and len(checked.passes) > 3
    assert checked.world.state_hash() == plain.world.state_hash()


def test_the_chunks_cover_every_row_once_biggest_first_and_only_a_big_world_is_cut(monkeypatch):
    import engine.ecs.row_phase
    from engine.ecs.row_phase import Cores

    monkeypatch.setattr(engine.ecs.row_phase.Cores, "threads", property(lambda cores: 2))   # any machine

    cores = Cores(parallel_rows=48, beside_rows=1, chunk_of_left=4, least_chunk_rows=5, handoff_seconds=0.0001)
    assert cores.chunks(47) == []
    for rows in (48, 49, 97, 1000, 6000):
        bounds = cores.chunks(rows)
        assert [r for lo, hi in bounds for r in range(lo, hi)] == list(range(rows))
        sizes = [hi - lo for lo, hi in bounds]
        assert sizes[0] == rows // 4 and sizes == sorted(sizes, reverse=True)
        assert min(sizes[:-1]) >= 5 and len(bounds) > 4
        assert cores.shares(rows) == 2   # the phase in its own place: one share a thread
    assert cores.shares(47) == 0
    from engine.ecs.jit import chunk  # the prange twins' shares
    for rows in (0, 1, 5, 48, 97):
        for shares in (1, 2, 3, 8, 100):
            assert [r for c in range(shares) for r in range(*chunk(c, shares, rows))] == list(range(rows))


def test_the_fingerprint_covers_what_the_motion_file_plays_not_only_its_database(tmp_path):
    """Two motion files that differ only in a foot-lock number build the same database but
    play differently: a snapshot or a peer made with one is refused by the other."""
    from game.config import load_motions
    from tests.support import motions_variant

    m = Match(seed=0)
    prints = []
    for pivot in ("40.0", "30.0", "40.0"):
        (tmp_path / pivot).mkdir(exist_ok=True)
        m.spec = load_motions(motions_variant(tmp_path / pivot, "max_pivot = 40.0", f"max_pivot = {pivot}"))
        prints.append(m.fingerprint()["motions"])
    assert prints[0] != prints[1] and prints[0] == prints[2]
