"""The one way simulation code is compiled: numba's njit, cached on disk, never fastmath (a
kernel must round the same way on every machine and every run), typed so mypy sees the
function it wraps."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

F = TypeVar("F", bound=Callable[..., Any])


def kernel(fn: F) -> F:
    """A numba kernel: `@kernel` over a module-level function."""
    return cast(F, numba.njit(cache=True)(fn))


def row_kernel(fn: F) -> F:
    """A per-row system's kernel (the one its system calls): it releases Python's lock, so a
    per-row phase's helper threads run it on other cores while the main thread runs Python
    (engine.ecs.row_phase). Only these: a kernel the main thread calls while helpers run
    would wait for the lock back on every return."""
    return cast(F, numba.njit(cache=True, nogil=True)(fn))


def parallel_kernel(fn: F) -> F:
    """A kernel whose prange loops run on every core: for building tables, never inside a
    tick (a per-row phase spreads a tick's work over the cores: engine.ecs.row_phase)."""
    return cast(F, numba.njit(cache=True, parallel=True)(fn))


@kernel
def chunk(c: int, chunks: int, rows: int) -> tuple[int, int]:
    """Rows [lo, hi) of share c of `chunks` equal shares of `rows` rows, for a prange twin."""
    return c * rows // chunks, (c + 1) * rows // chunks
