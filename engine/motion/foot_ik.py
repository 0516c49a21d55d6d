"""Foot locking: a planted foot stays where it was planted while the body is steered, and
the leg bends to keep it there (two-bone IK on positions), as in Holden's Motion-Matching
controller. A foot is planted where the clip itself has it still and low.

    planted    the clip's toe below contact_height and slower than contact_speed
    lock       on planting, the toe's drawn position is kept; the lock's weight rises
               to 1 over blend_seconds, and falls to 0 over the same when the clip lifts it
    IK         the ankle is put where the locked toe needs it; the knee bends in its own
               plane to reach (thigh and shin keep their lengths); beyond max_reach of
               the leg's length the lock gives way and follows the foot
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from engine.motion.kinematics import central_velocity


@dataclass(frozen=True)
class FootLockParams:
    legs: tuple[tuple[str, str, str, str], ...]   # per foot: hip, knee, ankle, toe joint names
    contact_height: float                         # m
    contact_speed: float                          # m/s
    blend_seconds: float
    max_reach: float                              # share of thigh + shin the leg may stretch to
    max_slip: float                               # m: a lock this far from the played foot is dragged


def planted_frames(positions: np.ndarray, toe: int, fps: float, height: float, speed: float) -> np.ndarray:
    """(frames,) bool: the database's toe is planted (per frame of the concatenated clips;
    speeds across a clip boundary are one frame wrong at worst)."""
    pos = np.ascontiguousarray(positions[:, toe])
    v = np.linalg.norm(central_velocity(pos, fps)[:, [0, 2]], axis=1)
    return (pos[:, 1] < height) & (v < speed)


@numba.njit(cache=True)
def two_bone(pose, hip, knee, ankle, gx, gy, gz, fx, fz, max_reach):
    """Bend the leg of `pose` (joint rows hip, knee, ankle) so the ankle goes to (gx, gy, gz),
    or as near as max_reach lets it: thigh and shin keep their lengths, the knee bends the
    way it was (towards the foot's direction (fx, 0, fz) when the leg is nearly straight,
    so a knee never flips). Moves the knee in place; returns the ankle's move.
    Scalar arithmetic only: it runs for every planted foot of every player each tick."""
    hx, hy, hz = pose[hip, 0], pose[hip, 1], pose[hip, 2]
    kx, ky, kz = pose[knee, 0], pose[knee, 1], pose[knee, 2]
    ax, ay, az = pose[ankle, 0], pose[ankle, 1], pose[ankle, 2]
    l1 = np.sqrt((kx - hx) ** 2 + (ky - hy) ** 2 + (kz - hz) ** 2)
    l2 = np.sqrt((ax - kx) ** 2 + (ay - ky) ** 2 + (az - kz) ** 2)
    tx, ty, tz = gx - hx, gy - hy, gz - hz
    d = np.sqrt(tx * tx + ty * ty + tz * tz)
    if d < 1e-9 or l1 < 1e-9 or l2 < 1e-9:
        return 0.0, 0.0, 0.0
    ux, uy, uz = tx / d, ty / d, tz / d
    d = min(max(d, abs(l1 - l2) + 1e-6), max_reach * (l1 + l2))
    px = kx - 0.5 * (hx + ax) + 0.05 * l1 * fx          # the pole: where the knee points
    py = ky - 0.5 * (hy + ay)
    pz = kz - 0.5 * (hz + az) + 0.05 * l1 * fz
    along = px * ux + py * uy + pz * uz
    bx, by, bz = px - along * ux, py - along * uy, pz - along * uz
    nb = np.sqrt(bx * bx + by * by + bz * bz)
    if nb < 1e-9:
        return 0.0, 0.0, 0.0
    bx, by, bz = bx / nb, by / nb, bz / nb
    c = min(1.0, max(-1.0, (l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d)))
    sn = np.sqrt(1.0 - c * c)
    pose[knee, 0] = hx + l1 * (c * ux + sn * bx)
    pose[knee, 1] = hy + l1 * (c * uy + sn * by)
    pose[knee, 2] = hz + l1 * (c * uz + sn * bz)
    return hx + d * ux - ax, hy + d * uy - ay, hz + d * uz - az
