"""The one way simulation code is compiled: numba's njit, cached on disk, never fastmath (a
kernel must round the same way on every machine and every run), typed so mypy sees the
function it wraps. And when a per-row system's kernel runs on every core (Cores)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any, TypeVar, cast

import numba

F = TypeVar("F", bound=Callable[..., Any])


def kernel(fn: F) -> F:
    """A numba kernel: `@kernel` over a module-level function."""
    return cast(F, numba.njit(cache=True)(fn))


def parallel_kernel(fn: F) -> F:
    """A kernel whose prange loops run on every core: for building tables, and inside a tick
    only as a per-row kernel's twin over chunks of its rows (on_cores)."""
    return cast(F, numba.njit(cache=True, parallel=True)(fn))


@dataclass(frozen=True)
class Cores:
    """A resource (data/engine.toml [cores]): from how many rows a per-row system runs its
    kernel on every core, as prange over chunks of the rows (Bevy's par_iter). Each row's
    work reads the shared tables and writes only that row, so the state is the same on any
    number of cores; below parallel_rows, waking the threads costs more than they save."""
    parallel_rows: int
    chunks_per_thread: int   # more chunks than threads, so one slow chunk does not leave a core idle

    def chunks(self, rows: int) -> int:
        """How many chunks `rows` rows are split into: 0 (serially) below parallel_rows."""
        return 0 if rows < self.parallel_rows else numba.get_num_threads() * self.chunks_per_thread


def on_cores(cores: Cores, rows: int, serial: partial[Any], in_chunks: Callable[..., Any]) -> Callable[..., Any]:
    """`serial` (a per-row kernel with its arguments bound) when `rows` is below
    cores.parallel_rows, else its twin `in_chunks` with the chunk count and the same
    arguments: in_chunks(chunks, *serial's arguments, *the call's)."""
    chunks = cores.chunks(rows)
    return partial(in_chunks, chunks, *serial.args) if chunks else serial


@kernel
def chunk(c: int, chunks: int, rows: int) -> tuple[int, int]:
    """Rows [lo, hi) of chunk c of `chunks` over `rows` rows, for an in_chunks twin's prange."""
    return c * rows // chunks, (c + 1) * rows // chunks
