"""A per-row phase: chunks over the cores, started beside a system of an earlier phase on the
entities it leaves alone (engine.ecs.row_phase)."""

import threading

import numpy as np
import pytest

import engine.ecs.row_phase
from engine.ecs import Schedule, SchemaError, World, system
from engine.ecs.row_phase import Cores
from tests.support.declarations import Marker, Slot

ON_CORES = Cores(parallel_rows=1, beside_rows=1, chunk_of_left=3, least_chunk_rows=1, handoff_seconds=0.0001)


@pytest.fixture
def two_threads(monkeypatch):
    """A helper thread on any machine (the state may not depend on it)."""
    monkeypatch.setattr(engine.ecs.row_phase.Cores, "threads", property(lambda cores: 2))


def scene(cores: Cores | None, beside_seen: threading.Event):
    """Twelve entities; a planner that names the even ones, lets the phase start beside it,
    then changes them and spawns one more; a phase of two per-row systems whose order shows
    in the result (2v + 1, then + 3)."""
    world = World()
    if cores is not None:
        world.insert_resource(cores)
    ids = [world.spawn({Slot: {"value": v}}) for v in range(12)]
    evens = np.array(ids[::2], np.int64)

    @system(writes=(Slot,), commands=True, beside="work")
    def planner(ctx):
        ctx.start_beside(evens)
        if cores is not None:   # the odd ones move on another thread meanwhile
            assert beside_seen.wait(timeout=30)
        value = ctx.column(Slot.value)
        value[ctx.rows_of(Slot, evens)] += 1000
        ctx.commands.spawn({Slot: {"value": 50}})

    @system(writes=(Slot,), per_row=(Slot,))
    def double(ctx, rows):
        value = ctx.column(Slot.value)
        value[rows[0]] = 2 * value[rows[0]] + 1
        if threading.current_thread() is not threading.main_thread():
            beside_seen.set()

    @system(writes=(Slot,), per_row=(Slot,))
    def plus_three(ctx, rows):
        ctx.column(Slot.value)[rows[0]] += 3

    bound = Schedule(("plan", "work")).add("plan", planner).add("work", double, plus_three).bind(world)
    return world, ids, bound


def test_the_phase_runs_beside_the_system_and_each_entity_sees_the_systems_in_order(two_threads):
    seen = threading.Event()
    world, ids, bound = scene(ON_CORES, seen)
    bound.run_tick()
    assert seen.is_set()   # the odd entities went through while the planner waited
    got = [int(world.get(e, Slot.value)) for e in ids]
    assert got == [2 * (v + 1000) + 4 if v % 2 == 0 else 2 * v + 4 for v in range(12)]
    q = world.query(Slot)
    assert len(q) == 13 and int(world.get(int(q.entities[-1]), Slot.value)) == 2 * 50 + 4   # spawned at the sync, then through the phase

    serial_world, _, serial = scene(None, threading.Event())
    serial.run_tick()
    serial.run_tick()
    bound.run_tick()
    assert serial_world.state_hash() == world.state_hash()   # one core gives the same state


def test_an_error_on_a_helper_is_raised_on_the_main_thread(two_threads):
    world = World()
    world.insert_resource(ON_CORES)
    for v in range(40):
        world.spawn({Slot: {"value": v}})
    helper_took_one = threading.Event()

    @system(reads=(Slot,), beside="work")
    def planner(ctx):
        ctx.start_beside(np.zeros(0, np.int64))
        assert helper_took_one.wait(timeout=30)

    @system(reads=(Slot,), per_row=(Slot,))
    def fails_on_a_helper(ctx, rows):
        if threading.current_thread() is not threading.main_thread():
            helper_took_one.set()
            raise ValueError("a chunk failed")

    bound = Schedule(("plan", "work")).add("plan", planner).add("work", fails_on_a_helper).bind(world)
    with pytest.raises(ValueError, match="a chunk failed"):
        bound.run_tick()


def test_per_row_declarations_are_checked():
    with pytest.raises(SchemaError, match="may not record commands"):
        system(writes=(Slot,), per_row=(Slot,), commands=True)(lambda ctx, rows: None)
    with pytest.raises(SchemaError, match="without declaring them"):
        system(writes=(Slot,), per_row=(Slot, Marker))(lambda ctx, rows: None)
    row = system(writes=(Slot,), per_row=(Slot,), name="row")(lambda ctx, rows: None)
    plain = system(reads=(Slot,), name="plain")(lambda ctx: None)
    with pytest.raises(SchemaError, match="mixes per-row systems"):
        Schedule(("p",)).add("p", row, plain)
    ahead = system(reads=(Slot,), beside="first", name="ahead")(lambda ctx: None)
    with pytest.raises(SchemaError, match="not a later per-row phase"):
        Schedule(("first", "second")).add("first", row).add("second", ahead).bind(World())
    undeclared = system(reads=(Slot,), name="undeclared")(lambda ctx: ctx.start_beside(np.zeros(0, np.int64)))
    with pytest.raises(SchemaError, match="without declaring beside"):
        Schedule(("p", "q")).add("p", undeclared).add("q", row).bind(World()).run_tick()
