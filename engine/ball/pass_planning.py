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
frame (one frame per tick). The ball's centre at a contact is `ball_centre` of the hit
bone. Steps 3 and 2 run in that order, since step 2 needs P_H2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from engine.ball.ballistics import BallPhysics, fly, free_step, phi
from engine.ball.trajectory import FirstBounceMemo, Rule, SolveFailure, Status, Trajectory, solve_within
from engine.ecs.jit import kernel
from engine.motion.placement import HitWindow


@kernel
def ball_centre(contact: np.ndarray, foot_velocity: np.ndarray, radius: float) -> np.ndarray:
    """Where the ball's centre is when the hit bone touches it: one radius ahead of the bone
    along its motion, and never below one radius (a ground kick meets a ball lying on the
    ground)."""
    speed = np.sqrt(foot_velocity[0] ** 2 + foot_velocity[1] ** 2 + foot_velocity[2] ** 2)
    out = contact.copy()
    if speed > 0.0:
        out += radius * foot_velocity / speed
    out[1] = max(out[1], radius)
    return out


@kernel
def closest_candidate(contacts: np.ndarray, foot_velocities: np.ndarray, gain: float, target: np.ndarray,
                      phys: BallPhysics, dt: float, max_steps: int) -> tuple[int, int, float]:
    """(index, ticks to the closest approach, its distance) over every candidate launch
    (ties: the lower index, then the earlier tick).

    A candidate stops early once it cannot come closer: its horizontal path is a straight
    line (bounces and drag change the speed, not the direction), so once it moves away
    from the target horizontally, and cannot reach the net that could turn it back, every
    later point is farther than the horizontal distance now. And it skips, in one exact
    flight, the ticks in which it cannot come within the best distance so far
    (`ticks_out_of_reach`). The candidates are tried from the last (the fastest foot,
    usually the closest) so that distance is small early, and one whose whole path passes
    farther than it (path_miss) is not flown at all.
    """
    decay, ph = np.exp(-phys.drag * dt), phi(phys.drag, dt)
    best_i, best_step, best_d = -1, -1, np.inf
    v = np.empty(3)
    n = contacts.shape[0]
    for back in range(n):
        i = n - 1 - back
        p = ball_centre(contacts[i], foot_velocities[i], phys.radius)
        for a in range(3):
            v[a] = gain * foot_velocities[i, a]
        if path_miss(p, v, target, phys) > best_d + RAY_SLACK:
            continue   # its whole path passes farther than the best so far
        s = 1
        while s <= max_steps:
            # advance(p, v, ...) written out: this loop is hot, and array arguments cost.
            x, y, z, vx, vy, vz, clear = free_step(p[0], p[1], p[2], v[0], v[1], v[2], phys, dt, decay, ph)
            if clear:
                p[0], p[1], p[2], v[0], v[1], v[2] = x, y, z, vx, vy, vz
            else:
                fly(p, v, phys, dt, 16)
            dx, dy, dz = target[0] - p[0], target[1] - p[1], target[2] - p[2]
            d = np.sqrt(dx * dx + dy * dy + dz * dz)
            if d < best_d or (d == best_d and i < best_i):
                best_i, best_step, best_d = i, s, d
            away = v[0] * dx + v[2] * dz <= 0.0
            net_ahead = phys.net_height > 0.0 and v[0] * (phys.net_x - p[0]) > 0.0
            if away and not net_ahead and dx * dx + dz * dz >= best_d * best_d:
                break
            skip = min(ticks_out_of_reach(d - best_d, p[1], v, phys, dt), max_steps - s)
            if skip > 1:
                fly(p, v, phys, skip * dt, SKIP_EVENTS)
                s += skip
            s += 1
    return best_i, best_step, best_d


@kernel
def ticks_out_of_reach(gap: float, height: float, v: np.ndarray, phys: BallPhysics, dt: float) -> int:
    """How many ticks a ball `gap` m farther from a point than wanted surely stays farther: it
    moves at most its top speed a tick, and its speed never exceeds what its energy allows,
    sqrt(|v|^2 + 2 g (height - radius)) (drag and bounces only take energy away)."""
    top = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + 2.0 * phys.gravity * max(0.0, height - phys.radius))
    if not gap > 0.0 or top * dt <= 0.0:
        return 0
    return int(min(gap / (top * dt), 1e9))


