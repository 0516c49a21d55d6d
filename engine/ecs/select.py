"""Which rows of a query hold a value: a kernel, since the numpy spelling (a gather, a
comparison and flatnonzero) costs a few microseconds on the handful of rows a tick
usually has, in systems that run every tick and mostly find nothing."""

import numpy as np

from engine.ecs.jit import kernel


@kernel
def positions_equal(rows: np.ndarray, column: np.ndarray, value: int) -> np.ndarray:
    """The positions i, ascending, at which column[rows[i]] == value."""
    n = 0
    for i in range(rows.shape[0]):
        if column[rows[i]] == value:
            n += 1
    out = np.empty(n, np.int64)
    n = 0
    for i in range(rows.shape[0]):
        if column[rows[i]] == value:
            out[n] = i
            n += 1
    return out
