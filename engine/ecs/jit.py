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


def parallel_kernel(fn: F) -> F:
    """A kernel whose prange loops run on every core: for building tables, never inside a tick."""
    return cast(F, numba.njit(cache=True, parallel=True)(fn))
