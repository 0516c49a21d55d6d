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

import numpy as np
import numpy.typing as npt

from engine.ball.ballistics import BallPhysics, flight_apex, fly, fly_axis, fly_y, phi, time_to_height
from engine.ecs.jit import kernel
from engine.linalg import matmul3, matvec3


class Status(IntEnum):
    OK = 0
    TOO_FAST = 1          # the launch would be faster than the kick class allows
    BAD_BOUNCES = 2       # negative or too many bounces, or no flight with that many
    BELOW_GROUND = 3      # launch or target centre lower than one radius above the ground
    NET = 4               # every flight that meets the request hits the net
    NOT_FINITE = 5        # NaN or infinite input
    BAD_TIME = 6          # travel time not positive
    NO_CONVERGENCE = 7    # the reference solver did not reach the target
    APEX = 8              # every flight that meets the request peaks outside the apex window


class Rule(IntEnum):
    BOUNCE_FRACTION = 0   # the root whose first bounce is nearest the given fraction of T
    LEAST_SPEED = 1       # the slowest launch
    HIT_DIRECTION = 2     # the launch closest in direction to a given vector (the hit bone's)


@dataclass(frozen=True)
class FlightWindow:
    """How a kick class's passes fly, as the sport plays them: how long, and how high the
    ball's centre gets."""
    min_seconds: float
    max_seconds: float
    min_apex: float              # m above the ground
    max_apex: float


@dataclass(frozen=True)
class FlightChoice:
    """Which exact flight a pass takes among those that meet its request (a resource of the
    rally planner, from the sport file)."""
    bounces: int                 # ground bounces on the way
    rule: Rule                   # how the solver picks among the solutions inside the window
    bounce_fraction: float       # for Rule.BOUNCE_FRACTION: the first bounce at this share of the flight
    windows: tuple[FlightWindow, ...]   # per kick class (components.rally.KickClass)

    @property
    def longest_seconds(self) -> float:
        """The longest any pass may fly."""
        return max(w.max_seconds for w in self.windows)


MAX_BOUNCES = 8
SCAN_SAMPLES = 96     # first-bounce times scanned for roots, over the flight ...
SPIKE_SAMPLES = 32    # ... plus these in its first SPIKE_SPAN, log-spaced
SPIKE_SPAN = 0.05
ON_GROUND = 0.05      # m: a launch centre this near one radius above the ground is a ball struck off the ground


@kernel
def _chain(y0: float, t1: float, T: float, n: int, phys: BallPhysics, times: np.ndarray) -> tuple[float, float, bool]:
    """Vertical motion for a first bounce at t1: (vy0, end height, ok), its bounce times into
    `times` (n,) (a root scan reuses one array: a new one per sample cost a third of a solve)."""
    drop, _ = fly_axis(y0, 0.0, -phys.gravity, phys.drag, t1)  # the part not from vy0
    vy0 = (phys.radius - drop) / phi(phys.drag, t1)
    _, vy = fly_y(y0, vy0, phys, t1)
    if vy >= 0.0:
        return vy0, 0.0, False  # must arrive at the ground moving down
    times[0] = t1
    up = -phys.restitution * vy
    for i in range(1, n):
        dt = time_to_height(phys.radius, up, phys, phys.radius, T - times[i - 1])
        if dt <= 0.0:
            return vy0, 0.0, False
        times[i] = times[i - 1] + dt
        _, vy = fly_y(phys.radius, up, phys, dt)
        up = -phys.restitution * vy
    y_end, _ = fly_y(phys.radius, up, phys, T - times[n - 1])
    return vy0, y_end, True


@kernel
def _horizontal_gain(times: np.ndarray, T: float, phys: BallPhysics) -> float:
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


@kernel
def _launch(p0: np.ndarray, target: np.ndarray, T: float, n: int, t1: float, phys: BallPhysics) -> tuple[np.ndarray, bool]:
    """(v0, ok) for a first bounce at t1 (n >= 1), or the direct flight (n = 0)."""
    v0 = np.zeros(3)
    if n == 0:
        drop, _ = fly_axis(p0[1], 0.0, -phys.gravity, phys.drag, T)
        v0[1] = (target[1] - drop) / phi(phys.drag, T)
        gain = phi(phys.drag, T)
    else:
        times = np.zeros(n)
        vy0, _, ok = _chain(p0[1], t1, T, n, phys, times)
        if not ok:
            return v0, False
        v0[1] = vy0
        gain = _horizontal_gain(times, T, phys)
    v0[0] = (target[0] - p0[0]) / gain
    v0[2] = (target[2] - p0[2]) / gain
    return v0, True