@kernel
def path_miss(p: np.ndarray, v: np.ndarray, target: np.ndarray, phys: BallPhysics) -> float:
    """How near (m, on the ground plane) a ball at p moving at v can ever come to `target`:
    its horizontal path is a ray along (v_x, v_z) (drag and bounces change the speed, not
    the direction), or, off the net, that ray up to the net and then a ray back from it
    (only v_x turns, by net_restitution). No point of the path in space is nearer."""
    near = ray_miss(p[0], p[2], v[0], v[2], target)
    if phys.net_height > 0.0 and v[0] * (phys.net_x - p[0]) > 0.0:
        z = p[2] + (phys.net_x - p[0]) / v[0] * v[2]
        near = min(near, ray_miss(phys.net_x, z, -phys.net_restitution * v[0], v[2], target))
    return near


@kernel
def ray_miss(x: float, z: float, vx: float, vz: float, target: np.ndarray) -> float:
    """The distance on the ground plane from `target` to the ray from (x, z) along (vx, vz)."""
    dx, dz = target[0] - x, target[2] - z
    vv = vx * vx + vz * vz
    along = (dx * vx + dz * vz) / vv if vv > 0.0 else 0.0
    if along > 0.0:
        dx, dz = dx - along * vx, dz - along * vz
    return float(np.sqrt(dx * dx + dz * dz))


RAY_SLACK = 1e-9  # m: ray_miss's rounding against the flown path's, so a skipped candidate could never have won
SKIP_EVENTS = 64  # bounces and net contacts a skipped stretch may hold (a ball lies still long before)


@dataclass(frozen=True)
class ContactModel:
    """The foot-ball contact: how fast a ball leaves a foot (a resource, from the sport file)."""
    restitution: float   # e of the foot-ball impact
    foot_mass: float     # kg, the effective mass of the kicking foot
    ball_mass: float     # kg

    @property
    def gain(self) -> float:
        """Ball speed per unit of foot speed: (1 + e) M / (M + m)."""
        return (1 + self.restitution) * self.foot_mass / (self.foot_mass + self.ball_mass)


@dataclass(frozen=True)
class PassPlan:
    launch_frame: int        # F_H1: row of the passer's window the ball leaves from
    receiver_frame: int      # F_H2: row of the receiver's window that meets it
    travel_ticks: int        # T_B in ticks
    miss: float              # step 2's closest approach of the selected candidate, m
    trajectory: Trajectory


def choose(window: HitWindow, target: npt.ArrayLike, gain: float, phys: BallPhysics, dt: float,
           max_ticks: int) -> tuple[int, int, float]:
    """Steps 1-2 (or 3): the window row whose candidate passes closest to target."""
    return closest_candidate(np.ascontiguousarray(window.positions, np.float64),
                             np.ascontiguousarray(window.velocities, np.float64), float(gain),
                             np.asarray(target, np.float64), phys, float(dt), int(max_ticks))


def plan_pass(passer: HitWindow, receiver: HitWindow, next_target: npt.ArrayLike, gain: float, phys: BallPhysics, dt: float,
              bounces: int, max_speed: float, min_ticks: int, max_ticks: int,
              rule: Rule = Rule.BOUNCE_FRACTION, fraction: float = 0.5,
              apex: tuple[float, float] = (-np.inf, np.inf), receiver_row: int | None = None,
              memo: FirstBounceMemo | None = None) -> PassPlan | SolveFailure:
    """Table 1 for one pass; a SolveFailure when no flight meets it within the limits (its
    time within [min_ticks, max_ticks], its apex within `apex`). `receiver_row`: step 3's
    F_H2 where the caller has chosen it already (else it is chosen here, over max_ticks).
    `memo`: step 4's first-bounce times kept across requests (solve_nearest_time's)."""
    f_h2 = choose(receiver, next_target, gain, phys, dt, max_ticks)[0] if receiver_row is None else receiver_row  # step 3
    p_h2 = ball_centre(receiver.positions[f_h2], receiver.velocities[f_h2], phys.radius)
    f_h1, ticks, miss = choose(passer, p_h2, gain, phys, dt, max_ticks)            # steps 1-2
    p_h1 = ball_centre(passer.positions[f_h1], passer.velocities[f_h1], phys.radius)
    found = solve_nearest_time(p_h1, p_h2, ticks, min_ticks, max_ticks, dt, bounces, phys, max_speed, rule,
                               fraction, passer.velocities[f_h1], apex, memo=memo)  # step 4
    if isinstance(found, SolveFailure):
        return found
    return PassPlan(int(f_h1), int(f_h2), found[0], float(miss), found[1])


