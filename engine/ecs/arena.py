"""Columns as contiguous blocks of one byte arena, so a whole set of columns is saved and
restored as one copy (a store's, an event buffer's: a rollback saves every tick).

A layout is the columns' (name, dtype, per-row shape) in order; each block starts on a
16-byte boundary, so every column is an aligned, C-contiguous array a kernel takes as is.
"""

from __future__ import annotations

import numpy as np

Layout = list[tuple[str, np.dtype, tuple[int, ...]]]
_ALIGN = 16


def _blocks(layout: Layout, capacity: int) -> tuple[list[tuple[int, int]], int]:
    """Each column's (first byte, byte count) for `capacity` rows, and the arena's size."""
    blocks, at = [], 0
    for _, dtype, shape in layout:
        at = -(-at // _ALIGN) * _ALIGN
        n = capacity * int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
        blocks.append((at, n))
        at += n
    return blocks, at


def arena_bytes(layout: Layout, capacity: int) -> int:
    return _blocks(layout, capacity)[1]


def arena_views(arena: np.ndarray, layout: Layout, capacity: int) -> dict[str, np.ndarray]:
    """Each column of `layout` as a (capacity, *shape) view of `arena`."""
    blocks, _ = _blocks(layout, capacity)
    return {name: arena[at:at + n].view(dtype).reshape((capacity,) + shape)
            for (name, dtype, shape), (at, n) in zip(layout, blocks)}
