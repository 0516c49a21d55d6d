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

from .kinematics import central_velocity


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
def two_bone(hip, knee, ankle, goal, forward, max_reach):
    """(knee, ankle) moved so the ankle is at `goal` (or as near as max_reach lets it),
    thigh and shin lengths kept, the knee bent the way it was (towards `forward`, the
    foot's direction, when the leg is nearly straight, so a knee never flips)."""
    l1 = np.sqrt(np.sum((knee - hip) ** 2))
    l2 = np.sqrt(np.sum((ankle - knee) ** 2))
    to = goal - hip
    d = np.sqrt(np.sum(to ** 2))
    if d < 1e-9 or l1 < 1e-9 or l2 < 1e-9:
        return knee.copy(), ankle.copy()
    u = to / d
    d = min(max(d, abs(l1 - l2) + 1e-6), max_reach * (l1 + l2))
    pole = knee - 0.5 * (hip + ankle) + 0.05 * l1 * forward
    bend = pole - np.sum(pole * u) * u
    nb = np.sqrt(np.sum(bend ** 2))
    if nb < 1e-9:
        return knee.copy(), ankle.copy()
    bend = bend / nb
    cos_a = min(1.0, max(-1.0, (l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d)))
    new_knee = hip + l1 * (cos_a * u + np.sqrt(1.0 - cos_a * cos_a) * bend)
    return new_knee, hip + d * u
