"""The sync test: a world rolled back and simulated again gives the same states; a system
that reads something outside the world fails it at the tick it first differs; in-memory
states go back exactly, generator, entities and events included."""

import itertools

import numpy as np
import pytest

from engine.ecs import Schedule, World, system
from engine.ecs.rollback import DesyncError, SyncTest
from tests.support.declarations import Ping, Slot

OUTSIDE = itertools.count()   # a test-only source the world knows nothing of


@system(writes=(Slot,), emits=(Ping,), commands=True, rng=True)
def grows(ctx):
    """Deterministic: spawns now and then, draws from the world's generator, emits an event."""
    values = ctx.column(Slot.value)
    values += ctx.rng.integers(0, 10, values.shape[0])
    if ctx.tick % 3 == 0:
        ctx.commands.spawn({Slot: {"value": ctx.tick}})
        ctx.events(Ping).emit(source=ctx.tick)


@system(writes=(Slot,))
def reads_a_global(ctx):
    """Non-deterministic on purpose: adds a counter kept outside the world."""
    if ctx.tick >= 5:
        ctx.column(Slot.value)[:1] += next(OUTSIDE)


def bound(*systems):
    world = World(seed=3)
    world.spawn({Slot: {"value": 1}})
    schedule = Schedule(("a",))
    schedule.add("a", *systems)
    return world, schedule.bind(world)


def test_a_deterministic_world_passes_and_ends_where_it_would_have_without_the_test():
    plain, plain_bound = bound(grows)
    for _ in range(30):
        plain_bound.run_tick()
    world, run = bound(grows)
    test = SyncTest(world, run.run_tick, 4)
    for _ in range(30):
        test.advance()
    assert world.tick == 30 and world.state_hash() == plain.state_hash()
    assert test.rollbacks == 27 and test.resimulated == 27 * 4


def test_a_system_reading_outside_the_world_fails_it_naming_the_first_tick_that_differs():
    world, run = bound(grows, reads_a_global)
    test = SyncTest(world, run.run_tick, 4)
    with pytest.raises(DesyncError, match=r"^tick 6: simulated again after a rollback of 4 ticks"):
        for _ in range(30):
            test.advance()


def test_a_saved_state_comes_back_exactly():
    world, run = bound(grows)
    for _ in range(7):
        run.run_tick()
    saved, at = world.save_state(), world.state_hash()
    draws = world.rng.integers(0, 1 << 30, 4)
    for _ in range(5):
        run.run_tick()
    world.load_state(saved)
    assert world.tick == 7 and world.state_hash() == at
    assert np.array_equal(world.rng.integers(0, 1 << 30, 4), draws)
    world.load_state(saved)
    run.run_tick()                                      # and it goes on from there the same way each time
    again = world.state_hash()
    world.load_state(saved)
    run.run_tick()
    assert world.state_hash() == again
