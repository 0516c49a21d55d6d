"""Systems, plugins and the schedule that runs them.

A system is a plain function of a `SystemContext`, declared with the data it touches::

    @system(reads=(Velocity,), writes=(Position,))
    def integrate(ctx):
        q = ctx.query(Position, Velocity)
        integrate_kernel(q.rows[Position], q.rows[Velocity], ctx.column(Position.value),
                         ctx.column(Velocity.value), ctx.dt, q.aligned)

The context refuses anything undeclared, and hands out read-only views of components a
system only reads. Resources (constants built from data files) are keyed by their type
and declared too; binding the schedule to a world fails at start-up when one is missing.
A plugin groups a feature: the resources it provides and the systems it brings.

A tick runs the phases in the schedule's fixed order, each phase's systems in the order
they were added; after every phase the command buffer is applied (the sync point).
Event buffers swap at the start of each tick (see engine.ecs.events); `ctx.read(E)` gives
a listener the events it has not seen yet, wherever it sits relative to the emitters:
the schedule resolves, once at bind time, which buffer that is.

A per-row system (`per_row=`: the components whose rows it is given) does on each entity
work that reads shared data and writes only that entity's rows; a phase of such systems
runs chunk by chunk on every core, and may start beside a system of an earlier phase on the
entities that system leaves alone (engine.ecs.row_phase).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from engine.ecs.entity import INDEX_MASK, describe, ids_alive
from engine.ecs.errors import SchemaError, StaleEntityError
from engine.ecs.row_phase import Cores, RowPhase
from engine.ecs.schema import Component, Event, Field, Input
from engine.ecs.select import positions_equal
from engine.ecs.storage import STRUCTURE, RowCopy

R = TypeVar("R")
T = TypeVar("T")


@dataclass(frozen=True)
class System:
    name: str
    run: Callable[..., None]   # run(ctx), or run(ctx, rows) for a per-row system
    reads: frozenset[type[Component]] = frozenset()
    writes: frozenset[type[Component]] = frozenset()
    emits: frozenset[type[Event]] = frozenset()
    listens: frozenset[type[Event]] = frozenset()
    inputs: frozenset[type[Input]] = frozenset()
    resources: frozenset[type] = frozenset()
    commands: bool = False
    rng: bool = False
    per_row: tuple[type[Component], ...] = ()   # run as run(ctx, rows): these components' rows, a chunk of them
    beside: str | None = None   # the phase that may start beside this system (SystemContext.start_beside)

    def describe(self) -> str:
        def names(items: Iterable[type]) -> str:
            return ", ".join(sorted(i.__name__ for i in items)) or "-"

        extra = [w for w, on in (("commands", self.commands), ("rng", self.rng)) if on]
        return (f"{self.name}: reads {names(self.reads)}; writes {names(self.writes)}; "
                f"emits {names(self.emits)}; listens {names(self.listens)}"
                + (f"; inputs {names(self.inputs)}" if self.inputs else "")
                + (f"; resources {names(self.resources)}" if self.resources else "")
                + (f"; uses {', '.join(extra)}" if extra else "")
                + (f"; per row of {', '.join(c.__name__ for c in self.per_row)}" if self.per_row else "")
                + (f"; {self.beside} starts beside it" if self.beside else ""))


def system(*, reads: Iterable[type[Component]] = (), writes: Iterable[type[Component]] = (),
           emits: Iterable[type[Event]] = (), listens: Iterable[type[Event]] = (),
           inputs: Iterable[type[Input]] = (), resources: Iterable[type] = (), commands: bool = False,
           rng: bool = False, name: str | None = None, per_row: Iterable[type[Component]] = (),
           beside: str | None = None) -> Callable[[Callable[..., None]], System]:
    """Declare a system: the components it reads or writes, the events it emits or listens
    to, the input channels it drains, the resources (by type) it uses, and whether it
    records commands or draws random numbers. A per-row system names the components whose
    rows it is given (`run(ctx, rows)`); a system `beside` a later per-row phase lets that
    phase start on the entities it names (SystemContext.start_beside)."""
    rows = tuple(per_row)

    def wrap(fn: Callable[..., None]) -> System:
        made = System(name=name or fn.__name__, run=fn, reads=frozenset(reads), writes=frozenset(writes),
                      emits=frozenset(emits), listens=frozenset(listens), inputs=frozenset(inputs),
                      resources=frozenset(resources), commands=commands, rng=rng, per_row=rows, beside=beside)
        if rows and (commands or rng or made.emits):
            # emitted events, commands and draws would come in whatever order the chunks ran
            raise SchemaError(f"per-row system {made.name} may not record commands, draw random numbers or emit events")
        undeclared = [c.__name__ for c in rows if c not in made.reads | made.writes]
        if undeclared:
            raise SchemaError(f"per-row system {made.name} is given rows of {', '.join(undeclared)} without declaring them")
        return made

    return wrap


@dataclass(frozen=True)
class Plugin:
    """A feature of the game (a Bevy plugin, a flecs module): the resources it provides,
    the input channels it declares and the systems it brings. `World.add_plugin` inserts
    the resources; the schedule says where each system runs."""

    name: str
    systems: tuple[System, ...]
    resources: tuple[object, ...] = ()
    inputs: tuple[type[Input], ...] = ()


class SystemContext:
    """What one system may see of the world during a tick."""

    __slots__ = ("world", "system", "_inputs", "_components", "_columns", "_read_current", "_handed", "_stamp",
                 "_start_beside", "row_chunks")

    def __init__(self, world: Any, system: System):
        self.world = world
        self.system = system
        self._inputs: dict[type[Input], np.ndarray] = {}
        self._components = system.reads | system.writes
        # field -> (store, its version, the column): valid until a structural change
        self._columns: dict[Field, tuple[Any, int, np.ndarray]] = {}
        # queries, columns and column tuples as handed out, while no store anywhere has changed
        # structure since (STRUCTURE.changes == _stamp): one comparison instead of one per store
        self._handed: dict[Any, Any] = {}
        self._stamp = -1
        # per listened event: are its unread events in the current buffer (else the previous)?
        self._read_current: dict[type[Event], bool] = {}
        self._start_beside: Callable[[np.ndarray], None] | None = None   # set by the bound schedule
        # a per-row system given all its rows on the main thread alone may split them over
        # numba's threads into this many shares (its prange twin); 0: serially, as in a chunk
        self.row_chunks = 0

    @property
    def dt(self) -> float:
        return float(self.world.dt)

    @property
    def tick(self) -> int:
        return int(self.world.tick)

    @property
    def rng(self) -> np.random.Generator:
        if not self.system.rng:
            raise SchemaError(f"system {self.system.name} draws random numbers but does not declare rng=True")
        generator: np.random.Generator = self.world.rng
        return generator

    @property
    def commands(self) -> Any:
        if not self.system.commands:
            raise SchemaError(f"system {self.system.name} records commands but does not declare commands=True")
        return self.world.commands

    def resource(self, kind: type[R]) -> R:
        """The world's resource of this type (declared in the system's resources)."""
        if kind not in self.system.resources:
            raise SchemaError(f"system {self.system.name} uses resource {kind.__name__} without declaring it")
        value: R = self.world.resource(kind)
        return value

    def _handed_out(self, key: Any) -> Any:
        """What this context handed out for `key`, if no structure has changed since; else None."""
        if self._stamp != STRUCTURE.changes:
            self._handed.clear()
            self._stamp = STRUCTURE.changes
            return None
        return self._handed.get(key)

    def cached(self, key: str, make: Callable[[], T]) -> T:
        """`make()`, made again only after a structural change: for a kernel's arguments built
        from queries, columns and resources (`ctx.cached("args", lambda: (...))`)."""
        value: T | None = self._handed_out(key)
        if value is None:
            value = self._handed[key] = make()
        return value

    def query(self, *components: type[Component], without: tuple[type[Component], ...] = ()) -> Any:
        key = (components, without)
        q = self._handed_out(key)
        if q is None:
            for c in components + tuple(without):
                self._check(c)
            q = self._handed[key] = self.world.query(*components, without=without)
        return q

    def single(self, *components: type[Component]) -> int | None:
        """The one entity that has all `components`, or None if none has; more than one is
        a SchemaError (the system was written for a single one: the user's player, say)."""
        q = self.query(*components)
        if len(q) > 1:
            names = ", ".join(c.__name__ for c in components)
            raise SchemaError(f"system {self.system.name} expects one entity with {names}, found {len(q)}")
        return int(q.entities[0]) if len(q) else None

    def find(self, field: Field, value: int) -> int | None:
        """The first entity (in the store's order) whose `field` equals `value`, or None: the
        player a user's seat drives, say."""
        component = field.owner
        if not (isinstance(component, type) and issubclass(component, Component)):
            raise SchemaError(f"{field!r} is not a component's field")
        q = self.query(component)
        hits = self.where(q, field, value)
        return int(q.entities[hits[0]]) if hits.shape[0] else None

    def where(self, q: Any, field: Field, value: int) -> np.ndarray:
        """The positions in query `q` (ascending) of the entities whose `field` equals `value`:
        `ctx.where(q, PendingPass.launch_tick, ctx.tick)`."""
        return positions_equal(q.rows[field.owner], self.column(field), value)

    def column(self, field: Field) -> np.ndarray:
        """A field's live column (`ctx.column(PendingPass.launch_tick)`); read-only unless written."""
        col: np.ndarray | None = self._handed_out(field)
        if col is None:
            col = self._handed[field] = self._live_column(field)
        return col

    def _live_column(self, field: Field) -> np.ndarray:
        cached = self._columns.get(field)
        if cached is not None and cached[1] == cached[0].version:
            return cached[2]
        component = field.owner
        if not (isinstance(component, type) and issubclass(component, Component)):
            raise SchemaError(f"{field!r} is not a component's field")
        self._check(component)
        store = self.world.store(component)
        col: np.ndarray = store.column(field.name)
        if component not in self.system.writes:
            col = col.view()
            col.flags.writeable = False
        self._columns[field] = (store, store.version, col)
        return col

    def columns(self, component: type[Component]) -> tuple[np.ndarray, ...]:
        """Every column of a component, in its declared field order (a kernel unpacks them by
        those names: tests/test_kernel_columns.py checks that the order is kept)."""
        cols: tuple[np.ndarray, ...] | None = self._handed_out(component)
        if cols is None:
            cols = self._handed[component] = tuple(self._live_column(f) for f in component.fields)
        return cols

    def rows_of(self, component: type[Component], ids: np.ndarray) -> np.ndarray:
        """Rows of `component` for entity ids held in some field (a pass's ball, say).

        A stale id, or an entity without the component, raises StaleEntityError naming it.
        """
        self._check(component)
        world = self.world
        ids = np.asarray(ids, np.int64)
        alive = ids_alive(ids, world.entities.generations, world.entities.alive)
        store = world.store(component)
        slots = ids & INDEX_MASK
        rows = np.full(ids.shape[0], -1, np.int32)
        inside = alive & (slots < store.row_of.shape[0])
        rows[inside] = store.row_of[slots[inside]]
        bad = np.flatnonzero(rows < 0)
        if bad.shape[0]:
            e = int(ids[bad[0]])
            what = describe(e, world.entities) if not alive[bad[0]] else f"entity {e & INDEX_MASK} has no {component.__name__}"
            raise StaleEntityError(f"system {self.system.name}: {what}")
        return rows

    def row_view(self, component: type[Component], entity: int) -> Any:
        """One entity's row of a written component as attributes (see engine.ecs.storage.RowView)."""
        return self.store(component).row_view(self.row_of(component, entity))

    def row_copy(self, component: type[Component], entity: int) -> Any:
        """One entity's row of a written component as plain attributes, stored back by its
        `write_back()` (see engine.ecs.storage.RowCopy)."""
        return RowCopy(self.store(component), self.row_of(component, entity))

    def row_of(self, component: type[Component], entity: int) -> int:
        """rows_of for one entity, without the arrays (for a kernel over one row)."""
        self._check(component)
        store = self.world.store(component)
        slot = int(entity) & INDEX_MASK
        row = store.row(slot) if self.world.entities.is_alive(entity) else -1
        if row < 0:
            return int(self.rows_of(component, np.array([entity], np.int64))[0])   # raises, naming it
        return row

    def store(self, component: type[Component]) -> Any:
        """The whole store, for systems that write entity ids or rows (writes only)."""
        if component not in self.system.writes:
            raise SchemaError(f"system {self.system.name} needs write access to {component.__name__}")
        return self.world.store(component)

    def events(self, event: type[Event]) -> Any:
        """The channel to emit `event` on (declared in emits)."""
        if event not in self.system.emits:
            raise SchemaError(f"system {self.system.name} emits {event.__name__} without declaring it")
        return self.world.events(event)

    def read(self, event: type[Event]) -> Mapping[str, np.ndarray]:
        """The `event` records this system has not seen yet (declared in listens): each
        event is read exactly once, whichever side of its emitter the system runs on."""
        if event not in self.system.listens:
            raise SchemaError(f"system {self.system.name} reads {event.__name__} without declaring it")
        channel = self.world.events(event)
        views: Mapping[str, np.ndarray] = channel.current() if self._read_current[event] else channel.previous()
        return views

    def inputs(self, channel: type[Input]) -> np.ndarray:
        """This tick's records on an input channel (a structured array, in arrival order)."""
        if channel not in self.system.inputs:
            raise SchemaError(f"system {self.system.name} reads input {channel.__name__} without declaring it")
        batch = self._inputs.get(channel)
        if batch is None:
            raise SchemaError(f"system {self.system.name} reads input {channel.__name__}, "
                              f"but no input queue declares it")
        return batch

    def start_beside(self, touching: np.ndarray) -> None:
        """Let the phase this system is declared `beside` start now, on other cores, on every
        entity but `touching` (ids): the system promises, from here on, to read and write
        nothing of the others' rows in that phase's components, and to change no structure
        but by commands (applied at the sync, after the helpers have stopped)."""
        if self._start_beside is None:
            raise SchemaError(f"system {self.system.name} starts a phase beside it without declaring beside=")
        self._start_beside(touching)

    def _check(self, component: type[Component]) -> None:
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
        kinds = {bool(s.per_row) for s in self._systems[phase]}
        if len(kinds) > 1:
            raise SchemaError(f"phase {phase} mixes per-row systems with others: a per-row phase runs in chunks")
        return self

    def systems(self) -> list[tuple[str, System]]:
        return [(p, s) for p in self.phases for s in self._systems[p]]

    def describe(self) -> str:
        lines = []
        for phase in self.phases:
            lines.append(f"[{phase}]")
            lines.extend("  " + s.describe() for s in self._systems[phase])
        return "\n".join(lines)

    def check_plugins(self, plugins: Iterable[Plugin]) -> None:
        """Every plugin's systems are scheduled, and every scheduled system is some plugin's:
        a feature is never half wired."""
        brought = [s for plugin in plugins for s in plugin.systems]
        scheduled = [s for _, s in self.systems()]
        for s in brought:
            if s not in scheduled:
                raise SchemaError(f"system {s.name} is brought by a plugin but not scheduled")
        for s in scheduled:
            if s not in brought:
                raise SchemaError(f"system {s.name} is scheduled but no plugin brings it")

    def bind(self, world: Any) -> BoundSchedule:
        return BoundSchedule(self, world)


class BoundSchedule:
    """A schedule bound to one world: the contexts are built once, not every tick. Binding
    checks that every declared resource is in the world and resolves every event read."""

    def __init__(self, schedule: Schedule, world: Any):
        self.schedule = schedule
        self.world = world
        order = schedule.systems()
        for _, s in order:
            missing = sorted(r.__name__ for r in s.resources if r not in world.resources)
            if missing:
                raise SchemaError(f"system {s.name} needs resource {', '.join(missing)}, which no plugin provides")
        self._phases = [
            (phase, [SystemContext(world, s) for s in schedule._systems[phase]])
            for phase in schedule.phases
        ]
        cores = world.resources.get(Cores)
        self._row_phases = {phase: RowPhase(phase, contexts, cores)
                            for phase, contexts in self._phases if contexts and contexts[0].system.per_row}
        self._timings: dict[str, float] | None = None
        for at, (_, contexts) in enumerate(self._phases):
            for ctx in contexts:
                if ctx.system.beside is not None:
                    ctx._start_beside = self._beside_starter(ctx.system, at)
        position = {s.name: i for i, (_, s) in enumerate(order)}
        for _, contexts in self._phases:
            for ctx in contexts:
                for event in ctx.system.listens:
                    ctx._read_current[event] = _reads_current(ctx.system, event, order, position)

    def run_tick(self, inputs: dict[type[Input], np.ndarray] | None = None,
                 timings: dict[str, float] | None = None) -> None:
        """One fixed step: swap event buffers, run every phase, sync after each, advance.

        `timings`, for profiling only, accumulates seconds per system name (a per-row
        system's added up over the threads), a per-row phase's wall time ("P phase", and
        "P phase, after S" once S, which it started beside, returns) and "sync"; what it
        measures never reaches the simulation.
        """
        world = self.world
        for channel in world._channels.values():
            channel.swap()
        batch = inputs or {}
        commands = world.commands
        self._timings = timings
        for rows_run in self._row_phases.values():
            rows_run.new_tick()
        for phase, contexts in self._phases:
            for ctx in contexts:
                ctx._inputs = batch
            row_phase = self._row_phases.get(phase)
            if row_phase is None:
                for ctx in contexts:
                    self._run_system(ctx, timings)
            elif timings is None:
                row_phase.run_rest(None)
            else:
                t0 = time.perf_counter()
                row_phase.run_rest(timings)
                _add_time(timings, f"{phase} phase", t0)
            if len(commands):
                t0 = time.perf_counter()
                commands.apply()
                _add_time(timings, "sync", t0)
        world.tick += 1


    def _run_system(self, ctx: SystemContext, timings: dict[str, float] | None) -> None:
        """One system of a plain phase; after one that a phase starts beside, the main thread
        joins that phase's chunks (also when the system fails: no helper outlives it)."""
        if timings is None and ctx.system.beside is None:
            ctx.system.run(ctx)
            return
        t0 = time.perf_counter()
        try:
            ctx.system.run(ctx)
        finally:
            _add_time(timings, ctx.system.name, t0)
            if ctx.system.beside is not None:
                t0 = time.perf_counter()
                self._row_phases[ctx.system.beside].finish()
                _add_time(timings, f"{ctx.system.beside} phase, after {ctx.system.name}", t0)

    def _beside_starter(self, system: System, at: int) -> Callable[[np.ndarray], None]:
        """What system's start_beside calls: its `beside` phase, checked to be a later per-row one."""
        later = [phase for phase, _ in self._phases[at + 1:]]
        if system.beside not in later or system.beside not in self._row_phases:
            raise SchemaError(f"system {system.name} is beside {system.beside!r}, which is not a later per-row phase")
        row_phase = self._row_phases[system.beside]
        return lambda touching: row_phase.start(touching, self._timings)


def _add_time(timings: dict[str, float] | None, name: str, since: float) -> None:
    if timings is not None:
        timings[name] = timings.get(name, 0.0) + time.perf_counter() - since


def _reads_current(listener: System, event: type[Event], order: list[tuple[str, System]],
                   position: dict[str, int]) -> bool:
    """Whether a listener finds its unread `event`s in the current buffer (every emitter runs
    before it in the tick) or the previous one (every emitter runs after it, or none is
    scheduled: events emitted between ticks). Emitters on both sides are refused."""
    here = position[listener.name]
    emitters = [position[s.name] for _, s in order if event in s.emits and s is not listener]
    before = [p for p in emitters if p < here]
    if before and len(before) != len(emitters):
        names = ", ".join(s.name for _, s in order if event in s.emits)
        raise SchemaError(f"system {listener.name} listens to {event.__name__}, emitted both before and after "
                          f"it ({names}): split the event or move a system")
    return bool(before)
