"""The World: entities, component columns, events, the seeded generator and the tick.

The simulation state is exactly: every component column, the entity allocator, the
event buffers, the random generator and the tick counter. `state_hash()` covers all of
it, `snapshot()` saves all of it, and nothing else may influence a tick.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import zipfile
from collections.abc import Callable, Iterator
from typing import Any, NamedTuple, TypeVar

import numpy as np

from engine.ecs.atomic import atomic_path
from engine.ecs.commands import CommandBuffer
from engine.ecs.entity import INDEX_BITS, INDEX_MASK, EntityAllocator
from engine.ecs.errors import SchemaError, SnapshotError
from engine.ecs.events import BufferState, EventChannel
from engine.ecs.schedule import Plugin
from engine.ecs.schema import Component, Event, Field, declared
from engine.ecs.storage import ComponentStore, StoreState

SNAPSHOT_FORMAT = "footvolley-engine-snapshot/2"  # 2: a data-file fingerprint in its metadata
R = TypeVar("R")


class Query:
    """Entities having all of some components: their ids and, per component, their rows.

    `aligned` is True when every component's rows are 0..n-1, i.e. the i-th match is
    row i of every store; a kernel may then index columns directly and skip the gather.
    """

    __slots__ = ("entities", "rows", "versions", "aligned")

    def __init__(self, entities: np.ndarray, rows: dict[type[Component], np.ndarray], versions: tuple[int, ...]):
        self.entities = entities
        self.rows = rows
        self.versions = versions
        identity = np.arange(entities.shape[0], dtype=np.int32)
        self.aligned = all(np.array_equal(r, identity) for r in rows.values())

    def __len__(self) -> int:
        return int(self.entities.shape[0])


class WorldState(NamedTuple):   # a tuple, not a dataclass: a rollback session makes one every tick
    """A world's whole state in memory (World.save_state): a snapshot without the file, each
    store, event buffer and the allocator as one copy (what a rollback saves every tick)."""
    tick: int
    seed: int
    rng: dict[str, Any]             # the generator's bit_generator.state
    entities: EntityAllocator
    stores: dict[type[Component], StoreState]
    channels: dict[type[Event], tuple[BufferState, BufferState]]


class World:
    _stores: dict[type[Component], ComponentStore]
    _channels: dict[type[Event], EventChannel]

    def __init__(self, seed: int = 0, dt: float = 1.0 / 120.0):
        self.seed = int(seed)
        self.dt = float(dt)
        self.tick = 0
        self.rng = np.random.Generator(np.random.PCG64(self.seed))
        self.entities = EntityAllocator()
        self.commands = CommandBuffer(self)
        self.resources: dict[type, object] = {}  # by type: constants from data files, not simulation state
        self._stores = {}
        self._channels = {}
        self._queries: dict[tuple[tuple[type[Component], ...], tuple[type[Component], ...]], Query] = {}

    @property
    def time(self) -> float:
        """Simulated seconds: tick x dt, never the wall clock."""
        return self.tick * self.dt

    # -- storage ---------------------------------------------------------------------
    def store(self, component: type) -> ComponentStore:
        store = self._stores.get(component)
        if store is None:
            if not (isinstance(component, type) and issubclass(component, Component)):
                raise SchemaError(f"{component!r} is not a Component declaration")
            store = self._stores[component] = ComponentStore(component)
        return store

    def events(self, event: type) -> EventChannel:
        channel = self._channels.get(event)
        if channel is None:
            if not (isinstance(event, type) and issubclass(event, Event)):
                raise SchemaError(f"{event!r} is not an Event declaration")
            channel = self._channels[event] = EventChannel(event)
        return channel

    def column(self, field: Field) -> np.ndarray:
        """A field's live column, for tests and tools (systems go through their context)."""
        if field.owner is None:
            raise SchemaError(f"{field!r} belongs to no declaration")
        return self.store(field.owner).column(field.name)

    # -- resources -------------------------------------------------------------------
    def insert_resource(self, value: object) -> None:
        """Add a resource, keyed by its type; a second resource of one type is refused."""
        kind = type(value)
        if kind in self.resources:
            raise SchemaError(f"the world already has a {kind.__name__} resource")
        self.resources[kind] = value

    def resource(self, kind: type[R]) -> R:
        try:
            value = self.resources[kind]
        except KeyError:
            raise SchemaError(f"the world has no {kind.__name__} resource") from None
        assert isinstance(value, kind)
        return value

    def add_plugin(self, plugin: Plugin) -> None:
        """Insert the resources a plugin provides (its systems are placed by the schedule)."""
        for value in plugin.resources:
            self.insert_resource(value)

    # -- immediate structural changes (outside a tick, or from the command buffer) ---
    def spawn(self, components: dict[type[Component], dict[str, Any]] | None = None) -> int:
        entity = self.entities.allocate()
        for component, values in (components or {}).items():
            self.insert(entity, component, **values)
        return entity

    def spawn_batch(self, n: int, components: dict[type[Component], dict[str, np.ndarray]]) -> np.ndarray:
        ids = self.entities.allocate_many(n)
        self._spawn_rows(ids, components)
        return ids

    def _spawn_rows(self, ids: np.ndarray, components: dict[type[Component], dict[str, Any]]) -> None:
        slots = ids & INDEX_MASK
        for component, values in components.items():
            store = self.store(component)
            rows = store.insert_many(ids, slots)
            for name, value in values.items():
                store.column(name)  # raises SchemaError naming the field if it is not declared
                store.columns[name][rows] = value

    def despawn(self, entity: int) -> None:
        slot = self.entities.index_of(entity)
        for store in self._stores.values():
            store.remove(slot)
        self.entities.release(entity)

    def insert(self, entity: int, component: type[Component], **values: Any) -> None:
        slot = self.entities.index_of(entity)
        self.store(component).insert(int(entity), slot, values)

    def remove(self, entity: int, component: type[Component]) -> None:
        self.store(component).remove(self.entities.index_of(entity))

    def has(self, entity: int, component: type[Component]) -> bool:
        slot = self.entities.index_of(entity)
        return self.store(component).row(slot) >= 0

    def get(self, entity: int, field: Field) -> Any:
        """One entity's value of a field (`world.get(e, Position.value)`), for tests and tools
        (systems use columns, not this)."""
        if field.owner is None:
            raise SchemaError(f"{field!r} belongs to no declaration")
        store = self.store(field.owner)
        row = store.row(self.entities.index_of(entity))
        if row < 0:
            raise SchemaError(f"entity has no {field.owner.__name__}")
        return store.columns[field.name][row]

    # -- queries ---------------------------------------------------------------------
    def query(self, *components: type[Component], without: tuple[type[Component], ...] = ()) -> Query:
        """Rows of every entity that has all `components` and none of `without`.

        Cached until a structural change touches one of the stores involved.
        """
        stores = [self.store(c) for c in components]
        excluded = [self.store(c) for c in without]
        versions = tuple(s.version for s in stores) + tuple(s.version for s in excluded)
        key = (components, tuple(without))
        cached = self._queries.get(key)
        if cached is not None and cached.versions == versions:
            return cached
        driver = min(stores, key=lambda s: s.count)
        entities = driver.entities[: driver.count].copy()
        slots = entities & INDEX_MASK
        keep = np.ones(entities.shape[0], np.bool_)
        looked_up = []
        for store in stores + excluded:
            rows = np.full(slots.shape[0], -1, np.int32)
            inside = slots < store.row_of.shape[0]
            rows[inside] = store.row_of[slots[inside]]
            looked_up.append(rows)
        for rows in looked_up[: len(stores)]:
            keep &= rows >= 0
        for rows in looked_up[len(stores):]:
            keep &= rows < 0
        row_map = {c: np.ascontiguousarray(r[keep]) for c, r in zip(components, looked_up)}
        query = Query(entities[keep], row_map, versions)
        self._queries[key] = query
        return query

    # -- state -----------------------------------------------------------------------
    def _state_items(self) -> Iterator[tuple[str, np.ndarray]]:
        """(name, array) pairs of the whole simulation state in a fixed order."""
        return _named_state(self.tick, self.entities.state_arrays(),
                            [(s.component.__name__, s.state_arrays) for s in self._stores.values() if s.count],
                            [(c.event.__name__, c.state_arrays) for c in self._channels.values() if not c.is_empty()])

    def _rng_state(self) -> str:
        return json.dumps(self.rng.bit_generator.state, sort_keys=True)

    def state_hash(self) -> str:
        """A digest of the whole simulation state; equal states give equal hashes anywhere."""
        h = hashlib.blake2b(digest_size=16)
        for name, arr in self._state_items():
            arr = np.ascontiguousarray(arr)
            h.update(f"{name}|{arr.dtype.str}|{arr.shape}|".encode())
            h.update(arr.tobytes())
        h.update(self._rng_state().encode())
        return h.hexdigest()

    def snapshot(self, path: str | os.PathLike[str], fingerprint: dict[str, str] | None = None,
                 state: WorldState | None = None) -> None:
        """Save the state (or `state`, one save_state gave) to `path`, atomically: the file is
        whole or untouched. `fingerprint` names what the state was made from (the game's data
        files); restore checks it."""
        saved = state or self.save_state()
        arrays = self.state_arrays(saved)
        owners = {tuple(key.split("/")[:2]) for key in arrays if key.startswith(("component/", "event/"))}
        meta = {
            "format": SNAPSHOT_FORMAT,
            "seed": saved.seed,
            "dt": self.dt,
            "rng": saved.rng,
            "fingerprint": dict(fingerprint or {}),
            "schemas": {f"{kind}:{owner}": declared(f"{kind}:{owner}").describe() for kind, owner in sorted(owners)},
        }
        arrays["meta"] = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), np.uint8)
        named: dict[str, Any] = {k.replace("/", "~"): v for k, v in arrays.items()}  # npz names hold no "/"
        with atomic_path(path) as tmp, open(tmp, "wb") as f:
            np.savez(f, **named)
            f.flush()
            os.fsync(f.fileno())

    def restore(self, path: str | os.PathLike[str], fingerprint: dict[str, str] | None = None) -> None:
        """Replace this world's state by a snapshot's. Everything is checked first (the header
        of every array before it is read, then keys, dtypes, shapes and entity ids against the
        declarations, and `fingerprint` against the snapshot's); only then is the state
        replaced, so a refused snapshot leaves the world as it was."""
        where = os.fspath(path)
        arrays, meta = _read_snapshot(where)
        _check_meta(where, meta, self.dt, fingerprint)
        grouped = _check_arrays(where, arrays, meta)
        # From here on nothing can fail: every array has the shape and dtype its store expects.
        self._replace_state(arrays, grouped, meta["rng"], int(meta["seed"]))

    def save_state(self) -> WorldState:
        """The whole state, copied, in memory: what a snapshot holds, for a rollback."""
        return WorldState(tick=self.tick, seed=self.seed, rng=dict(self.rng.bit_generator.state),
                          entities=self.entities.save(),
                          stores={c: store.save() for c, store in self._stores.items()},
                          channels={e: channel.save() for e, channel in self._channels.items()})

    def load_state(self, state: WorldState) -> None:
        """Go back to a state save_state gave (of this world: not checked as a file is). A
        store whose structure is the saved one keeps its cached queries valid."""
        self.tick, self.seed = state.tick, state.seed
        self.rng.bit_generator.state = state.rng
        self.entities.restore(state.entities)
        if len(self.commands):
            self.commands = CommandBuffer(self)
        for component, store in self._stores.items():
            saved = state.stores.get(component)
            if saved is None:
                store.clear()   # a store made after the save
            else:
                store.restore(saved)
        for event, channel in self._channels.items():
            if event in state.channels:
                channel.restore(state.channels[event])
            else:
                channel.load_state(_empty_event_state(event))

    def state_arrays(self, state: WorldState) -> dict[str, np.ndarray]:
        """A saved state's arrays, named and ordered as _state_items names the world's."""
        return dict(_named_state(
            state.tick, state.entities.state_arrays(),
            [(c.__name__, functools.partial(self._stores[c].saved_arrays, saved))
             for c, saved in state.stores.items() if saved.rows],
            [(e.__name__, functools.partial(self._channels[e].saved_arrays, saved))
             for e, saved in state.channels.items() if saved[0].rows or saved[1].rows]))

    def _replace_state(self, arrays: dict[str, np.ndarray], grouped: dict[str, dict[str, dict[str, np.ndarray]]],
                       rng: dict[str, Any], seed: int) -> None:
        self.tick = int(arrays["tick"][0])
        self.seed = seed
        self.rng.bit_generator.state = rng
        self.entities = EntityAllocator.from_state(
            {k: arrays["alloc/" + k] for k in ("generations", "alive", "free")}
        )
        self.commands = CommandBuffer(self)
        self._queries.clear()
        for store in self._stores.values():
            store.clear()
        for owner, parts in grouped["component"].items():
            self.store(_declared_as(Component, "component:" + owner)).load_state(parts)
        for channel in self._channels.values():
            channel.load_state(_empty_event_state(channel.event))
        for owner, parts in grouped["event"].items():
            self.events(_declared_as(Event, "event:" + owner)).load_state(parts)


