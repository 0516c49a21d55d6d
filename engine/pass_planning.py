"""Pass planning, the paper's Table 1.

    1. Every frame of the passer's hittable section S_B is a candidate launch: the hit
       bone's position is the contact point and the contact model turns the hit bone's
       velocity into a launch velocity (ball speed = gain x foot speed). Each candidate is
       flown (the paper's black curves).
    2. The candidate passing closest to the receiver's hit position fixes (P_H1, F_H1).
    3. The same for the receiver's S_B towards the next receiver fixes (P_H2, F_H2).
    4. The exact flight from P_H1 to P_H2 with the bounce count is solved; the travel
       time T_B is the selected candidate's time of closest approach, in whole ticks.
    5. The receiver's motion is scheduled so its F_H2 comes when the ball arrives
       (the caller does this with `receiver_frame` and `travel_ticks`).

A hit window is the hit bone's world positions and velocities over an S_B, one row per
frame (one frame per tick). Steps 3 and 2 run in that order, since step 2 needs P_H2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .ballistics import BallPhysics, phi, step_once
from .trajectory import Rule, SolveFailure, Status, Trajectory, solve


@numba.njit(cache=True)
def closest_candidate(contacts, foot_velocities, gain, target, phys, dt, max_steps):
    """(index, ticks to the closest approach, its distance) over every candidate launch."""
    decay, ph = np.exp(-phys.drag * dt), phi(phys.drag, dt)
    best_i, best_step, best_d = -1, -1, np.inf
    p = np.empty(3)
    v = np.empty(3)
    for i in range(contacts.shape[0]):
        for a in range(3):
            p[a] = contacts[i, a]
            v[a] = gain * foot_velocities[i, a]
        reach = np.sqrt((target[0] - p[0]) ** 2 + (target[2] - p[2]) ** 2) + 1.0
        x0, z0 = p[0], p[2]
        for s in range(1, max_steps + 1):
            step_once(p, v, phys, dt, decay, ph)
            d = np.sqrt((p[0] - target[0]) ** 2 + (p[1] - target[1]) ** 2 + (p[2] - target[2]) ** 2)
            if d < best_d:
                best_i, best_step, best_d = i, s, d
            if (p[0] - x0) ** 2 + (p[2] - z0) ** 2 > reach * reach:
                break  # past the target: it cannot come closer
    return best_i, best_step, best_d


@dataclass(frozen=True)
class HitWindow:
    """A hit bone over one S_B, in world coordinates: rows are frames, one per tick."""
    positions: np.ndarray   # (n, 3) m
    velocities: np.ndarray  # (n, 3) m/s


@dataclass(frozen=True)
class PassPlan:
    launch_frame: int        # F_H1: row of the passer's window the ball leaves from
    receiver_frame: int      # F_H2: row of the receiver's window that meets it
    travel_ticks: int        # T_B in ticks
    miss: float              # step 2's closest approach of the selected candidate, m
    trajectory: Trajectory


def choose(window: HitWindow, target, gain, phys, dt, max_ticks) -> tuple[int, int, float]:
    """Steps 1-2 (or 3): the window row whose candidate passes closest to target."""
    return closest_candidate(np.ascontiguousarray(window.positions, np.float64),
                             np.ascontiguousarray(window.velocities, np.float64), float(gain),
                             np.asarray(target, np.float64), phys, float(dt), int(max_ticks))


def plan_pass(passer: HitWindow, receiver: HitWindow, next_target, gain: float, phys: BallPhysics, dt: float,
              bounces: int, max_speed: float, min_ticks: int, max_ticks: int,
              rule: Rule = Rule.BOUNCE_FRACTION, fraction: float = 0.5) -> PassPlan | SolveFailure:
    """Table 1 for one pass; a SolveFailure when no flight meets it within the limits."""
    f_h2, _, _ = choose(receiver, next_target, gain, phys, dt, max_ticks)          # step 3
    p_h2 = receiver.positions[f_h2]
    f_h1, ticks, miss = choose(passer, p_h2, gain, phys, dt, max_ticks)            # steps 1-2
    p_h1 = passer.positions[f_h1]
    direction = passer.velocities[f_h1]
    preferred = int(np.clip(ticks, min_ticks, max_ticks))
    failure = None
    # Step 4 at the closest approach's time; if that cannot be met, the nearest time that can.
    for offset in _outwards(preferred, min_ticks, max_ticks):
        result = solve(p_h1, p_h2, offset * dt, bounces, phys, max_speed, rule, fraction, direction)
        if isinstance(result, Trajectory):
            return PassPlan(int(f_h1), int(f_h2), offset, float(miss), result)
        failure = failure or result
        if result.status in (Status.BELOW_GROUND, Status.NOT_FINITE):
            return result
    return failure or SolveFailure(Status.BAD_TIME)


def _outwards(start: int, low: int, high: int):
    """start, start+1, start-1, start+2, ... within [low, high]."""
    yield start
    for d in range(1, high - low + 1):
        if start + d <= high:
            yield start + d
        if start - d >= low:
            yield start - d