@dataclass(frozen=True)
class SolvedTimes:
    """The exact solves (solve_within) of one request (launch, target and limits fixed) by
    flight time in ticks, for searches that try several preferred times of it: a time
    solved once is not solved again. status -1: not solved yet."""
    status: np.ndarray   # (ticks + 1,) int64
    v0: np.ndarray       # (ticks + 1, 3)
    t1: np.ndarray       # (ticks + 1,)

    @classmethod
    def up_to(cls, max_ticks: int) -> SolvedTimes:
        n = max(int(max_ticks), 0) + 1
        return cls(np.full(n, -1, np.int64), np.empty((n, 3)), np.empty(n))   # (read only where solved)


def solve_nearest_time(p0: npt.ArrayLike, target: npt.ArrayLike, preferred: int, min_ticks: int, max_ticks: int,
                       dt: float, bounces: int, phys: BallPhysics, max_speed: float, rule: Rule, fraction: float,
                       direction: npt.ArrayLike, apex: tuple[float, float] = (-np.inf, np.inf),
                       solved: SolvedTimes | None = None,
                       memo: FirstBounceMemo | None = None) -> tuple[int, Trajectory] | SolveFailure:
    """(ticks, Trajectory) for a flight time near `preferred` ticks that can be met, within
    [min_ticks, max_ticks] and peaking within `apex` (m); else the first SolveFailure met.

    The times that can be met form runs; a coarse scan outwards (every COARSE ticks) finds
    the first one, and the ticks between it and the last coarse miss are then tried from the
    preferred side, so the answer is within one tick of the nearest feasible time in almost
    every case, at a tenth of the solves of a tick-by-tick search. The search runs in one
    numba call (a pass plan tries twenty-odd times). `solved`: the same request's solves
    so far (SolvedTimes.up_to(max_ticks)), for a caller that asks again with another
    preferred time; the answer is the same with or without. `memo`: first-bounce times kept
    across requests (FirstBounceMemo, one slot per flight time), the same answer again.
    """
    return FlightRequest.of(p0, target, min_ticks, max_ticks, dt, bounces, phys, max_speed, rule, fraction, direction,
                            apex, solved, memo).solve(preferred)


@dataclass(frozen=True)
class FlightRequest:
    """Step 4 for one launch and target, its limits fixed (solve_nearest_time's arguments but
    the preferred time), asked at one preferred time or several: in Python (`solve`) or,
    as `args`, by a kernel (`nearest_time`)."""
    args: tuple[Any, ...]   # nearest_time's `request`: (p0, target, min_ticks, max_ticks, dt, bounces, phys,
    #   max_speed, rule, fraction, direction, min_apex, max_apex, SolvedTimes' arrays, FirstBounceMemo.arrays or None)

    @classmethod
    def of(cls, p0: npt.ArrayLike, target: npt.ArrayLike, min_ticks: int, max_ticks: int, dt: float, bounces: int,
           phys: BallPhysics, max_speed: float, rule: Rule, fraction: float, direction: npt.ArrayLike,
           apex: tuple[float, float] = (-np.inf, np.inf), solved: SolvedTimes | None = None,
           memo: FirstBounceMemo | None = None) -> FlightRequest:
        solved = SolvedTimes.up_to(max_ticks) if solved is None else solved
        return cls((np.asarray(p0, np.float64), np.asarray(target, np.float64), int(min_ticks), int(max_ticks),
                    float(dt), int(bounces), phys, float(max_speed), int(rule), float(fraction),
                    np.asarray(direction, np.float64), float(apex[0]), float(apex[1]), solved.status, solved.v0,
                    solved.t1, None if memo is None else memo.arrays))

    def solve(self, preferred: int) -> tuple[int, Trajectory] | SolveFailure:
        """(ticks, Trajectory) for the flight time nearest `preferred` that can be met, or the failure."""
        status, ticks, v0, t1 = nearest_time(self.args, int(preferred))
        if status != Status.OK:
            return SolveFailure(Status(status))
        return ticks, self.trajectory(ticks, v0, t1)

    def trajectory(self, ticks: int, v0: np.ndarray, t1: float) -> Trajectory:
        """The flight nearest_time found: `ticks` long, leaving at v0, first bouncing at t1."""
        p0, target, dt, bounces = self.args[0], self.args[1], self.args[4], self.args[5]
        return Trajectory(p0, v0, target, ticks * dt, bounces, t1)


