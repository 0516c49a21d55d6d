"""A phase of per-row systems (Bevy's par_iter, a flecs multi-threaded phase).

A per-row system's work on one entity reads shared data and writes only that entity's rows
(its `per_row` components), so the entities may be cut into chunks and each chunk put
through all the phase's systems, in their order, on whichever thread takes it: every
entity still sees the systems in the schedule's order, and which thread took which chunk,
or when, changes nothing in the state.

In its own place the phase runs on the main thread, each system given all the rows at once,
which in a big world it splits over numba's threads (SystemContext.row_chunks: its prange
twin). The phase may also start early, beside a system of an earlier phase that declares
it (`system(beside=...)`) and names the entities it will touch this tick
(SystemContext.start_beside): the other entities go through the phase, chunk by chunk, on
helper threads while that system's Python runs (the systems' kernels release the
interpreter lock: engine.ecs.jit.row_kernel), and the main thread takes the chunks left
when it returns. The named entities, and any an intervening sync adds, go through the phase
in its own place.
"""

from __future__ import annotations

import itertools
import sys
import threading
import time
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from engine.ecs.entity import INDEX_MASK
from engine.ecs.errors import SchemaError
from engine.ecs.storage import STRUCTURE


@dataclass(frozen=True)
class Cores:
    """A resource (data/engine.toml [cores]): from how many rows a per-row phase runs on every
    core, how it cuts them into chunks, and how soon a helper thread gets the interpreter
    lock back between calls while the main thread runs Python beside it."""
    parallel_rows: int       # below this, waking numba's threads costs more than they save
    beside_rows: int         # below this, helpers beside Python cost more than they save
    chunk_of_left: int       # each chunk is the rows left over this many ...
    least_chunk_rows: int    # ... but at least this many
    handoff_seconds: float   # sys.setswitchinterval while the helpers run (Python's default, 5 ms, idles them)

    @property
    def threads(self) -> int:
        """The main thread and its helpers: numba's thread count (NUMBA_NUM_THREADS)."""
        return int(numba.get_num_threads())

    def chunks(self, rows: int) -> list[tuple[int, int]]:
        """Rows [lo, hi) of each chunk of a run beside a system, every row in exactly one: the
        first big, so a helper beside Python asks for the lock seldom; the last small, so the
        cores finish together when the system returns. No chunks (all at once, on the main
        thread) below parallel_rows or with one thread."""
        bounds: list[tuple[int, int]] = []
        if not self._split(rows):
            return bounds
        lo = 0
        while lo < rows:
            hi = min(rows, lo + max(self.least_chunk_rows, (rows - lo) // self.chunk_of_left))
            bounds.append((lo, hi))
            lo = hi
        return bounds

    def shares(self, rows: int) -> int:
        """Into how many shares a run on the main thread alone splits `rows` rows over numba's
        threads (SystemContext.row_chunks): one a thread, or 0 (serially) as for chunks."""
        return self.threads if self._split(rows) else 0

    def _split(self, rows: int) -> bool:
        return rows >= self.parallel_rows and self.threads > 1


class RowPhase:
    """One per-row phase of a bound schedule: its systems' contexts, run over all the
    entities not yet through it this tick (run_rest), or first over all but some, beside
    another system (start, then finish)."""

    def __init__(self, name: str, contexts: list[Any], cores: Cores | None):
        self.name = name
        self.contexts = contexts
        self.cores = cores
        self._done = np.full(0, -1, np.int64)   # per entity slot: the id that went through beside
        self._marked = False   # _done holds this tick's (a rollback runs a tick's number again)
        self._run: _ChunkRun | None = None
        self._layout: tuple[tuple[Any, ...], list[tuple[Any, tuple[np.ndarray, ...], np.ndarray | None]]] | None = None
        self._stamp = -1   # STRUCTURE.changes when the layout was last checked

    def new_tick(self) -> None:
        """Forget which entities went through beside (a bound schedule calls it first in every tick)."""
        self._marked = False

    def start(self, touching: np.ndarray, timings: dict[str, float] | None) -> None:
        """Begin the phase on helper threads over every entity but `touching` (ids of live
        entities); a world too small to split is left whole for the phase's own place."""
        if self._run is not None or self._marked:
            raise SchemaError(f"phase {self.name} was started twice in one tick")
        entities = self._entities()
        slots = entities & INDEX_MASK
        named = np.zeros(int(slots.max()) + 1 if slots.shape[0] else 0, np.bool_)
        touched = np.asarray(touching, np.int64) & INDEX_MASK   # a live id is its slot's only one
        named[touched[touched < named.shape[0]]] = True
        free = np.flatnonzero(~named[slots])
        bounds = self.cores.chunks(free.shape[0]) if self.cores is not None and free.shape[0] >= self.cores.beside_rows else []
        if not bounds:
            return   # a small world: all of it in the phase's place
        self._mark_done(entities, slots, free)
        self._run = _ChunkRun(self, free, bounds, timings)
        self._run.start_helpers()

    def finish(self) -> None:
        """The main thread takes chunks of a started run until none is left, then waits for
        the helpers (a helper's error is raised here)."""
        run, self._run = self._run, None
        if run is not None:
            run.work_and_join()

    def run_rest(self, timings: dict[str, float] | None) -> None:
        """The phase over every entity not through it yet this tick, on the main thread alone:
        each system given all those rows at once, split over numba's threads in a big world
        (SystemContext.row_chunks: its prange twin wakes them for less than a helper costs)."""
        entities = self._entities()
        rest = None   # all of them, in order
        if self._marked:
            slots = entities & INDEX_MASK
            known = slots < self._done.shape[0]
            rest = np.flatnonzero(~known | (self._done[np.minimum(slots, self._done.shape[0] - 1)] != entities))
            if rest.shape[0] == 0:
                return
        shares = self.cores.shares(entities.shape[0] if rest is None else rest.shape[0]) if self.cores is not None else 0
        for ctx, rows, where in self.layout():
            at = rest if where is None else (where if rest is None else where[rest])
            ctx.row_chunks = shares
            try:
                _run_system(ctx, rows if at is None else tuple(r[at] for r in rows), timings)
            finally:
                ctx.row_chunks = 0

    def _mark_done(self, entities: np.ndarray, slots: np.ndarray, positions: np.ndarray) -> None:
        size = int(slots.max()) + 1 if slots.shape[0] else 0
        if self._done.shape[0] < size:
            self._done = np.full(size, -1, np.int64)
        else:
            self._done.fill(-1)
        self._done[slots[positions]] = entities[positions]
        self._marked = True

    def layout(self) -> list[tuple[Any, tuple[np.ndarray, ...], np.ndarray | None]]:
        """Per system: its context, its rows (one array per per_row component, in its query's
        order) and where each reference entity sits in them (None: in the same order), so a
        chunk of reference positions is the same entities for every system. Made again only
        after a structural change, and only if a query has changed."""
        if self._stamp == STRUCTURE.changes and self._layout is not None:
            return self._layout[1]
        queries = tuple(ctx.query(*ctx.system.per_row) for ctx in self.contexts)
        if self._layout is None or any(a is not b for a, b in zip(self._layout[0], queries)):
            self._layout = (queries, [(ctx, tuple(q.rows[c] for c in ctx.system.per_row), _positions_in(q, queries[0].entities))
                                      for ctx, q in zip(self.contexts, queries)])
        self._stamp = STRUCTURE.changes
        return self._layout[1]

    def _entities(self) -> np.ndarray:
        """The reference entities: the first system's query's, in its order."""
        self.layout()
        assert self._layout is not None
        entities: np.ndarray = self._layout[0][0].entities
        return entities


def _positions_in(q: Any, entities: np.ndarray) -> np.ndarray | None:
    """Where each of `entities` sits in query q (None: in the same order)."""
    if q.entities.shape == entities.shape and np.array_equal(q.entities, entities):
        return None
    slots = q.entities & INDEX_MASK
    at = np.full(int(slots.max()) + 1 if slots.shape[0] else 0, -1, np.int64)
    at[slots] = np.arange(slots.shape[0])
    found: np.ndarray = at[entities & INDEX_MASK]
    if (found < 0).any() or not np.array_equal(q.entities[found], entities):
        raise SchemaError("the systems of a per-row phase must query the same entities")
    return found


class _ChunkRun:
    """One pass of a phase beside a system over some entities: chunks taken in turn by its
    helpers and, once the system returns, the main thread (an itertools counter: taking the
    next is atomic under the interpreter lock)."""

    def __init__(self, phase: RowPhase, positions: np.ndarray, chunks: list[tuple[int, int]],
                 timings: dict[str, float] | None):
        self.phase = phase
        self.layout = phase.layout()
        self.positions = positions   # of the reference entities to run
        self.chunks = chunks         # bounds in positions
        self._next = itertools.count()
        self._timings = timings
        self._helpers: list[_Helper] = []
        self._errors: list[BaseException] = []
        self._helper_timings: list[dict[str, float]] = []
        self._switch = sys.getswitchinterval()

    def start_helpers(self) -> None:
        assert self.phase.cores is not None
        self._helpers = _borrow_helpers(self.phase.cores.threads - 1)
        if self._helpers:
            sys.setswitchinterval(self.phase.cores.handoff_seconds)
        for h in self._helpers:
            h.give(self._help)

    def work_and_join(self) -> None:
        """Take chunks on this (the main) thread until none is left, wait for the helpers,
        and raise the first error any thread met (the others stop at their next chunk)."""
        try:
            self._work(self._timings)
        except BaseException as e:
            self._errors.append(e)
        for h in self._helpers:
            h.wait()
        if self._helpers:
            sys.setswitchinterval(self._switch)
            _HELPERS_LENT.release()
        if self._timings is not None:
            for timings in self._helper_timings:
                for k, v in timings.items():
                    self._timings[k] = self._timings.get(k, 0.0) + v
        if self._errors:
            raise self._errors[0]

    def _help(self) -> None:
        timings: dict[str, float] | None = None
        if self._timings is not None:
            timings = {}
            self._helper_timings.append(timings)   # added up on the main thread, after the join
        try:
            self._work(timings)
        except BaseException as e:   # raised on the main thread, after the join
            self._errors.append(e)

    def _work(self, timings: dict[str, float] | None) -> None:
        while not self._errors:
            c = next(self._next)
            if c >= len(self.chunks):
                return
            self._through(*self.chunks[c], timings)

    def _through(self, lo: int, hi: int, timings: dict[str, float] | None) -> None:
        """Positions [lo, hi) of the run through every system, in order (each system's rows
        gathered here, on the thread that takes the chunk)."""
        for ctx, rows, where in self.layout:
            at = self.positions[lo:hi] if where is None else where[self.positions[lo:hi]]
            _run_system(ctx, tuple(r[at] for r in rows), timings)


def _run_system(ctx: Any, rows: tuple[np.ndarray, ...], timings: dict[str, float] | None) -> None:
    if timings is None:
        ctx.system.run(ctx, rows)
    else:
        t0 = time.perf_counter()
        ctx.system.run(ctx, rows)
        timings[ctx.system.name] = timings.get(ctx.system.name, 0.0) + time.perf_counter() - t0


class _Helper:
    """A helper thread, parked between runs (starting a thread took 0.3-0.7 ms here, on the
    main thread's time)."""

    def __init__(self, name: str):
        self._go, self._done = threading.Event(), threading.Event()
        self._task: Any = None
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    def alive(self) -> bool:
        return self._thread.is_alive()

    def give(self, task: Any) -> None:
        self._done.clear()
        self._task = task
        self._go.set()

    def wait(self) -> None:
        self._done.wait()

    def _loop(self) -> None:
        while True:
            self._go.wait()
            self._go.clear()
            task, self._task = self._task, None
            task()   # never raises (_ChunkRun._help keeps its error for the main thread)
            self._done.set()


_HELPERS: list[_Helper] = []   # the process's, shared by every phase: one run at a time
_HELPERS_LENT = threading.Lock()


def _borrow_helpers(count: int) -> list[_Helper]:
    """`count` parked helpers for one run (released with _HELPERS_LENT after it); none when
    another run has them (a second world stepped on another thread does without)."""
    if count < 1 or not _HELPERS_LENT.acquire(blocking=False):
        return []
    _HELPERS[:] = [h for h in _HELPERS if h.alive()]   # a forked child inherits none alive
    while len(_HELPERS) < count:
        _HELPERS.append(_Helper(f"row phase helper {len(_HELPERS)}"))
    return _HELPERS[:count]
