"""Placing a clip in the world: the yaw and root placement every user of the database shares.

A database frame's joints p are drawn at R(yaw) (p - pivot) + anchor, where R(yaw) turns
about the vertical (Y up) by `yaw` degrees from +Z towards +X:

    x' =  cos(yaw) x + sin(yaw) z
    z' = -sin(yaw) x + cos(yaw) z

Headings are degrees from +Z towards +X; differences of headings are wrapped to
[-180, 180). The planner, the motion kernel and the exported scene all place frames
through these functions, so a planned hit meets the ball where it was planned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.ecs.jit import kernel


@kernel
def wrap_degrees(degrees):
    """An angle (or angle difference) in degrees, wrapped to [-180, 180)."""
    return (degrees + 180.0) % 360.0 - 180.0


def yaw_degrees(facing: np.ndarray) -> np.ndarray:
    """Heading of a ground facing (..., 2) = (x, z), in degrees from +Z towards +X."""
    return np.rad2deg(np.arctan2(facing[..., 0], facing[..., 1]))


@kernel
def heading_of(facings, frame):
    """A frame's own heading in its clip, degrees (yaw_degrees of one row, for kernels)."""
    return np.rad2deg(np.arctan2(facings[frame, 0], facings[frame, 1]))


@kernel
def turn_xz(x, z, c, s):
    """(x, z) on the ground plane turned by R(yaw) about the vertical, c and s its cosine and
    sine: R(yaw) takes +Z towards +X. The one rotation every placement uses."""
    return c * x + s * z, -s * x + c * z


@kernel
def turned_vectors(d, c, s):
    """Vectors (n, 3) turned by R(yaw), c and s its cosine and sine; heights kept."""
    out = np.empty((d.shape[0], 3))
    for i in range(d.shape[0]):
        out[i, 0], out[i, 2] = turn_xz(d[i, 0], d[i, 2], c, s)
        out[i, 1] = d[i, 1]
    return out


@kernel
def on_ground_point(pos, root_x, root_z, c, s, stand_x, stand_z):
    """Positions (n, 3) turned by R(yaw) (c, s) about the ground point (root_x, root_z) and
    moved so that point is on (stand_x, stand_z): a clip placed by its root's ground point."""
    out = np.empty((pos.shape[0], 3))
    for i in range(pos.shape[0]):
        x, z = turn_xz(pos[i, 0] - root_x, pos[i, 2] - root_z, c, s)
        out[i, 0] = x + stand_x
        out[i, 1] = (pos[i, 1] - 0.0) + 0.0   # (as the arrays' sums: a -0.0 height comes out 0.0)
        out[i, 2] = z + stand_z
    return out


@kernel
def place(positions, frame, yaw, pivot, anchor, out):
    """out[j] = R(yaw) (positions[frame, j] - pivot) + anchor, for every joint."""
    c, s = np.cos(np.deg2rad(yaw)), np.sin(np.deg2rad(yaw))
    for j in range(positions.shape[1]):
        x, z = turn_xz(positions[frame, j, 0] - pivot[0], positions[frame, j, 2] - pivot[2], c, s)
        out[j, 0] = x + anchor[0]
        out[j, 1] = positions[frame, j, 1] - pivot[1] + anchor[1]
        out[j, 2] = z + anchor[2]


@kernel
def root_at(positions, frame, yaw, pivot, anchor, root):
    """Where a frame's root is drawn under a placement: (x, z)."""
    c, s = np.cos(np.deg2rad(yaw)), np.sin(np.deg2rad(yaw))
    x, z = turn_xz(positions[frame, root, 0] - pivot[0], positions[frame, root, 2] - pivot[2], c, s)
    return x + anchor[0], z + anchor[2]


@dataclass(frozen=True)
class HitWindow:
    """A hit bone over one S_B, in world coordinates: rows are frames, one per tick."""
    positions: np.ndarray   # (n, 3) m
    velocities: np.ndarray  # (n, 3) m/s
