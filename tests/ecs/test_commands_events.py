import numpy as np
import pytest

from engine.ecs import Schedule, SchemaError, StaleEntityError, World, system
from tests.support.declarations import Marker, Ping, Slot, Tagged


def test_commands_are_deferred_until_apply_and_run_in_order():
    world = World()
    e = world.commands.spawn({Slot: {"value": 5}})
    assert world.entities.is_alive(e)  # the id is reserved at once ...
    assert world.store(Slot).count == 0  # ... the component arrives at the sync point
    world.commands.insert(e, Marker)
    world.commands.remove(e, Marker)
    world.commands.insert(e, Slot, value=6)  # overwrite after the spawn, in order
    assert world.commands.apply() == 4
    assert world.get(e, Slot.value) == 6
    assert not world.has(e, Marker)


def test_despawn_of_a_stale_id_is_refused_when_recorded():
    world = World()
    e = world.spawn({Slot: {"value": 1}})
    world.despawn(e)
    with pytest.raises(StaleEntityError):
        world.commands.despawn(e)


def test_double_despawn_in_one_buffer_fails_at_the_sync_point():
    world = World()
    e = world.spawn({Slot: {"value": 1}})
    world.commands.despawn(e)
    world.commands.despawn(e)
    with pytest.raises(StaleEntityError):
        world.commands.apply()


def test_spawn_batch_through_commands():
    world = World()
    ids = world.commands.spawn_batch(3, {Slot: {"value": np.array([4, 5, 6])}})
    world.commands.apply()
    assert [int(world.get(e, Slot.value)) for e in ids] == [4, 5, 6]


def test_event_lifetime_is_the_emitting_tick_and_the_next():
    seen = []

    @system(emits=(Ping,))
    def emitter(ctx):
        if ctx.tick == 1:
            ctx.events(Ping).emit(source=42)

    @system(listens=(Ping,))
    def late_reader(ctx):  # later in the order than the emitter
        seen.append(("late", ctx.tick, ctx.read(Ping)["source"].tolist()))

    @system(listens=(Ping,))
    def early_reader(ctx):  # earlier than the emitter
        seen.append(("early", ctx.tick, ctx.read(Ping)["source"].tolist()))

    world = World()
    bound = Schedule(("a", "b", "c")).add("a", early_reader).add("b", emitter).add("c", late_reader).bind(world)
    for _ in range(4):
        bound.run_tick()
    # each reader sees the event exactly once, wherever it runs: the schedule resolves the buffer
    assert [s for s in seen if s[2]] == [("late", 1, [42]), ("early", 2, [42])]
    assert world.events(Ping).previous()["source"].shape == (0,)  # gone by tick 3


def test_a_reader_between_two_emitters_of_one_event_is_refused():
    @system(emits=(Ping,))
    def first(ctx):
        pass

    @system(emits=(Ping,))
    def second(ctx):
        pass

    @system(listens=(Ping,))
    def between(ctx):
        ctx.read(Ping)

    with pytest.raises(SchemaError, match="between listens to Ping, emitted both before and after it"):
        Schedule(("a",)).add("a", first, between, second).bind(World())


def test_events_are_read_and_emitted_only_as_declared():
    @system(emits=(Ping,))
    def reads_what_it_emits(ctx):
        ctx.read(Ping)

    @system(listens=(Ping,))
    def emits_what_it_reads(ctx):
        ctx.events(Ping).emit(source=1)

    for s, pattern in ((reads_what_it_emits, "reads Ping without declaring it"),
                       (emits_what_it_reads, "emits Ping without declaring it")):
        with pytest.raises(SchemaError, match=pattern):
            Schedule(("a",)).add("a", s).bind(World()).run_tick()


def test_kernel_style_bulk_emit_and_field_less_events():
    world = World()
    cols, count = world.events(Ping).reserve(100)
    cols["source"][:100] = np.arange(100)
    count[0] = 100
    assert world.events(Ping).current()["source"].sum() == 4950
    world.events(Tagged).emit()
    world.events(Tagged).emit()
    assert len(world.events(Tagged)) == 2
