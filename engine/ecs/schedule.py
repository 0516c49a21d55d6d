"""Systems and the schedule that runs them.

A system is a plain function of a `SystemContext`, declared with the data it touches::

    @system(reads=(Velocity,), writes=(Position,))
    def integrate(ctx):
        q = ctx.query(Position, Velocity)
        _integrate_kernel(q.rows[Position], q.rows[Velocity],
                          ctx.column(Position, "value"), ctx.column(Velocity, "value"), ctx.dt)

The context refuses anything undeclared, and hands out read-only views of components a
system only reads. A tick runs the phases in the schedule's fixed order, each phase's
systems in the order they were added; after every phase the command buffer is applied
(the sync point). Event buffers swap at the start of each tick (see engine.events).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from engine.ecs.entity import describe, ids_alive
from engine.ecs.errors import SchemaError, StaleEntityError


@dataclass(frozen=True)
class System:
    name: str
    run: Callable
    reads: frozenset = frozenset()
    writes: frozenset = frozenset()
    emits: frozenset = frozenset()
    listens: frozenset = frozenset()
    inputs: frozenset = frozenset()
    commands: bool = False
    rng: bool = False

    def describe(self) -> str:
        def names(items):
            return ", ".join(sorted(getattr(i, "__name__", str(i)) for i in items)) or "-"

        extra = [w for w, on in (("commands", self.commands), ("rng", self.rng)) if on]
        return (f"{self.name}: reads {names(self.reads)}; writes {names(self.writes)}; "
                f"emits {names(self.emits)}; listens {names(self.listens)}"
                + (f"; inputs {names(self.inputs)}" if self.inputs else "")
                + (f"; uses {', '.join(extra)}" if extra else ""))


def system(*, reads=(), writes=(), emits=(), listens=(), inputs=(), commands=False, rng=False, name=None):
    """Declare a system: the components it reads or writes, the events it emits or listens
    to, the input channels it drains, and whether it records commands or draws random numbers."""

    def wrap(fn):
        return System(name or fn.__name__, fn, frozenset(reads), frozenset(writes), frozenset(emits),
                      frozenset(listens), frozenset(inputs), commands, rng)

    return wrap


class SystemContext:
    """What one system may see of the world during a tick."""

    __slots__ = ("world", "system", "_inputs", "_components", "_columns")

    def __init__(self, world, system: System):
        self.world = world
        self.system = system
        self._inputs: dict = {}
        self._components = system.reads | system.writes
        self._columns: dict = {}  # (component, field) -> (store, its version, the column): valid until a structural change

    @property
    def dt(self) -> float:
        return self.world.dt

    @property
    def tick(self) -> int:
        return self.world.tick

    @property
    def rng(self) -> np.random.Generator:
        if not self.system.rng:
            raise SchemaError(f"system {self.system.name} draws random numbers but does not declare rng=True")
        return self.world.rng

    @property
    def commands(self):
        if not self.system.commands:
            raise SchemaError(f"system {self.system.name} records commands but does not declare commands=True")
        return self.world.commands

    def resource(self, key):
        try:
            return self.world.resources[key]
        except KeyError:
            raise SchemaError(f"system {self.system.name} needs resource {key!r}, which the game did not set") from None

    def query(self, *components, without=()):
        for c in components + tuple(without):
            self._check(c)
        return self.world.query(*components, without=without)

    def column(self, component, field: str) -> np.ndarray:
        cached = self._columns.get((component, field))
        if cached is not None and cached[1] == cached[0].version:
            return cached[2]
        self._check(component)
        store = self.world.store(component)
        col = store.column(field)
        if component not in self.system.writes:
            col = col.view()
            col.flags.writeable = False
        self._columns[(component, field)] = (store, store.version, col)
        return col

    def rows_of(self, component, ids: np.ndarray) -> np.ndarray:
        """Rows of `component` for entity ids held in some field (a pass's ball, say).

        A stale id, or an entity without the component, raises StaleEntityError naming it.
        """
        self._check(component)
        world = self.world
        ids = np.asarray(ids, np.int64)
        alive = ids_alive(ids, world.entities.generations, world.entities.alive)
        store = world.store(component)
        slots = ids & 0xFFFFFFFF
        rows = np.full(ids.shape[0], -1, np.int32)
        inside = alive & (slots < store.row_of.shape[0])
        rows[inside] = store.row_of[slots[inside]]
        bad = np.flatnonzero(rows < 0)
        if bad.shape[0]:
            e = int(ids[bad[0]])
            what = describe(e, world.entities) if not alive[bad[0]] else f"entity {e & 0xFFFFFFFF} has no {component.__name__}"
            raise StaleEntityError(f"system {self.system.name}: {what}")
        return rows

    def row_view(self, component, entity: int):
        """One entity's row of a written component as attributes (see engine.storage.RowView)."""
        row = int(self.rows_of(component, np.array([entity], np.int64))[0])
        return self.store(component).row_view(row)

    def store(self, component):
        """The whole store, for systems that write entity ids or rows (writes only)."""
        if component not in self.system.writes:
            raise SchemaError(f"system {self.system.name} needs write access to {component.__name__}")
        return self.world.store(component)

    def events(self, event):
        if event not in self.system.emits and event not in self.system.listens:
            raise SchemaError(f"system {self.system.name} uses event {event.__name__} without declaring it")
        return self.world.events(event)

    def inputs(self, channel: str) -> np.ndarray:
        """This tick's records on an input channel, stacked (rows in arrival order)."""
        if channel not in self.system.inputs:
            raise SchemaError(f"system {self.system.name} reads input {channel!r} without declaring it")
        batch = self._inputs.get(channel)
        if batch is None:
            raise SchemaError(f"system {self.system.name} reads input {channel!r}, but no input queue declares it")
        return batch

    def _check(self, component):
        if component not in self._components:
            raise SchemaError(
                f"system {self.system.name} touches {component.__name__} without declaring it"
            )


class Schedule:
    """Named phases in one fixed order; systems in the order they were added to a phase."""

    def __init__(self, phases: tuple[str, ...]):
        if len(set(phases)) != len(phases):
            raise SchemaError(f"phase names repeat: {phases}")
        self.phases = tuple(phases)
        self._systems: dict[str, list[System]] = {p: [] for p in self.phases}

    def add(self, phase: str, *systems: System) -> Schedule:
        if phase not in self._systems:
            raise SchemaError(f"no phase {phase!r}; the phases are {', '.join(self.phases)}")
        for s in systems:
            if any(other.name == s.name for listed in self._systems.values() for other in listed):
                raise SchemaError(f"system {s.name} is scheduled twice")
            self._systems[phase].append(s)
        return self

    def systems(self) -> list[tuple[str, System]]:
        return [(p, s) for p in self.phases for s in self._systems[p]]

    def describe(self) -> str:
        lines = []
        for phase in self.phases:
            lines.append(f"[{phase}]")
            lines.extend("  " + s.describe() for s in self._systems[phase])
        return "\n".join(lines)

    def bind(self, world) -> BoundSchedule:
        return BoundSchedule(self, world)


class BoundSchedule:
    """A schedule bound to one world: the contexts are built once, not every tick."""

    def __init__(self, schedule: Schedule, world):
        self.schedule = schedule
        self.world = world
        self._phases = [
            (phase, [SystemContext(world, s) for s in schedule._systems[phase]])
            for phase in schedule.phases
        ]

    def run_tick(self, inputs: dict[str, np.ndarray] | None = None, timings: dict | None = None) -> None:
        """One fixed step: swap event buffers, run every phase, sync after each, advance.

        `timings`, for profiling only, accumulates seconds per system name (and "sync");
        what it measures never reaches the simulation.
        """
        world = self.world
        for channel in world._channels.values():
            channel.swap()
        batch = inputs or {}
        commands = world.commands
        for _, contexts in self._phases:
            for ctx in contexts:
                ctx._inputs = batch
                if timings is None:
                    ctx.system.run(ctx)
                else:
                    t0 = time.perf_counter()
                    ctx.system.run(ctx)
                    timings[ctx.system.name] = timings.get(ctx.system.name, 0.0) + time.perf_counter() - t0
            if len(commands):
                t0 = time.perf_counter()
                commands.apply()
                if timings is not None:
                    timings["sync"] = timings.get("sync", 0.0) + time.perf_counter() - t0
        world.tick += 1
