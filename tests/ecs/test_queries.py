import numpy as np
import pytest

from components.body import Position, Velocity
from engine.ecs import SchemaError, World
from tests.support.declarations import Marker, Slot


def test_query_intersects_components_and_excludes():
    world = World()
    both = world.spawn({Position: {"value": (1, 0, 0)}, Velocity: {"value": (0, 1, 0)}})
    only_pos = world.spawn({Position: {"value": (2, 0, 0)}})
    marked = world.spawn({Position: {"value": (3, 0, 0)}, Velocity: {"value": (0, 3, 0)}, Marker: {}})
    q = world.query(Position, Velocity)
    assert sorted(q.entities.tolist()) == sorted([both, marked])
    pos = world.column(Position.value)
    vel = world.column(Velocity.value)
    for e, rp, rv in zip(q.entities.tolist(), q.rows[Position], q.rows[Velocity]):
        assert pos[rp, 0] == {both: 1, marked: 3}[e]
        assert vel[rv, 1] == {both: 1, marked: 3}[e]
    q2 = world.query(Position, Velocity, without=(Marker,))
    assert q2.entities.tolist() == [both]
    assert world.query(Position, without=(Velocity,)).entities.tolist() == [only_pos]


def test_query_cache_is_invalidated_by_structural_change():
    world = World()
    a = world.spawn({Slot: {"value": 1}})
    first = world.query(Slot)
    assert world.query(Slot) is first  # cached
    b = world.spawn({Slot: {"value": 2}})
    second = world.query(Slot)
    assert second is not first and sorted(second.entities.tolist()) == sorted([a, b])
    world.remove(a, Slot)
    assert world.query(Slot).entities.tolist() == [b]


def test_unknown_field_and_non_component_are_errors():
    world = World()
    with pytest.raises(SchemaError, match="no field 'speed'"):
        world.spawn({Slot: {"speed": 3}})
    with pytest.raises(SchemaError, match="not a Component"):
        world.store(int)
    with pytest.raises(SchemaError, match="no field"):
        world.spawn_batch(2, {Slot: {"nope": np.zeros(2)}})
