import numpy as np
import pytest

from components.body import Position
from engine.ecs import NULL, StaleEntityError, World, id_generation, id_index, ids_alive
from tests.support.declarations import Slot


def test_despawned_slot_is_reused_with_a_new_generation():
    world = World()
    first = world.spawn({Slot: {"value": 1}})
    world.despawn(first)
    # FIFO reuse: with one free slot the next spawn takes it, at the next generation.
    second = world.spawn({Slot: {"value": 2}})
    assert id_index(second) == id_index(first)
    assert id_generation(second) == id_generation(first) + 1
    assert second != first


def test_stale_id_fails_loudly_and_never_aliases_the_new_occupant():
    world = World()
    receiver = world.spawn({Slot: {"value": 7}})
    world.despawn(receiver)
    newcomer = world.spawn({Slot: {"value": 99}})
    assert world.get(newcomer, Slot.value) == 99
    with pytest.raises(StaleEntityError, match="stale"):
        world.get(receiver, Slot.value)
    with pytest.raises(StaleEntityError):
        world.insert(receiver, Position, value=(0, 0, 0))
    with pytest.raises(StaleEntityError):
        world.despawn(receiver)
    assert not world.has(newcomer, Position)


def test_freed_slots_are_reused_oldest_first():
    world = World()
    ids = [world.spawn() for _ in range(4)]
    for e in (ids[2], ids[0], ids[3]):
        world.despawn(e)
    reused = [id_index(world.spawn()) for _ in range(3)]
    assert reused == [id_index(ids[2]), id_index(ids[0]), id_index(ids[3])]
    assert id_index(world.spawn()) == 4  # then fresh slots


def test_ids_alive_kernel_flags_stale_null_and_unknown_ids():
    world = World()
    alive = world.spawn()
    dead = world.spawn()
    world.despawn(dead)
    never = int(alive) + 1000
    ids = np.array([alive, dead, NULL, never], np.int64)
    flags = ids_alive(ids, world.entities.generations, world.entities.alive)
    assert flags.tolist() == [True, False, False, False]


def test_reuse_order_survives_allocator_growth():
    world = World()
    ids = [world.spawn() for _ in range(200)]  # grows past the initial 64 slots twice
    assert world.entities.generations.shape[0] >= 200
    for e in (ids[150], ids[3], ids[70]):
        world.despawn(e)
    assert [id_index(world.spawn()) for _ in range(4)] == [150, 3, 70, 200]


def test_batch_spawn_reuses_free_slots_first_then_fresh_ones():
    world = World()
    ids = world.spawn_batch(100, {Slot: {"value": np.arange(100)}})
    for e in (ids[7], ids[2]):
        world.despawn(e)
    batch = world.spawn_batch(3, {Slot: {"value": np.array([-1, -2, -3])}})
    assert [id_index(e) for e in batch] == [7, 2, 100]
    assert [id_generation(e) for e in batch] == [1, 1, 0]
    assert [int(world.get(e, Slot.value)) for e in batch] == [-1, -2, -3]
    assert world.store(Slot).count == 101
