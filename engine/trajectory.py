"""The launch velocity that takes a ball from p0 to a target in time T with n bounces.

Two solvers of the same problem (Choi et al. 2019, eqs. 3-8, after Popovic et al. 2000):

Reference (the paper's method): the end state as a function of the control vector
u = v0, simulated exactly with its Jacobian dp(T)/du carried through every flight
segment (dp/du += phi dv/du, dv/du *= e^{-kt}) and through every bounce by the saltation
matrix  Xi = DJ + (f+ - DJ f-) grad(g) / (grad(g) . f-),  g = y - radius. Each Newton step
solves the linearised system J du = -r by conjugate gradients (on the normal equations),
and is halved until the residual falls and the bounce count is kept.

Fast path: only the first bounce time t1 is free. Given t1, the launch's vertical speed is
closed form (it must reach the ground at t1), later bounces follow from physics, and the
horizontal speed is closed form once the bounce times are known; the end-height residual
R(t1) is scanned over (0, T) for every sign change, each refined by bisection. Several
roots are usual (a spike down, a natural pass, a lob): one is chosen by the rule the
caller gives, never by whichever a search met first.

Requests that cannot be met come back as a status code, never as a garbage trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numba
import numpy as np

from .ballistics import BallPhysics, fly, fly_axis, fly_y, phi, time_to_height
from .kinematics import matmul3, matvec3


class Status(IntEnum):
    OK = 0
    TOO_FAST = 1          # the launch would be faster than the kick class allows
    BAD_BOUNCES = 2       # negative or too many bounces, or no flight with that many
    BELOW_GROUND = 3      # launch or target centre lower than one radius above the ground
    NET = 4               # every flight that meets the request hits the net
    NOT_FINITE = 5        # NaN or infinite input
    BAD_TIME = 6          # travel time not positive
    NO_CONVERGENCE = 7    # the reference solver did not reach the target


class Rule(IntEnum):
    BOUNCE_FRACTION = 0   # the root whose first bounce is nearest the given fraction of T
    LEAST_SPEED = 1       # the slowest launch
    HIT_DIRECTION = 2     # the launch closest in direction to a given vector (the hit bone's)


MAX_BOUNCES = 8
SCAN_SAMPLES = 96


@numba.njit(cache=True)
def _chain(y0, t1, T, n, phys):
    """Vertical motion for a first bounce at t1: (vy0, bounce times (n,), end height, ok)."""
    times = np.zeros(n)
    drop, _ = fly_axis(y0, 0.0, -phys.gravity, phys.drag, t1)  # the part not from vy0
    vy0 = (phys.radius - drop) / phi(phys.drag, t1)
    _, vy = fly_y(y0, vy0, phys, t1)
    if vy >= 0.0:
        return vy0, times, 0.0, False  # must arrive at the ground moving down
    times[0] = t1
    up = -phys.restitution * vy
    for i in range(1, n):
        dt = time_to_height(phys.radius, up, phys, phys.radius, T - times[i - 1])
        if dt <= 0.0:
            return vy0, times, 0.0, False
        times[i] = times[i - 1] + dt
        _, vy = fly_y(phys.radius, up, phys, dt)
        up = -phys.restitution * vy
    y_end, _ = fly_y(phys.radius, up, phys, T - times[n - 1])
    return vy0, times, y_end, True


@numba.njit(cache=True)
def _horizontal_gain(times, T, phys):
    """H with x(T) = x0 + vx0 H: sum over segments of keep^i e^{-k t_i} phi(t_{i+1} - t_i)."""
    h = 0.0
    scale = 1.0
    start = 0.0
    for i in range(times.shape[0] + 1):
        end = times[i] if i < times.shape[0] else T
        h += scale * np.exp(-phys.drag * start) * phi(phys.drag, end - start)
        scale *= phys.tangential_keep
        start = end
    return h


@numba.njit(cache=True)
def _launch(p0, target, T, n, t1, phys):
    """(v0, ok) for a first bounce at t1 (n >= 1), or the direct flight (n = 0)."""
    v0 = np.zeros(3)
    if n == 0:
        drop, _ = fly_axis(p0[1], 0.0, -phys.gravity, phys.drag, T)
        v0[1] = (target[1] - drop) / phi(phys.drag, T)
        gain = phi(phys.drag, T)
    else:
        vy0, times, _, ok = _chain(p0[1], t1, T, n, phys)
        if not ok:
            return v0, False
        v0[1] = vy0
        gain = _horizontal_gain(times, T, phys)
    v0[0] = (target[0] - p0[0]) / gain
    v0[2] = (target[2] - p0[2]) / gain
    return v0, True


@numba.njit(cache=True)
def check_flight(p0, v0, target, T, n, phys, tolerance):
    """Fly the launch exactly: Status.OK, or why it does not meet the request."""
    p = p0.copy()
    v = v0.copy()
    bounces, net_hits = fly(p, v, phys, T, 4 * MAX_BOUNCES)
    if net_hits:
        return 4
    if bounces != n:
        return 2
    d = 0.0
    for a in range(3):
        d += (p[a] - target[a]) ** 2
    return 0 if d <= tolerance * tolerance else 7


@numba.njit(cache=True)
def solve_fast(p0, target, T, n, phys, max_speed, rule, fraction, direction):
    """(status, v0, first bounce time) by the fast path; the rule picks among the roots."""
    v0 = np.zeros(3)
    status = _check_request(p0, target, T, n, phys)
    if status != 0:
        return status, v0, -1.0
    if n == 0:
        v0, _ = _launch(p0, target, T, 0, 0.0, phys)
        return _finish(p0, v0, target, T, 0, phys, max_speed), v0, -1.0
    best_score, best_t1, best_v0 = np.inf, -1.0, np.zeros(3)
    seen_net = False
    seen_fast = False
    lo_t, prev_r, prev_ok = 0.0, 0.0, False
    for i in range(SCAN_SAMPLES + 1):
        t = T * (i + 0.5) / (SCAN_SAMPLES + 1)
        _, _, y_end, ok = _chain(p0[1], t, T, n, phys)
        r = y_end - target[1]
        if ok and prev_ok and (r == 0.0 or (r > 0.0) != (prev_r > 0.0)):
            t1 = _refine(p0[1], target[1], lo_t, t, prev_r, T, n, phys)
            cand, good = _launch(p0, target, T, n, t1, phys)
            if good:
                status = _finish(p0, cand, target, T, n, phys, max_speed)
                seen_net |= status == 4
                seen_fast |= status == 1
                if status == 0:
                    score = _score(cand, t1 / T, rule, fraction, direction)
                    if score < best_score:
                        best_score, best_t1, best_v0 = score, t1, cand
        lo_t, prev_r, prev_ok = t, r, ok
    if best_t1 < 0.0:
        return (1 if seen_fast else (4 if seen_net else 2)), v0, -1.0
    return 0, best_v0, best_t1


@numba.njit(cache=True)
def _refine(y0, y_target, a, b, r_a, T, n, phys):
    """Bisection of the end-height residual between a and b (a sign change)."""
    for _ in range(200):
        m = 0.5 * (a + b)
        _, _, y_end, ok = _chain(y0, m, T, n, phys)
        r = y_end - y_target
        if not ok:
            a = m  # the invalid side is before the first downward arrival
            continue
        if (r > 0.0) == (r_a > 0.0):
            a, r_a = m, r
        else:
            b = m
        if b - a < 1e-15 * T:
            break
    return 0.5 * (a + b)


@numba.njit(cache=True)
def _score(v0, fraction_at, rule, fraction, direction):
    if rule == 0:
        return abs(fraction_at - fraction)
    if rule == 1:
        return np.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2)
    norm = np.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2) * np.sqrt(
        direction[0] ** 2 + direction[1] ** 2 + direction[2] ** 2)
    return -(v0[0] * direction[0] + v0[1] * direction[1] + v0[2] * direction[2]) / norm


@numba.njit(cache=True)
def _check_request(p0, target, T, n, phys):
    for a in range(3):
        if not (np.isfinite(p0[a]) and np.isfinite(target[a])):
            return 5
    if not np.isfinite(T):
        return 5
    if T <= 0.0:
        return 6
    if n < 0 or n > MAX_BOUNCES:
        return 2
    if p0[1] < phys.radius or target[1] < phys.radius:
        return 3
    return 0


@numba.njit(cache=True)
def _finish(p0, v0, target, T, n, phys, max_speed):
    for a in range(3):
        if not np.isfinite(v0[a]):
            return 2
    if np.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2) > max_speed:
        return 1
    return check_flight(p0, v0, target, T, n, phys, 1e-6)


# -- the reference solver -------------------------------------------------------------

@numba.njit(cache=True)
def end_state_and_jacobian(p0, u, T, phys):
    """Exact flight from (p0, u) for T seconds with ground bounces (no net):
    (p(T), dp(T)/du (3x3), bounce count)."""
    p = p0.copy()
    v = u.copy()
    s_p = np.zeros((3, 3))  # dp/du
    s_v = np.eye(3)         # dv/du
    left = T
    bounces = 0
    k, g = phys.drag, phys.gravity
    for _ in range(4 * MAX_BOUNCES):
        t = time_to_height(p[1], v[1], phys, phys.radius, left)
        seg = left if t < 0.0 else t
        for a in range(3):
            p[a], v[a] = fly_axis(p[a], v[a], -g if a == 1 else 0.0, k, seg)
        s_p += phi(k, seg) * s_v
        s_v *= np.exp(-k * seg)
        left -= seg
        if t < 0.0:
            break  # no contact in the time left: flown to the end
        # Bounce: s+ = J(s-), J = (p, B v), B = diag(keep, -e, keep); saltation matrix.
        keep, e = phys.tangential_keep, phys.restitution
        b = np.array([keep, -e, keep])
        acc_minus = np.array([-k * v[0], -g - k * v[1], -k * v[2]])
        v_plus = b * v
        acc_plus = np.array([-k * v_plus[0], -g - k * v_plus[1], -k * v_plus[2]])
        dg = s_p[1].copy() / v[1]  # grad(g) . ds- / (grad(g) . f-), per control
        jump_p = v_plus - v                   # f+ - DJ f-, position part
        jump_v = acc_plus - b * acc_minus     # velocity part
        new_p = s_p + np.outer(jump_p, dg)
        new_v = b.reshape(3, 1) * s_v + np.outer(jump_v, dg)
        s_p, s_v = new_p, new_v
        v = v_plus
        p[1] = phys.radius
        bounces += 1
        if left <= 0.0:
            break
    return p, s_p, bounces


@numba.njit(cache=True)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@numba.njit(cache=True)
def conjugate_gradient(a, b, iterations, tol):
    """Solve a x = b for a symmetric positive definite 3x3 a."""
    x = np.zeros(3)
    r = b.copy()
    d = r.copy()
    rr = _dot(r, r)
    for _ in range(iterations):
        if np.sqrt(rr) < tol:
            break
        ad = matvec3(a, d)
        alpha = rr / _dot(d, ad)
        x += alpha * d
        r -= alpha * ad
        rr_new = _dot(r, r)
        d = r + (rr_new / rr) * d
        rr = rr_new
    return x


@numba.njit(cache=True)
def solve_reference(p0, target, T, n, phys, u_init, max_speed):
    """(status, v0) by damped Newton steps on the linearised end state, CG for each step."""
    status = _check_request(p0, target, T, n, phys)
    if status != 0:
        return status, np.zeros(3)
    u = u_init.copy()
    for _ in range(100):
        p_end, jac, bounces = end_state_and_jacobian(p0, u, T, phys)
        r = p_end - target
        norm = np.sqrt(_dot(r, r))
        if norm < 1e-10 and bounces == n:
            return _finish(p0, u, target, T, n, phys, max_speed), u
        # J du = -r, as the normal equations J^T J du = -J^T r (symmetric positive definite).
        du = conjugate_gradient(matmul3(jac.T, jac), -matvec3(jac.T, r), 12, 1e-14)
        step = 1.0
        while step > 1e-6:
            trial = u + step * du
            p_t, _, b_t = end_state_and_jacobian(p0, trial, T, phys)
            rt = p_t - target
            if b_t == n and np.sqrt(_dot(rt, rt)) < norm:
                u = trial
                break
            step *= 0.5
        else:
            return 7, u
    return 7, u


@numba.njit(cache=True)
def solve_reference_continued(p0, target, T, n, phys, t1, max_speed):
    """The reference from scratch: the exact drag-free flight whose first bounce is nearest
    t1 (the branch), then Newton steps while the drag grows to its value, by adaptive
    continuation (a stage that fails is retried with a quarter of the increment)."""
    free = BallPhysics(phys.gravity, 0.0, phys.restitution, phys.tangential_keep, phys.radius,
                       phys.net_x, phys.net_height, phys.net_restitution)
    fraction = t1 / T if t1 > 0.0 else 0.5
    status, u, _ = solve_fast(p0, target, T, n, free, np.inf, 0, fraction, np.zeros(3))
    if status != 0 or phys.drag == 0.0:
        return (_finish(p0, u, target, T, n, phys, max_speed) if status == 0 else status), u
    k, dk = 0.0, phys.drag / 4.0
    while k < phys.drag:
        k_try = min(phys.drag, k + dk)
        stage = BallPhysics(phys.gravity, k_try, phys.restitution, phys.tangential_keep, phys.radius,
                            phys.net_x, phys.net_height, phys.net_restitution)
        status, u_try = solve_reference(p0, target, T, n, stage, u, np.inf)
        if status == 0:
            k, u, dk = k_try, u_try, dk * 2.0
        else:
            dk *= 0.25
            if dk < phys.drag * 1e-9:
                return 7, u
    return _finish(p0, u, target, T, n, phys, max_speed), u


# -- the Python face ------------------------------------------------------------------

@dataclass(frozen=True)
class Trajectory:
    p0: np.ndarray
    v0: np.ndarray
    target: np.ndarray
    travel_time: float
    bounces: int
    first_bounce_time: float  # -1 without bounces


@dataclass(frozen=True)
class SolveFailure:
    status: Status

    def __str__(self) -> str:
        return {
            Status.TOO_FAST: "the launch would be faster than the kick allows",
            Status.BAD_BOUNCES: "no flight with that many bounces meets the target in that time",
            Status.BELOW_GROUND: "the launch or the target is closer to the ground than the ball's radius",
            Status.NET: "every flight that meets the request hits the net",
            Status.NOT_FINITE: "a coordinate or the time is not a finite number",
            Status.BAD_TIME: "the travel time must be positive",
            Status.NO_CONVERGENCE: "the solver did not reach the target",
        }[self.status]


def solve(p0, target, travel_time: float, bounces: int, phys: BallPhysics, max_speed: float,
          rule: Rule = Rule.BOUNCE_FRACTION, fraction: float = 0.5, direction=(0.0, 0.0, 1.0)):
    """The fast path: a Trajectory, or a SolveFailure saying why not."""
    p0 = np.asarray(p0, np.float64)
    target = np.asarray(target, np.float64)
    status, v0, t1 = solve_fast(p0, target, float(travel_time), int(bounces), phys, float(max_speed), int(rule),
                                float(fraction), np.asarray(direction, np.float64))
    if status != 0:
        return SolveFailure(Status(status))
    return Trajectory(p0, v0, target, float(travel_time), int(bounces), float(t1))
