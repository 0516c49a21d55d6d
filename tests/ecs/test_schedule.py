import numpy as np
import pytest

from components.body import Position, Velocity
from engine.ecs import Plugin, Schedule, SchemaError, World, system
from tests.support.declarations import Marker, Slot


def test_phases_run_in_order_with_a_sync_point_after_each():
    log = []

    @system(writes=(Slot,), commands=True)
    def spawner(ctx):
        log.append(("spawner", ctx.tick, len(ctx.query(Slot))))
        ctx.commands.spawn({Slot: {"value": ctx.tick}})

    @system(reads=(Slot,))
    def same_phase_counter(ctx):
        log.append(("same", ctx.tick, len(ctx.query(Slot))))

    @system(reads=(Slot,))
    def next_phase_counter(ctx):
        log.append(("next", ctx.tick, len(ctx.query(Slot))))

    world = World()
    schedule = Schedule(("first", "second"))
    schedule.add("second", next_phase_counter)
    schedule.add("first", spawner, same_phase_counter)
    bound = schedule.bind(world)
    bound.run_tick()
    bound.run_tick()
    assert log == [("spawner", 0, 0), ("same", 0, 0), ("next", 0, 1),
                   ("spawner", 1, 1), ("same", 1, 1), ("next", 1, 2)]
    assert world.tick == 2


def test_undeclared_access_is_refused():
    @system(reads=(Position,))
    def sneaky(ctx):
        ctx.query(Position, Velocity)

    @system(reads=(Position,))
    def spawns(ctx):
        ctx.commands.spawn()

    @system()
    def draws(ctx):
        ctx.rng.random()

    for s, pattern in ((sneaky, "Velocity without declaring"), (spawns, "commands=True"), (draws, "rng=True")):
        world = World()
        with pytest.raises(SchemaError, match=pattern):
            Schedule(("p",)).add("p", s).bind(world).run_tick()


def test_read_only_components_are_handed_out_read_only():
    @system(reads=(Position,))
    def writes_anyway(ctx):
        ctx.column(Position.value)[:] = 5.0

    world = World()
    world.spawn({Position: {"value": (1, 2, 3)}})
    with pytest.raises(ValueError, match="read-only"):
        Schedule(("p",)).add("p", writes_anyway).bind(world).run_tick()
    assert world.column(Position.value)[0].tolist() == [1, 2, 3]


def test_schedule_rejects_unknown_phase_and_duplicates():
    @system()
    def s(ctx):
        pass

    schedule = Schedule(("a",)).add("a", s)
    with pytest.raises(SchemaError, match="no phase 'b'"):
        schedule.add("b", s)
    with pytest.raises(SchemaError, match="twice"):
        schedule.add("a", s)
    assert "[a]\n  s: reads -" in schedule.describe()


def test_integrate_system_moves_only_entities_with_velocity():
    from systems.integrate import integrate

    world = World(dt=0.5)
    moving = world.spawn({Position: {"value": (0, 0, 0)}, Velocity: {"value": (2, 0, -4)}})
    still = world.spawn({Position: {"value": (9, 9, 9)}, Marker: {}})
    Schedule(("motion",)).add("motion", integrate).bind(world).run_tick()
    assert world.get(moving, Position.value).tolist() == [1.0, 0.0, -2.0]
    assert world.get(still, Position.value).tolist() == [9, 9, 9]


def test_integrate_is_right_whether_or_not_rows_are_aligned():
    from systems.integrate import integrate

    world = World(dt=0.25)
    rng = np.random.default_rng(3)
    ids = world.spawn_batch(50, {Position: {"value": rng.normal(size=(50, 3))},
                                 Velocity: {"value": rng.normal(size=(50, 3))}})
    bound = Schedule(("motion",)).add("motion", integrate).bind(world)
    assert world.query(Position, Velocity).aligned
    # Shuffle the Velocity store's row order against Position's: the query is no longer aligned.
    for e in ids[::3]:
        v = world.get(e, Velocity.value).copy()
        world.remove(e, Velocity)
        world.insert(e, Velocity, value=v)
    assert not world.query(Position, Velocity).aligned
    expected = {e: world.get(e, Position.value) + 0.25 * world.get(e, Velocity.value) for e in ids.tolist()}
    bound.run_tick()
    for e in ids.tolist():
        assert np.allclose(world.get(e, Position.value), expected[e], rtol=0, atol=1e-15)


class Gravity:
    """A resource type for these tests."""

    def __init__(self, g: float):
        self.g = g