@kernel
def check_flight(p0: np.ndarray, v0: np.ndarray, target: np.ndarray, T: float, n: int, phys: BallPhysics,
                 tolerance: float) -> Status:
    """Fly the launch exactly: Status.OK, or why it does not meet the request."""
    p = p0.copy()
    v = v0.copy()
    bounces, net_hits = fly(p, v, phys, T, 4 * MAX_BOUNCES)
    if net_hits:
        return Status.NET
    if bounces != n:
        return Status.BAD_BOUNCES
    d = 0.0
    for a in range(3):
        d += (p[a] - target[a]) ** 2
    return Status.OK if d <= tolerance * tolerance else Status.NO_CONVERGENCE


@kernel
def solve_fast(p0: np.ndarray, target: np.ndarray, T: float, n: int, phys: BallPhysics, max_speed: float, rule: int,
               fraction: float, direction: np.ndarray) -> tuple[Status, np.ndarray, float]:
    """(status, v0, first bounce time) by the fast path; the rule picks among the roots."""
    return solve_within(p0, target, T, n, phys, max_speed, rule, fraction, direction, -np.inf, np.inf)


@kernel
def solve_within(p0: np.ndarray, target: np.ndarray, T: float, n: int, phys: BallPhysics, max_speed: float, rule: int,
                 fraction: float, direction: np.ndarray, min_apex: float, max_apex: float,
                 memo: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                 slot: int = 0) -> tuple[Status, np.ndarray, float]:
    """solve_fast among the flights whose apex (the ball centre's highest) is within
    [min_apex, max_apex]: the rule picks among those roots only. `memo`: a FirstBounceMemo's
    arrays, where this request's first-bounce times are looked up first and kept, in `slot`
    (the flight time in ticks, say)."""
    v0 = np.zeros(3)
    status = _check_request(p0, target, T, n, phys)
    if status != Status.OK:
        return status, v0, -1.0
    if n == 0:
        v0, _ = _launch(p0, target, T, 0, 0.0, phys)
        status = _finish(p0, v0, target, T, 0, phys, max_speed)
        if status == Status.OK and not _apex_within(p0, v0, T, phys, min_apex, max_apex):
            status = Status.APEX
        return status, v0, -1.0
    if memo is None:
        roots = _first_bounce_roots(p0[1], target[1], T, n, phys)
    else:
        roots = _remembered_roots(memo, slot, p0[1], target[1], T, n, phys)
    best_score, best_t1, best_v0 = np.inf, -1.0, np.zeros(3)
    seen_net = False
    seen_fast = False
    seen_apex = False
    on_ground = p0[1] - phys.radius < ON_GROUND
    for t1 in roots:
        cand, good = _launch(p0, target, T, n, t1, phys)
        if not good or (on_ground and cand[1] <= 0.0):
            continue  # (a ball struck off the ground is not driven into it: that "bounce" is the kick)
        status = _finish(p0, cand, target, T, n, phys, max_speed)  # flown exactly before it counts
        seen_net |= status == Status.NET
        seen_fast |= status == Status.TOO_FAST
        if status == Status.OK and not _apex_within(p0, cand, T, phys, min_apex, max_apex):
            seen_apex = True
            continue
        if status == Status.OK:
            score = _score(cand, t1 / T, rule, fraction, direction)
            if score < best_score:
                best_score, best_t1, best_v0 = score, t1, cand
    if best_t1 < 0.0:
        if seen_apex:
            return Status.APEX, v0, -1.0
        return (Status.TOO_FAST if seen_fast else (Status.NET if seen_net else Status.BAD_BOUNCES)), v0, -1.0
    return Status.OK, best_v0, best_t1


