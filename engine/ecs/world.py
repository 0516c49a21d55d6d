"""The World: entities, component columns, events, the seeded generator and the tick.

The simulation state is exactly: every component column, the entity allocator, the
event buffers, the random generator and the tick counter. `state_hash()` covers all of
it, `snapshot()` saves all of it, and nothing else may influence a tick.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from collections.abc import Iterator
from typing import Any, TypeVar

import numpy as np

from engine.ecs.atomic import atomic_path
from engine.ecs.commands import CommandBuffer
from engine.ecs.entity import INDEX_MASK, EntityAllocator
from engine.ecs.errors import SchemaError, SnapshotError
from engine.ecs.events import EventChannel
from engine.ecs.schedule import Plugin
from engine.ecs.schema import Component, Event, Field, declared
from engine.ecs.storage import ComponentStore

SNAPSHOT_FORMAT = "footvolley-engine-snapshot/1"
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
        yield "tick", np.array([self.tick], np.int64)
        for name, arr in self.entities.state_arrays().items():
            yield "alloc/" + name, arr
        for store in sorted(self._stores.values(), key=lambda s: s.component.__name__):
            if store.count:
                for name, arr in store.state_arrays().items():
                    yield f"component/{store.component.__name__}/{name}", arr
        for channel in sorted(self._channels.values(), key=lambda c: c.event.__name__):
            if not channel.is_empty():
                for name, arr in channel.state_arrays().items():
                    yield f"event/{channel.event.__name__}/{name}", arr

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

    def snapshot(self, path: str | os.PathLike[str]) -> None:
        """Save the state to `path`, atomically: the file is whole or untouched."""
        meta = {
            "format": SNAPSHOT_FORMAT,
            "seed": self.seed,
            "dt": self.dt,
            "rng": self.rng.bit_generator.state,
            "schemas": {
                **{s.component.schema_key(): s.component.describe() for s in self._stores.values() if s.count},
                **{c.event.schema_key(): c.event.describe() for c in self._channels.values() if not c.is_empty()},
            },
        }
        arrays = dict(self._state_items())
        arrays["meta"] = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), np.uint8)
        named: dict[str, Any] = {k.replace("/", "~"): v for k, v in arrays.items()}  # npz names hold no "/"
        with atomic_path(path) as tmp, open(tmp, "wb") as f:
            np.savez(f, **named)
            f.flush()
            os.fsync(f.fileno())

    def restore(self, path: str | os.PathLike[str]) -> None:
        """Replace this world's state by a snapshot's, checking it against the declarations."""
        where = os.fspath(path)
        try:
            with np.load(where, allow_pickle=False) as npz:
                arrays = {k.replace("~", "/"): npz[k] for k in npz.files}
            meta = json.loads(bytes(arrays.pop("meta")).decode())
        except (OSError, ValueError, KeyError, zipfile.BadZipFile, UnicodeDecodeError) as exc:
            raise SnapshotError(f"{where}: not a readable snapshot ({exc})") from None
        if meta.get("format") != SNAPSHOT_FORMAT:
            raise SnapshotError(f"{where}: format {meta.get('format')!r}, expected {SNAPSHOT_FORMAT!r}")
        if meta["dt"] != self.dt:
            raise SnapshotError(f"{where}: tick length {meta['dt']} s, this world runs at {self.dt} s")
        for key, fields in meta["schemas"].items():
            try:
                cls = declared(key)
            except KeyError as exc:
                raise SnapshotError(f"{where}: {exc.args[0]}") from None
            if cls.describe() != fields:
                raise SnapshotError(f"{where}: {key} was saved as {fields}, it is now {cls.describe()}")
        grouped: dict[str, dict[str, dict[str, np.ndarray]]] = {"component": {}, "event": {}}
        for name, arr in arrays.items():
            kind, _, rest = name.partition("/")
            if kind in grouped:
                owner, _, field = rest.partition("/")
                grouped[kind].setdefault(owner, {})[field] = arr
        self.tick = int(arrays["tick"][0])
        self.seed = int(meta["seed"])
        self.rng.bit_generator.state = meta["rng"]
        self.entities = EntityAllocator.from_state(
            {k: arrays["alloc/" + k] for k in ("generations", "alive", "free")}
        )
        self.commands = CommandBuffer(self)
        self._queries.clear()
        for store in self._stores.values():
            store.clear()
        for owner, parts in grouped["component"].items():
            self.store(declared("component:" + owner)).load_state(parts)
        for channel in self._channels.values():
            channel.load_state(_empty_event_state(channel.event))
        for owner, parts in grouped["event"].items():
            self.events(declared("event:" + owner)).load_state(parts)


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