@kernel
def nearest_time(request: tuple[Any, ...], preferred: int) -> tuple[int, int, np.ndarray, float]:
    """solve_nearest_time's search for FlightRequest.args: (status, ticks, v0, first bounce time)."""
    (p0, target, low, high, dt, bounces, phys, max_speed, rule, fraction, direction, min_apex, max_apex, known,
     known_v0, known_t1, memo) = request
    if low > high:
        return Status.BAD_TIME, preferred, np.zeros(3), -1.0
    start = min(max(preferred, low), high)
    return _nearest(p0, target, start, low, high, dt, bounces, phys, max_speed, rule, fraction, direction, min_apex,
                    max_apex, COARSE, known, known_v0, known_t1, memo)


@kernel
def _solved(p0: np.ndarray, target: np.ndarray, ticks: int, dt: float, bounces: int, phys: BallPhysics,
            max_speed: float, rule: int, fraction: float, direction: np.ndarray, min_apex: float, max_apex: float,
            known: np.ndarray, known_v0: np.ndarray, known_t1: np.ndarray,
            memo: tuple[np.ndarray, np.ndarray, np.ndarray] | None) -> tuple[int, np.ndarray, float]:
    """solve_within for a flight of `ticks`, solved once (SolvedTimes' arrays): (its Status, v0, t1).
    memo: FirstBounceMemo.arrays or None, its slot the ticks."""
    if known[ticks] < 0:
        status, v0, t1 = solve_within(p0, target, ticks * dt, bounces, phys, max_speed, rule, fraction, direction,
                                      min_apex, max_apex, memo, ticks)
        known[ticks], known_v0[ticks], known_t1[ticks] = status, v0, t1
    return known[ticks], known_v0[ticks].copy(), known_t1[ticks]


@kernel
def _nearest(p0: np.ndarray, target: np.ndarray, start: int, low: int, high: int, dt: float, bounces: int,
             phys: BallPhysics, max_speed: float, rule: int, fraction: float, direction: np.ndarray,
             min_apex: float, max_apex: float, coarse: int, known: np.ndarray, known_v0: np.ndarray,
             known_t1: np.ndarray,
             memo: tuple[np.ndarray, np.ndarray, np.ndarray] | None) -> tuple[int, int, np.ndarray, float]:
    """(status, ticks, v0, first bounce time) of solve_nearest_time's search: start, then
    start + k, start - k for k = coarse, 2 coarse, ... within [low, high]."""
    failure: int = Status.OK
    k = 0
    while k < high - low + coarse:
        for side in range(2):
            if k == 0 and side == 1:
                break
            ticks = start + k if side == 0 else start - k
            if ticks < low or ticks > high:
                continue
            status, v0, t1 = _solved(p0, target, ticks, dt, bounces, phys, max_speed, rule, fraction, direction,
                                     min_apex, max_apex, known, known_v0, known_t1, memo)
            if status != Status.OK:
                if failure == Status.OK:
                    failure = status
                if status == Status.BELOW_GROUND or status == Status.NOT_FINITE:  # no other time can help
                    return status, ticks, v0, t1
                continue
            if k > coarse:  # refine between the last miss on this side and the hit
                step = 1 if side == 0 else -1
                for t in range(ticks - step * (coarse - 1), ticks, step):
                    s2, v2, t2 = _solved(p0, target, t, dt, bounces, phys, max_speed, rule, fraction, direction,
                                         min_apex, max_apex, known, known_v0, known_t1, memo)
                    if s2 == Status.OK:
                        return Status.OK, t, v2, t2
            return Status.OK, ticks, v0, t1
        k += coarse
    return (failure if failure != Status.OK else Status.BAD_TIME), start, np.zeros(3), -1.0


COARSE = 6  # ticks between the flight times tried first