@dataclass(frozen=True)
class FirstBounceMemo:
    """The first-bounce times of flights already solved (the roots of solve_within: its
    costly half, which only the launch and target heights, the time, the bounces and the
    physics decide), one slot per flight time in ticks. Every ground kick of a world starts
    and ends at one radius, so a world's planner finds each time's roots once. A slot holds
    the last request put there (its key); another request's roots replace them, so the
    answers are the same with a memo as without. Not the world's state: it only ever holds
    what a solve would find, so a rollback or a restored snapshot may keep it."""
    keys: np.ndarray     # (slots, 8): y0, y_target, T, n, gravity, drag, restitution, radius; NaN: empty
    counts: np.ndarray   # (slots,) int64: how many roots
    roots: np.ndarray    # (slots, MEMO_ROOTS)

    @classmethod
    def with_slots(cls, slots: int) -> FirstBounceMemo:
        return cls(np.full((slots, 8), np.nan), np.zeros(slots, np.int64), np.empty((slots, MEMO_ROOTS)))

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What a kernel takes (solve_within's `memo`)."""
        return self.keys, self.counts, self.roots


MEMO_ROOTS = 8   # a request with more roots than this (some with several bounces) is not kept
MEMO_SLOTS = 1024   # one per flight time up to 8.5 s at 120 ticks/s (a longer one shares a slot)


@kernel
def _remembered_roots(memo: tuple[np.ndarray, np.ndarray, np.ndarray], slot: int, y0: float, y_target: float,
                      T: float, n: int, phys: BallPhysics) -> list[float]:
    """_first_bounce_roots, from the memo's slot (modulo its slots) when it holds this
    request, else found and kept there."""
    keys, counts, stored = memo
    slot %= counts.shape[0]
    key = (y0, y_target, T, float(n), phys.gravity, phys.drag, phys.restitution, phys.radius)
    same = True
    for a in range(8):
        same = same and keys[slot, a] == key[a]
    if same:
        return [stored[slot, i] for i in range(counts[slot])]
    roots = _first_bounce_roots(y0, y_target, T, n, phys)
    if len(roots) <= MEMO_ROOTS:
        for a in range(8):
            keys[slot, a] = key[a]
        counts[slot] = len(roots)
        for i in range(len(roots)):
            stored[slot, i] = roots[i]
    return roots


@kernel
def _apex_within(p0: np.ndarray, v0: np.ndarray, T: float, phys: BallPhysics, low: float, high: float) -> bool:
    if low == -np.inf and high == np.inf:
        return True
    apex = flight_apex(p0, v0, T, phys)
    return low <= apex <= high


@kernel
def _first_bounce_roots(y0: float, y_target: float, T: float, n: int, phys: BallPhysics) -> list[float]:
    """Every first-bounce time in (0, T) at which the end height meets the target.

    Sign changes between scanned samples are bisected. A root pair can hide between two
    samples of one sign; wherever the samples show an extremum of the wrong sign, a
    golden-section search finds the true extremum and, if it crosses zero, both roots.
    """
    m = SPIKE_SAMPLES + SCAN_SAMPLES + 1
    ts = np.empty(m)
    rs = np.empty(m)
    times = np.zeros(n)   # every residual's bounce times, overwritten
    for i in range(m):
        ts[i] = _scan_time(i, T)
        rs[i] = _residual(y0, y_target, ts[i], T, n, phys, times)
    roots = []
    for i in range(1, m):
        if rs[i] == 0.0 or (rs[i] > 0.0) != (rs[i - 1] > 0.0):
            roots.append(_refine(y0, y_target, ts[i - 1], ts[i], rs[i - 1], T, n, phys, times))
        if i + 1 < m and (rs[i] > 0.0) == (rs[i - 1] > 0.0) == (rs[i + 1] > 0.0):
            peak = rs[i] > rs[i - 1] and rs[i] > rs[i + 1]
            dip = rs[i] < rs[i - 1] and rs[i] < rs[i + 1]
            if (peak and rs[i] < 0.0) or (dip and rs[i] > 0.0):
                t_x, r_x = _extremum(y0, y_target, ts[i - 1], ts[i + 1], T, n, phys, peak, times)
                if (r_x > 0.0) != (rs[i] > 0.0):
                    roots.append(_refine(y0, y_target, ts[i - 1], t_x, rs[i - 1], T, n, phys, times))
                    roots.append(_refine(y0, y_target, t_x, ts[i + 1], r_x, T, n, phys, times))
    return roots


@kernel
def _extremum(y0: float, y_target: float, a: float, b: float, T: float, n: int, phys: BallPhysics,
              maximum: bool, times: np.ndarray) -> tuple[float, float]:
    """Golden-section search of the residual's maximum (or minimum) on [a, b]: (t, value)."""
    sign = 1.0 if maximum else -1.0
    g = 0.5 * (np.sqrt(5.0) - 1.0)
    c, d = b - g * (b - a), a + g * (b - a)
    fc = sign * _residual(y0, y_target, c, T, n, phys, times)
    fd = sign * _residual(y0, y_target, d, T, n, phys, times)
    for _ in range(80):
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = sign * _residual(y0, y_target, c, T, n, phys, times)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = sign * _residual(y0, y_target, d, T, n, phys, times)
    t = c if fc > fd else d
    return t, sign * max(fc, fd)


@kernel
def _scan_time(i: int, T: float) -> float:
    """The i-th first-bounce time scanned: log-spaced over the first 5% of the flight (the
    spikes, where the residual changes fastest), then cosine-spaced to the end (lobs)."""
    if i < SPIKE_SAMPLES:
        return float(T * SPIKE_SPAN * 10.0 ** (-5.0 * (1.0 - i / SPIKE_SAMPLES)))
    s = (i - SPIKE_SAMPLES + 0.5) / (SCAN_SAMPLES + 1)
    return float(T * (SPIKE_SPAN + (1.0 - SPIKE_SPAN) * 0.5 * (1.0 - np.cos(np.pi * s))))


@kernel
def _residual(y0: float, y_target: float, t1: float, T: float, n: int, phys: BallPhysics, times: np.ndarray) -> float:
    """End height minus target for a first bounce at t1. Where t1 gives no flight with n
    bounces, the value is radius - y_target: the limit at the edge where the last arc
    ends on the ground, which keeps roots next to that edge bracketed. times: (n,) scratch."""
    _, y_end, ok = _chain(y0, t1, T, n, phys, times)
    return y_end - y_target if ok else phys.radius - y_target


@kernel
def _refine(y0: float, y_target: float, a: float, b: float, r_a: float, T: float, n: int, phys: BallPhysics,
            times: np.ndarray) -> float:
    """The root of the residual in [a, b] (a sign change), by the Illinois variant of
    regula falsi: bracketing like bisection, converging like the secant method."""
    r_b = _residual(y0, y_target, b, T, n, phys, times)
    side = 0
    for _ in range(100):
        m = (a * r_b - b * r_a) / (r_b - r_a) if r_b != r_a else 0.5 * (a + b)
        if not a < m < b:
            m = 0.5 * (a + b)
        r = _residual(y0, y_target, m, T, n, phys, times)
        if r == 0.0 or b - a < 1e-15 * T:
            return m
        if (r > 0.0) == (r_a > 0.0):
            a, r_a = m, r
            if side == -1:
                r_b *= 0.5  # Illinois: halve the stale end so the next guess moves across
            side = -1
        else:
            b, r_b = m, r
            if side == 1:
                r_a *= 0.5
            side = 1
        if abs(r) < 1e-13:
            return m
    return 0.5 * (a + b)


@kernel
def _score(v0: np.ndarray, fraction_at: float, rule: int, fraction: float, direction: np.ndarray) -> float:
    if rule == Rule.BOUNCE_FRACTION:
        return abs(fraction_at - fraction)
    if rule == Rule.LEAST_SPEED:
        return float(np.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2))
    norm = np.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2) * np.sqrt(
        direction[0] ** 2 + direction[1] ** 2 + direction[2] ** 2)
    return float(-(v0[0] * direction[0] + v0[1] * direction[1] + v0[2] * direction[2]) / norm)


