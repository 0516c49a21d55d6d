"""Exact flight of a ball under gravity and linear air resistance, with ground bounces.

Between contacts  dv/dt = g - k v  (g = (0, -gravity, 0)), solved in closed form:
    v(t) = v_inf + (v0 - v_inf) e^{-kt}
    p(t) = p0 + v_inf t + (v0 - v_inf) phi(t),   phi(t) = (1 - e^{-kt}) / k   (= t when k = 0)
with v_inf = g / k the terminal velocity. A bounce happens when the ball's centre is one
radius above the ground (y = radius) moving down: the normal velocity becomes -e v_y and
the tangential velocity keeps the share `tangential_keep` (1 - friction). The net is the
vertical plane x = net_x up to net_height; a ball whose centre crosses it lower than
net_height + radius hits it and bounces back with `net_restitution`.

Every function here is a numba kernel over plain floats, so the stepper, the planner and
the reference solver share one definition of the motion.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from engine.ecs.jit import kernel

NO_LOG = np.zeros((0, 4))  # the default `log` of fly: record nothing
# A bounce leaving the ground slower than this ends the bouncing: the ball rolls. It is a
# numerical floor (a 1 cm/s hop rises 5 micrometres), not a property of a ball.
REST_SPEED = 0.01


class BallPhysics(NamedTuple):
    gravity: float          # m/s^2
    drag: float             # k, 1/s
    restitution: float      # e, ground
    tangential_keep: float  # share of tangential speed kept by a bounce (1 - friction)
    radius: float           # m
    net_x: float            # the net's plane
    net_height: float       # m; 0 = no net
    net_restitution: float


@kernel
def phi(k: float, t: float) -> float:
    """(1 - e^{-kt}) / k, and its k -> 0 limit t, without cancellation."""
    if k == 0.0:
        return t
    return float(-np.expm1(-k * t) / k)


@kernel
def axis_step(p0: float, v0: float, accel: float, k: float, t: float, decay: float, ph: float) -> tuple[float, float]:
    """One axis after t seconds under constant acceleration `accel` and drag k, given
    decay = e^{-kt} and ph = phi(k, t) (a stepper computes those once per tick)."""
    if k == 0.0:
        return p0 + v0 * t + 0.5 * accel * t * t, v0 + accel * t
    v_inf = accel / k
    return p0 + v_inf * t + (v0 - v_inf) * ph, v_inf + (v0 - v_inf) * decay


@kernel
def fly_axis(p0: float, v0: float, accel: float, k: float, t: float) -> tuple[float, float]:
    """One axis after t seconds (no contacts)."""
    return axis_step(p0, v0, accel, k, t, np.exp(-k * t), phi(k, t))


@kernel
def fly_y(y0: float, vy0: float, phys: BallPhysics, t: float) -> tuple[float, float]:
    return fly_axis(y0, vy0, -phys.gravity, phys.drag, t)


@kernel
def fly_flat(x0: float, vx0: float, k: float, t: float) -> tuple[float, float]:
    """A horizontal axis: drag only."""
    return fly_axis(x0, vx0, 0.0, k, t)


@kernel
def apex_time(vy0: float, phys: BallPhysics) -> float:
    """When the vertical velocity reaches zero (vy0 > 0): log1p(k vy0 / g) / k."""
    if phys.drag == 0.0:
        return vy0 / phys.gravity
    return float(np.log1p(phys.drag * vy0 / phys.gravity) / phys.drag)


@kernel
def time_to_height(y0: float, vy0: float, phys: BallPhysics, height: float, t_max: float) -> float:
    """First time in [0, t_max] at which the ball's centre comes down to `height`; -1 if none.

    The height is concave in t, so from y0 >= height it crosses `height` downwards at most
    once, after the apex: bracket [apex, t_max], then Newton from t_max (monotone on a
    concave falling curve) guarded by bisection.
    """
    if y0 <= height and vy0 <= 0.0:
        return 0.0
    y_end, _ = fly_y(y0, vy0, phys, t_max)
    if y_end > height:
        return -1.0
    lo = min(apex_time(vy0, phys), t_max) if vy0 > 0.0 else 0.0
    hi = t_max
    t = hi
    for _ in range(100):
        y, vy = fly_y(y0, vy0, phys, t)
        f = y - height
        if f > 0.0:
            lo = t
        else:
            hi = t
        if abs(f) < 1e-13 or hi - lo < 1e-15:
            return t
        newton = t - f / vy if vy < 0.0 else -1.0
        t = newton if lo < newton < hi else 0.5 * (lo + hi)
    return t


@kernel
def fly(p: np.ndarray, v: np.ndarray, phys: BallPhysics, t: float, max_events: int, log: np.ndarray = NO_LOG) -> tuple[int, int]:
    """Advance one ball (p, v: length-3 arrays, updated in place) by t seconds exactly,
    resolving every ground bounce and net contact inside. Returns (bounces, net contacts).
    `log`, if it has rows, receives (time, x, y, z) of each ground bounce in order.

    The per-tick stepper and the planner's checks both call this, so a planned flight
    and a stepped one are the same motion.
    """
    left = t
    bounces = 0
    net_hits = 0
    for _ in range(max_events):
        if p[1] <= phys.radius and abs(v[1]) < REST_SPEED:
            _roll(p, v, phys, left)
            return bounces, net_hits
        t_ground = time_to_height(p[1], v[1], phys, phys.radius, left)
        t_net = net_time(p, v, phys, left)
        if t_ground < 0.0 and t_net < 0.0:
            _advance(p, v, phys, left)
            return bounces, net_hits
        if t_net >= 0.0 and (t_ground < 0.0 or t_net < t_ground):
            _advance(p, v, phys, t_net)
            p[0] = phys.net_x
            v[0] = -phys.net_restitution * v[0]
            net_hits += 1
            left -= t_net
            continue
        _advance(p, v, phys, t_ground)
        p[1] = phys.radius
        if bounces < log.shape[0]:
            log[bounces, 0] = t - left + t_ground
            log[bounces, 1:] = p
        v[1] = -phys.restitution * v[1]
        v[0] *= phys.tangential_keep
        v[2] *= phys.tangential_keep
        bounces += 1
        left -= t_ground
        if left <= 0.0:
            return bounces, net_hits
    _roll(p, v, phys, left)  # more contacts than resolved in one call: it lies on the ground
    return bounces, net_hits


@kernel
def _roll(p: np.ndarray, v: np.ndarray, phys: BallPhysics, t: float) -> None:
    """On the ground: no vertical motion, drag on the horizontal."""
    p[1] = phys.radius
    v[1] = 0.0
    p[0], v[0] = fly_flat(p[0], v[0], phys.drag, t)
    p[2], v[2] = fly_flat(p[2], v[2], phys.drag, t)


@kernel
def free_step(x0: float, y0: float, z0: float, vx0: float, vy0: float, vz0: float, phys: BallPhysics, dt: float,
              decay: float, ph: float) -> tuple[float, float, float, float, float, float, bool]:
    """One fixed step of dt in closed form (decay = e^{-k dt}, ph = phi(k, dt) precomputed):
    (x, y, z, vx, vy, vz, clear). When `clear` is False a contact falls inside the step and
    the caller must fly it event by event instead (fly).

    Scalars in and out: a kernel over 1e5 balls that passed array rows to a helper would
    spend most of its time counting references."""
    k, g = phys.drag, phys.gravity
    x, vx = axis_step(x0, vx0, 0.0, k, dt, decay, ph)
    z, vz = axis_step(z0, vz0, 0.0, k, dt, decay, ph)
    crosses_net = phys.net_height > 0.0 and (x - phys.net_x) * (x0 - phys.net_x) <= 0.0
    if y0 <= phys.radius and abs(vy0) < REST_SPEED:  # rolling: the ground holds it up
        return x, phys.radius, z, vx, 0.0, vz, not crosses_net
    y, vy = axis_step(y0, vy0, -g, k, dt, decay, ph)
    return x, y, z, vx, vy, vz, y > phys.radius and not crosses_net


@kernel
def advance(p: np.ndarray, v: np.ndarray, phys: BallPhysics, dt: float, decay: float, ph: float) -> int:
    """One fixed step of one ball (p, v updated in place): free_step, or fly when a contact
    falls inside. Returns the ground bounces. (The ball system's kernel does the same
    per row inline, for speed.)"""
    x, y, z, vx, vy, vz, clear = free_step(p[0], p[1], p[2], v[0], v[1], v[2], phys, dt, decay, ph)
    if clear:
        p[0], p[1], p[2], v[0], v[1], v[2] = x, y, z, vx, vy, vz
        return 0
    bounces, _ = fly(p, v, phys, dt, 16)
    return bounces


@kernel
def net_time(p: np.ndarray, v: np.ndarray, phys: BallPhysics, t_max: float) -> float:
    """When the ball's centre crosses the net plane below the net's top within t_max; -1 if not."""
    if phys.net_height <= 0.0 or v[0] == 0.0:
        return -1.0
    need = (phys.net_x - p[0]) / v[0]  # x(t) = x0 + vx0 phi(t)
    if not 0.0 < need <= phi(phys.drag, t_max):
        return -1.0
    t = need if phys.drag == 0.0 else -np.log1p(-phys.drag * need) / phys.drag
    y, _ = fly_y(p[1], v[1], phys, t)
    return t if y < phys.net_height + phys.radius else -1.0


@kernel
def _advance(p: np.ndarray, v: np.ndarray, phys: BallPhysics, t: float) -> None:
    p[0], v[0] = fly_flat(p[0], v[0], phys.drag, t)
    p[2], v[2] = fly_flat(p[2], v[2], phys.drag, t)
    p[1], v[1] = fly_y(p[1], v[1], phys, t)


@kernel
def flight_apex(p0: np.ndarray, v0: np.ndarray, T: float, phys: BallPhysics) -> float:
    """The highest the ball's centre gets over T seconds from (p0, v0), bounces included, m.

    In closed form, arc by arc: the height's motion is the same whatever the horizontal
    does (the drag is linear, and the net turns only the horizontal velocity), so each free
    arc's top is fly_y at its apex_time, and a bounce starts the next arc as fly does."""
    y, vy, left = p0[1], v0[1], T
    top = y
    for _ in range(APEX_ARCS):
        if y <= phys.radius and abs(vy) < REST_SPEED:
            break   # at rest: it rolls
        t_ground = time_to_height(y, vy, phys, phys.radius, left)
        arc = left if t_ground < 0.0 else t_ground
        if vy > 0.0:
            high, _ = fly_y(y, vy, phys, min(arc, apex_time(vy, phys)))
            top = max(top, high)
        if t_ground < 0.0:
            break
        _, vy = fly_y(y, vy, phys, t_ground)
        y, vy = phys.radius, -phys.restitution * vy
        left -= t_ground
        if left <= 0.0:
            break
    return float(top)


APEX_ARCS = 64  # arcs followed: far more bounces than any flight has before it lies still


@kernel
def sample_path(p0: np.ndarray, v0: np.ndarray, phys: BallPhysics, dt: float, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Positions after 0..steps steps of dt from (p0, v0), and the bounces in each step."""
    out = np.empty((steps + 1, 3))
    bounces = np.zeros(steps + 1, np.int64)
    p = p0.copy()
    v = v0.copy()
    decay, ph = np.exp(-phys.drag * dt), phi(phys.drag, dt)
    for i in range(steps + 1):
        out[i, 0], out[i, 1], out[i, 2] = p[0], p[1], p[2]
        if i == steps:
            break
        bounces[i + 1] = advance(p, v, phys, dt, decay, ph)
    return out, bounces