MAX_SNAPSHOT_SLOTS = 1 << 22          # entity slots a snapshot may hold
MAX_SNAPSHOT_ELEMENTS = 1 << 27       # values in any one array of a snapshot (1 GiB of float64)
MAX_SNAPSHOT_ARRAYS = 10_000


def _named_state(tick: int, alloc: dict[str, np.ndarray],
                 components: list[tuple[str, Callable[[], dict[str, np.ndarray]]]],
                 events: list[tuple[str, Callable[[], dict[str, np.ndarray]]]]) -> Iterator[tuple[str, np.ndarray]]:
    """The state's (name, array) pairs in their one order: the tick, the allocator, then each
    component and each event by name (those given: the ones holding anything), each owner's
    arrays as `arrays()` gives them."""
    yield "tick", np.array([tick], np.int64)
    for name, arr in alloc.items():
        yield "alloc/" + name, arr
    for kind, owners in (("component", components), ("event", events)):
        for owner, arrays in sorted(owners, key=lambda item: item[0]):
            for name, arr in arrays().items():
                yield f"{kind}/{owner}/{name}", arr


def _read_snapshot(where: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The arrays and metadata of a snapshot file; every array's header is read and bounded
    before its data is, so a header claiming terabytes allocates nothing."""
    try:
        with zipfile.ZipFile(where) as z:
            names = z.namelist()
            if len(names) > MAX_SNAPSHOT_ARRAYS:
                raise ValueError(f"{len(names)} arrays")
            for name in names:
                with z.open(name) as f:
                    version = np.lib.format.read_magic(f)
                    shape, _, dtype = (np.lib.format.read_array_header_1_0(f) if version == (1, 0)
                                       else np.lib.format.read_array_header_2_0(f))
                if dtype.kind not in "biuf" or int(np.prod(shape, dtype=np.float64)) > MAX_SNAPSHOT_ELEMENTS:
                    raise ValueError(f"array {name} of {dtype} {shape} is not one a snapshot holds")
        with np.load(where, allow_pickle=False) as npz:
            arrays = {k.replace("~", "/"): npz[k] for k in npz.files}
        meta = json.loads(bytes(arrays.pop("meta")).decode())
    except (OSError, ValueError, KeyError, EOFError, RecursionError, NotImplementedError, RuntimeError,
            zipfile.BadZipFile) as exc:  # ValueError covers bad JSON and bad UTF-8 too
        raise SnapshotError(f"{where}: not a readable snapshot ({type(exc).__name__}: {str(exc)[:120]})") from None
    if not isinstance(meta, dict):
        raise SnapshotError(f"{where}: not a readable snapshot (its metadata is not an object)")
    return arrays, meta


def _check_meta(where: str, meta: dict[str, Any], dt: float, fingerprint: dict[str, str] | None) -> None:
    if meta.get("format") != SNAPSHOT_FORMAT:
        raise SnapshotError(f"{where}: format {meta.get('format')!r}, expected {SNAPSHOT_FORMAT!r}")
    kinds = {"seed": int, "dt": float, "rng": dict, "schemas": dict, "fingerprint": dict}
    for key, kind in kinds.items():
        if not isinstance(meta.get(key), kind) or isinstance(meta.get(key), bool):
            raise SnapshotError(f"{where}: metadata {key}: expected {kind.__name__}, got {meta.get(key)!r:.60}")
    if meta["dt"] != dt:
        raise SnapshotError(f"{where}: tick length {meta['dt']} s, this world runs at {dt} s")
    if fingerprint is not None and meta["fingerprint"] != fingerprint:
        raise SnapshotError(f"{where}: made with other data files ({_describe(meta['fingerprint'])}); this game "
                            f"runs {_describe(fingerprint)}")
    try:
        np.random.Generator(np.random.PCG64()).bit_generator.state = meta["rng"]
    except (TypeError, ValueError, KeyError) as exc:
        raise SnapshotError(f"{where}: metadata rng: not a PCG64 state ({exc})") from None
    for key, fields in meta["schemas"].items():
        try:
            cls = declared(key)
        except KeyError as exc:
            raise SnapshotError(f"{where}: {exc.args[0]}") from None
        if cls.describe() != fields:
            raise SnapshotError(f"{where}: {key} was saved as {fields}, it is now {cls.describe()}")


def _describe(fingerprint: dict[str, Any]) -> str:
    return ", ".join(f"{k} {str(v)[:12]}" for k, v in sorted(fingerprint.items())) or "no fingerprint"


def _expect(where: str, arrays: dict[str, np.ndarray], key: str, dtype: np.dtype, shape: tuple[int, ...],
            owner: str = "") -> np.ndarray:
    """arrays[key], which must have this dtype and shape; `owner` prefixes the name it is reported by."""
    arr = arrays.get(key)
    if arr is None:
        raise SnapshotError(f"{where}: array {owner}{key} is missing")
    if arr.dtype != dtype or arr.shape != shape:
        raise SnapshotError(f"{where}: array {owner}{key} is {arr.dtype} {arr.shape}, expected {np.dtype(dtype)} {shape}")
    return arr


def _check_arrays(where: str, arrays: dict[str, np.ndarray], meta: dict[str, Any]
                  ) -> dict[str, dict[str, dict[str, np.ndarray]]]:
    """Every array against the declarations: keys, dtypes, shapes, entity ids. Returns the
    component and event arrays grouped by owner."""
    tick = _expect(where, arrays, "tick", np.dtype(np.int64), (1,))
    if tick[0] < 0:
        raise SnapshotError(f"{where}: tick {int(tick[0])} is negative")
    slots = arrays.get("alloc/generations", np.zeros(0)).shape[0]
    if slots > MAX_SNAPSHOT_SLOTS:
        raise SnapshotError(f"{where}: {slots} entity slots, more than {MAX_SNAPSHOT_SLOTS}")
    generations = _expect(where, arrays, "alloc/generations", np.dtype(np.int64), (slots,))
    alive = _expect(where, arrays, "alloc/alive", np.dtype(np.bool_), (slots,))
    free = arrays.get("alloc/free", np.zeros(0))
    free = _expect(where, arrays, "alloc/free", np.dtype(np.int64), (free.shape[0],))
    if np.any((free < 0) | (free >= slots)) or np.any(alive[free]) or np.any(generations < 0):
        raise SnapshotError(f"{where}: the entity allocator's arrays do not agree")
    grouped, strays = _grouped(arrays)
    undeclared = strays + [f"{kind}/{owner}/{part}" for kind, owners in grouped.items() for owner, parts in owners.items()
                           if f"{kind}:{owner}" not in meta["schemas"] for part in parts]
    if undeclared:
        raise SnapshotError(f"{where}: array {undeclared[0]} is not part of the state it declares")
    for owner, parts in grouped["component"].items():
        cls = _declared_as(Component, "component:" + owner)
        rows = parts.get("entities", np.zeros(0)).shape[0]
        label = f"component/{owner}/"
        ids = _expect(where, parts, "entities", np.dtype(np.int64), (rows,), label)
        index = ids & INDEX_MASK
        if (np.any(index >= slots) or not np.all(alive[np.minimum(index, max(slots - 1, 0))])
                or np.any(generations[np.minimum(index, max(slots - 1, 0))] != ids >> INDEX_BITS)
                or np.unique(index).shape[0] != rows):
            raise SnapshotError(f"{where}: {owner} rows name entities the allocator does not hold")
        expected = {"entities"} | {"f." + f.name for f in cls.fields}
        if set(parts) != expected:
            raise SnapshotError(f"{where}: {owner} holds {sorted(parts)}, expected {sorted(expected)}")
        for f in cls.fields:
            _expect(where, parts, "f." + f.name, f.dtype, (rows,) + f.shape, label)
    for owner, parts in grouped["event"].items():
        event = _declared_as(Event, "event:" + owner)
        expected = {f"{tag}#count" for tag in ("cur", "prev")} | {f"{tag}.{f.name}" for tag in ("cur", "prev")
                                                                  for f in event.fields}
        if set(parts) != expected:
            raise SnapshotError(f"{where}: event {owner} holds {sorted(parts)}, expected {sorted(expected)}")
        for tag in ("cur", "prev"):
            count = int(_expect(where, parts, f"{tag}#count", np.dtype(np.int64), (1,), f"event/{owner}/")[0])
            for f in event.fields:
                _expect(where, parts, f"{tag}.{f.name}", f.dtype, (count,) + f.shape, f"event/{owner}/")
    return grouped


_ALLOCATOR = {"tick", "alloc/generations", "alloc/alive", "alloc/free"}


def _grouped(arrays: dict[str, np.ndarray]) -> tuple[dict[str, dict[str, dict[str, np.ndarray]]], list[str]]:
    """The component and event arrays of a state by kind and owner ("component/Ball/f.radius"
    under grouped["component"]["Ball"]["f.radius"]), and the names that are neither those nor
    the tick's and the allocator's."""
    grouped: dict[str, dict[str, dict[str, np.ndarray]]] = {"component": {}, "event": {}}
    strays = []
    for name in arrays:
        kind, _, rest = name.partition("/")
        owner, _, part = rest.partition("/")
        if name in _ALLOCATOR:
            continue
        if kind not in grouped:
            strays.append(name)
            continue
        grouped[kind].setdefault(owner, {})[part] = arrays[name]
    return grouped, strays


def _declared_as(base: type[R], key: str) -> type[R]:
    cls = declared(key)
    assert issubclass(cls, base)  # keys are "component:" / "event:" + name, checked against meta's schemas
    return cls


def _empty_event_state(event: type[Event]) -> dict[str, np.ndarray]:
    out = {}
    for tag in ("cur", "prev"):
        out[f"{tag}#count"] = np.zeros(1, np.int64)
        for f in event.fields:
            out[f"{tag}.{f.name}"] = np.zeros((0,) + f.shape, f.dtype)
    return out


def describe_state(world: World) -> dict[str, object]:
    """Counts per component and event, for tools and logs."""
    return {
        "tick": world.tick,
        "components": {s.component.__name__: s.count for s in world._stores.values()},
        "events": {c.event.__name__: len(c) for c in world._channels.values()},
    }

