"""3x3 rotations and products, written out for numba (its @ would need scipy's BLAS and is
slower at 3x3). Shared by the kinematics, the ball's Jacobians and the IMU's attitude."""

from __future__ import annotations

import numpy as np

from engine.ecs.jit import kernel


@kernel
def axis_rotation(axis: int, degrees: float) -> np.ndarray:
    r = np.eye(3)
    a = np.deg2rad(degrees)
    c, s = np.cos(a), np.sin(a)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    r[i, i] = c
    r[i, j] = -s
    r[j, i] = s
    r[j, j] = c
    return r


@kernel
def matmul3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3x3 product written out (numba's @ would need scipy's BLAS, and is slower at 3x3)."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
    return out


@kernel
def matvec3(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    out = np.empty(3)
    for i in range(3):
        out[i] = a[i, 0] * v[0] + a[i, 1] * v[1] + a[i, 2] * v[2]
    return out


def rotations_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, 3, 3) least rotations turning directions a (n, 3) onto b (n, 3); opposite
    directions turn half a turn about an axis square to a."""
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.maximum(np.linalg.norm(b, axis=1, keepdims=True), 1e-12)
    v = np.cross(a, b)
    c = np.einsum("ni,ni->n", a, b)
    vx = np.zeros((a.shape[0], 3, 3))
    vx[:, 0, 1], vx[:, 0, 2], vx[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    vx[:, 1, 0], vx[:, 2, 0], vx[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    out = np.eye(3)[None] + vx + vx @ vx / np.maximum(1.0 + c, 1e-9)[:, None, None]
    for k in np.flatnonzero(c < -1.0 + 1e-9):
        axis = np.cross(a[k], [1.0, 0.0, 0.0] if abs(a[k, 0]) < 0.9 else [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        out[k] = 2.0 * np.outer(axis, axis) - np.eye(3)
    rotations: np.ndarray = out
    return rotations