@kernel
def _check_request(p0: np.ndarray, target: np.ndarray, T: float, n: int, phys: BallPhysics) -> Status:
    for a in range(3):
        if not (np.isfinite(p0[a]) and np.isfinite(target[a])):
            return Status.NOT_FINITE
    if not np.isfinite(T):
        return Status.NOT_FINITE
    if T <= 0.0:
        return Status.BAD_TIME
    if n < 0 or n > MAX_BOUNCES:
        return Status.BAD_BOUNCES
    if p0[1] < phys.radius or target[1] < phys.radius:
        return Status.BELOW_GROUND
    return Status.OK


@kernel
def _finish(p0: np.ndarray, v0: np.ndarray, target: np.ndarray, T: float, n: int, phys: BallPhysics,
            max_speed: float) -> Status:
    for a in range(3):
        if not np.isfinite(v0[a]):
            return Status.BAD_BOUNCES
    if np.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2) > max_speed:
        return Status.TOO_FAST
    return check_flight(p0, v0, target, T, n, phys, 1e-6)


# -- the reference solver -------------------------------------------------------------

@kernel
def end_state_and_jacobian(p0: np.ndarray, u: np.ndarray, T: float, phys: BallPhysics) -> tuple[np.ndarray, np.ndarray, int]:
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


