import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.ecs import Component, Field, SchemaError, World, id_index
from engine.ecs.storage import RowCopy
from tests.support.declarations import Pair, Slot


def test_swap_remove_keeps_rows_dense():
    world = World()
    ids = [world.spawn({Slot: {"value": v}}) for v in range(5)]
    world.despawn(ids[1])
    store = world.store(Slot)
    assert store.count == 4
    assert sorted(store.column("value").tolist()) == [0, 2, 3, 4]
    assert store.column("value")[1] == 4  # the last row moved into the hole
    assert world.get(ids[4], Slot.value) == 4


def test_growth_preserves_values_and_multi_dimensional_fields():
    world = World()
    ids = [world.spawn({Pair: {"a": (v, -v), "flag": v % 2 == 0}}) for v in range(100)]
    assert world.store(Pair).capacity >= 100
    for v, e in enumerate(ids):
        assert world.get(e, Pair.a).tolist() == [v, -v]
        assert bool(world.get(e, Pair.flag)) == (v % 2 == 0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["spawn", "despawn", "add", "remove"]), st.integers(0, 40)),
                max_size=120))
def test_store_matches_a_dictionary_model(ops):
    world = World()
    model: dict[int, int | None] = {}  # entity -> Slot value, None when it lacks Slot
    counter = 0
    for op, k in ops:
        live = sorted(model)
        if op == "spawn":
            counter += 1
            model[world.spawn({Slot: {"value": counter}})] = counter
        elif not live:
            continue
        elif op == "despawn":
            e = live[k % len(live)]
            world.despawn(e)
            del model[e]
        elif op == "add":
            e = live[k % len(live)]
            counter += 1
            world.insert(e, Slot, value=counter)
            model[e] = counter
        else:
            e = live[k % len(live)]
            world.remove(e, Slot)
            model[e] = None
    store = world.store(Slot)
    expected = {e: v for e, v in model.items() if v is not None}
    assert store.count == len(expected)
    got = dict(zip(store.entities[: store.count].tolist(), store.column("value").tolist()))
    assert got == expected
    q = world.query(Slot)
    assert sorted(q.entities.tolist()) == sorted(expected)
    assert np.array_equal(store.column("value")[q.rows[Slot]], np.array([expected[e] for e in q.entities.tolist()], np.int64).reshape(-1))


def test_a_restored_store_answers_queries_as_it_did_when_saved():
    """A rollback restores the arena in place and keeps the saved version, so a query cached
    then is valid again; one whose structure or arena changed since is made anew."""
    world = World()
    ids = [world.spawn({Slot: {"value": v}}) for v in range(3)]
    saved = world.save_state()
    before = world.query(Slot)
    world.despawn(ids[0])
    for v in range(40):                      # past the capacity: a new arena
        world.spawn({Slot: {"value": 100 + v}, Pair: {"a": (v, v), "flag": True}})
    assert len(world.query(Slot)) == 42
    world.load_state(saved)
    after = world.query(Slot)
    assert after.entities.tolist() == before.entities.tolist() == ids
    assert world.store(Slot).column("value").tolist() == [0, 1, 2] and len(world.query(Pair)) == 0
    world.spawn({Slot: {"value": 7}})        # and it goes on from there
    assert sorted(world.store(Slot).column("value").tolist()) == [0, 1, 2, 7]
    world.load_state(saved)                  # the same state twice: it is not used up
    assert world.store(Slot).column("value").tolist() == [0, 1, 2]
    cached, saved = world.query(Slot), world.save_state()
    world.spawn({Slot: {"value": 8}})        # a structural change in the same arena, not queried ...
    world.load_state(saved)
    assert world.query(Slot) is cached       # ... so the query cached at the save is the answer again


def test_a_row_copy_reads_plain_values_and_stores_them_back():
    world = World()
    e = world.spawn({Pair: {"a": (1.0, 2.0), "flag": False}})
    store = world.store(Pair)
    copy = RowCopy(store, store.row(id_index(e)))
    copy.flag = True                       # a scalar: stored back only by write_back
    copy.a[0] = 5.0                        # an array field is a view: written at once
    assert world.get(e, Pair.a).tolist() == [5.0, 2.0] and not bool(world.get(e, Pair.flag))
    copy.a = np.array([7.0, 8.0])          # a new array for an array field: stored back too
    copy.write_back()
    assert world.get(e, Pair.a).tolist() == [7.0, 8.0] and bool(world.get(e, Pair.flag))
    with pytest.raises(SchemaError, match="Pair has no field 'b'"):
        copy.b = 1


class Heard(Component):
    last = Field(np.int64, default=-1)   # nothing heard yet
    count = Field(np.int64)


def test_a_new_row_starts_at_its_fields_defaults_else_zero():
    world = World()
    one = world.spawn({Heard: {}})
    two = world.spawn({Heard: {"last": 7}})
    many = world.spawn_batch(3, {Heard: {"count": np.array([1, 2, 3])}})
    assert world.get(one, Heard.last) == -1 and world.get(one, Heard.count) == 0
    assert world.get(two, Heard.last) == 7
    assert [int(world.get(e, Heard.last)) for e in many] == [-1, -1, -1]
    world.despawn(one)
    again = world.spawn({Heard: {"count": 5}})   # a reused row is fresh too
    assert world.get(again, Heard.last) == -1