def test_resources_are_keyed_by_type_declared_and_checked_at_bind():
    seen = []

    @system(resources=(Gravity,))
    def falls(ctx):
        seen.append(ctx.resource(Gravity).g)

    @system()
    def sneaks(ctx):
        ctx.resource(Gravity)

    world = World()
    with pytest.raises(SchemaError, match="falls needs resource Gravity, which no plugin provides"):
        Schedule(("p",)).add("p", falls).bind(world)
    world.insert_resource(Gravity(9.8))
    with pytest.raises(SchemaError, match="already has a Gravity resource"):
        world.insert_resource(Gravity(1.6))
    Schedule(("p",)).add("p", falls).bind(world).run_tick()
    assert seen == [9.8]
    with pytest.raises(SchemaError, match="sneaks uses resource Gravity without declaring it"):
        Schedule(("p",)).add("p", sneaks).bind(world).run_tick()
    assert "falls: reads -; writes -; emits -; listens -; resources Gravity" in \
        Schedule(("p",)).add("p", falls).describe()


def test_single_gives_the_one_entity_none_or_refuses_two():
    found = []

    @system(reads=(Slot,))
    def one(ctx):
        found.append(ctx.single(Slot))

    world = World()
    bound = Schedule(("p",)).add("p", one).bind(world)
    bound.run_tick()
    e = world.spawn({Slot: {"value": 1}})
    bound.run_tick()
    assert found == [None, e]
    world.spawn({Slot: {"value": 2}})
    with pytest.raises(SchemaError, match="one expects one entity with Slot, found 2"):
        bound.run_tick()


def test_plugins_provide_resources_and_every_system_is_scheduled_once():
    @system(resources=(Gravity,))
    def falls(ctx):
        pass

    @system()
    def other(ctx):
        pass

    world = World()
    plugin = Plugin("physics", systems=(falls,), resources=(Gravity(9.8),))
    world.add_plugin(plugin)
    schedule = Schedule(("p",)).add("p", falls)
    schedule.check_plugins([plugin])
    schedule.bind(world)
    with pytest.raises(SchemaError, match="other is scheduled but no plugin brings it"):
        Schedule(("p",)).add("p", falls, other).check_plugins([plugin])
    with pytest.raises(SchemaError, match="falls is brought by a plugin but not scheduled"):
        Schedule(("p",)).add("p", other).check_plugins([plugin, Plugin("o", systems=(other,))])


def test_a_field_handle_names_its_component():
    assert Position.value.owner is Position and repr(Position.value) == "Position.value(float64, (3,))"

    @system(reads=(Position,))
    def wrong(ctx):
        ctx.column(Velocity.value)

    world = World()
    world.spawn({Position: {"value": (0, 0, 0)}, Velocity: {"value": (0, 0, 0)}})
    with pytest.raises(SchemaError, match="wrong touches Velocity without declaring it"):
        Schedule(("p",)).add("p", wrong).bind(world).run_tick()


def test_a_context_hands_out_the_structure_as_it_is_after_changes_and_restores():
    """A context keeps the queries and columns it handed out while no store changes
    structure: spawns between ticks, a despawn, and a restore of an older state are all
    seen on the next tick, with the values the rows hold then."""
    seen = []

    @system(reads=(Slot,))
    def looks(ctx):
        q = ctx.query(Slot)
        seen.append(sorted(ctx.column(Slot.value)[q.rows[Slot]].tolist()))

    world = World()
    bound = Schedule(("p",)).add("p", looks).bind(world)
    first = world.spawn({Slot: {"value": 1}})
    bound.run_tick()
    saved = world.save_state()
    second = world.spawn({Slot: {"value": 2}})
    bound.run_tick()
    world.despawn(first)
    bound.run_tick()
    world.load_state(saved)
    bound.run_tick()
    world.column(Slot.value)[0] = 7   # a value written in place is seen too
    bound.run_tick()
    assert seen == [[1], [1, 2], [2], [1], [7]]
    assert not world.entities.is_alive(second)


def test_where_gives_the_positions_of_a_value_in_a_query():
    got = []

    @system(reads=(Slot,))
    def finds(ctx):
        q = ctx.query(Slot)
        got.append((ctx.where(q, Slot.value, 3).tolist(), ctx.where(q, Slot.value, 9).tolist(),
                    ctx.find(Slot.value, 3) == int(q.entities[ctx.where(q, Slot.value, 3)[0]])))

    world = World()
    for v in (3, 5, 3, 4):
        world.spawn({Slot: {"value": v}})
    Schedule(("p",)).add("p", finds).bind(world).run_tick()
    assert got == [([0, 2], [], True)]