@kernel
def _dot(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


@kernel
def conjugate_gradient(a: np.ndarray, b: np.ndarray, iterations: int, tol: float) -> np.ndarray:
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


@kernel
def solve_reference(p0: np.ndarray, target: np.ndarray, T: float, n: int, phys: BallPhysics, u_init: np.ndarray,
                    max_speed: float) -> tuple[Status, np.ndarray]:
    """(status, v0) by damped Newton steps on the linearised end state, CG for each step."""
    status = _check_request(p0, target, T, n, phys)
    if status != Status.OK:
        return status, np.zeros(3)
    u = u_init.copy()
    for _ in range(40):
        p_end, jac, bounces = end_state_and_jacobian(p0, u, T, phys)
        r = p_end - target
        norm = np.sqrt(_dot(r, r))
        if norm < 1e-10 and bounces == n:
            return _finish(p0, u, target, T, n, phys, max_speed), u
        # J du = -r, as the normal equations J^T J du = -J^T r (symmetric positive definite).
        du = conjugate_gradient(matmul3(jac.T, jac), -matvec3(jac.T, r), 12, 1e-14)
        step = 1.0
        while step > 1e-4:
            trial = u + step * du
            p_t, _, b_t = end_state_and_jacobian(p0, trial, T, phys)
            rt = p_t - target
            if b_t == n and np.sqrt(_dot(rt, rt)) < norm:
                u = trial
                break
            step *= 0.5
        else:
            return Status.NO_CONVERGENCE, u
    return Status.NO_CONVERGENCE, u


@kernel
def solve_reference_all(p0: np.ndarray, target: np.ndarray, T: float, n: int, phys: BallPhysics, max_speed: float,
                        rule: int, fraction: float, direction: np.ndarray) -> tuple[Status, np.ndarray]:
    """The reference on its own: Newton + CG (solve_reference) from many starts, keeping every
    flight that meets the request, then the rule's choice among them: (status, v0).

    Starts: drag-free flights with their first bounce at each time the fast path scans, and
    flights with each of a grid of vertical launch speeds (horizontal from the drag-free
    closed form), so every branch has a start near it.
    """
    status = _check_request(p0, target, T, n, phys)
    if status != Status.OK:
        return status, np.zeros(3)
    free = BallPhysics(phys.gravity, 0.0, phys.restitution, phys.tangential_keep, phys.radius,
                       phys.net_x, phys.net_height, phys.net_restitution)
    best, best_u, last = np.inf, np.zeros(3), Status.BAD_BOUNCES
    timed = SPIKE_SAMPLES + SCAN_SAMPLES + 1
    speeds = 32
    for j in range(timed + speeds):
        if j < timed:
            u, ok = _launch(p0, target, T, n, _scan_time(j, T), free)
            if not ok:
                continue
        else:
            u, _ = _launch(p0, target, T, 0, 0.0, free)
            u[1] = -30.0 + 60.0 * (j - timed + 0.5) / speeds
        status, sol = solve_reference(p0, target, T, n, phys, u, max_speed)
        if status != Status.OK:
            last = status if last == Status.BAD_BOUNCES else last
            continue
        t1 = time_to_height(p0[1], sol[1], phys, phys.radius, T) if n else -1.0
        score = _score(sol, t1 / T, rule, fraction, direction)
        if score < best:
            best, best_u = score, sol
    if best == np.inf:
        return last, best_u
    return Status.OK, best_u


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
            Status.APEX: "every flight that meets the request peaks outside the kick's apex window",
        }[self.status]


def solve(p0: npt.ArrayLike, target: npt.ArrayLike, travel_time: float, bounces: int, phys: BallPhysics,
          max_speed: float, rule: Rule = Rule.BOUNCE_FRACTION, fraction: float = 0.5,
          direction: npt.ArrayLike = (0.0, 0.0, 1.0),
          apex: tuple[float, float] = (-np.inf, np.inf)) -> Trajectory | SolveFailure:
    """The fast path: a Trajectory (peaking within `apex`, m), or a SolveFailure saying why not."""
    p0 = np.asarray(p0, np.float64)
    target = np.asarray(target, np.float64)
    status, v0, t1 = solve_within(p0, target, float(travel_time), int(bounces), phys, float(max_speed), int(rule),
                                  float(fraction), np.asarray(direction, np.float64), float(apex[0]), float(apex[1]))
    if status != Status.OK:
        return SolveFailure(Status(status))
    return Trajectory(p0, v0, target, float(travel_time), int(bounces), float(t1))
