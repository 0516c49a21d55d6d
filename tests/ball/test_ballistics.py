"""Exact flight: against RK4, the Jacobian against finite differences, the net."""

import numpy as np
import pytest

from engine.ball.ballistics import BallPhysics, flight_apex, fly, sample_path
from engine.ball.trajectory import end_state_and_jacobian

PAPER = BallPhysics(gravity=9.8, drag=0.2, restitution=0.7, tangential_keep=0.75, radius=0.11,
                    net_x=0.0, net_height=0.0, net_restitution=0.2)


def rk4_flight(p0, v0, phys, total, h=1e-4):
    """Fine-step RK4 of dv/dt = g - k v, with each ground contact located by bisection."""
    g = np.array([0.0, -phys.gravity, 0.0])

    def deriv(s):
        return np.concatenate([s[3:], g - phys.drag * s[3:]])

    def rk4(s, dt):
        k1 = deriv(s)
        k2 = deriv(s + 0.5 * dt * k1)
        k3 = deriv(s + 0.5 * dt * k2)
        k4 = deriv(s + dt * k3)
        return s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    s = np.concatenate([p0, v0]).astype(float)
    t, bounces = 0.0, 0
    while t < total - 1e-15:
        dt = min(h, total - t)
        nxt = rk4(s, dt)
        if nxt[1] < phys.radius and nxt[4] < 0:
            lo, hi = 0.0, dt  # locate the contact inside this step
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if rk4(s, mid)[1] > phys.radius else (lo, mid)
            s = rk4(s, hi)
            s[1] = phys.radius
            s[4] *= -phys.restitution
            s[3] *= phys.tangential_keep
            s[5] *= phys.tangential_keep
            t += hi
            bounces += 1
            continue
        s, t = nxt, t + dt
    return s[:3], s[3:], bounces


@pytest.mark.parametrize("v0, least_bounces", [((2.0, 18.0, 4.0), 0), ((2.0, 14.0, 4.0), 1), ((1.0, 6.0, 7.0), 3),
                                                ((0.0, 3.0, 5.0), 10)])  # the last bounces itself to rest
def test_exact_stepper_matches_rk4_over_three_seconds(v0, least_bounces):
    p0 = np.array([0.0, 1.0, 0.0])
    path, bounces = sample_path(p0, np.array(v0), PAPER, 1 / 120, 360)
    ref_p, _, ref_bounces = rk4_flight(p0, np.array(v0), PAPER, 3.0)
    assert int(bounces.sum()) == ref_bounces >= least_bounces
    assert np.linalg.norm(path[-1] - ref_p) < 1e-3


def test_one_whole_flight_equals_the_sum_of_tick_steps():
    p0, v0 = np.array([0.0, 1.2, 0.0]), np.array([3.0, 5.0, -2.0])
    path, bounces = sample_path(p0, v0, PAPER, 1 / 120, 300)
    p, v = p0.copy(), v0.copy()
    total_bounces, _ = fly(p, v, PAPER, 300 / 120, 64)
    assert total_bounces == int(bounces.sum()) == 2
    assert np.abs(path[-1] - p).max() < 1e-9


def test_jacobian_through_bounces_matches_finite_differences():
    p0 = np.array([0.0, 1.0, 0.0])
    for u, T in (((0.5, 5.0, 7.0), 2.0), ((1.0, 3.0, 4.0), 2.5), ((2.0, 7.0, 1.0), 2.5)):
        u = np.array(u)
        p, jac, bounces = end_state_and_jacobian(p0, u, T, PAPER)
        assert bounces >= 1
        fd = np.zeros((3, 3))
        for j in range(3):
            du = np.zeros(3)
            du[j] = 1e-6
            fd[:, j] = (end_state_and_jacobian(p0, u + du, T, PAPER)[0]
                        - end_state_and_jacobian(p0, u - du, T, PAPER)[0]) / 2e-6
        assert np.abs(jac - fd).max() < 1e-5


def test_a_ball_into_the_net_bounces_back_off_it():
    net = PAPER._replace(net_height=2.2, net_x=3.0)
    p, v = np.array([0.0, 1.0, 0.0]), np.array([8.0, 2.0, 0.0])
    bounces, net_hits = fly(p, v, net, 0.6, 16)
    assert net_hits == 1 and p[0] < 3.0 and v[0] < 0
    p, v = np.array([0.0, 1.0, 0.0]), np.array([6.0, 9.0, 0.0])  # over the net
    _, net_hits = fly(p, v, net, 1.0, 16)
    assert net_hits == 0 and p[0] > 3.0


def test_a_flight_s_apex_in_closed_form_and_over_bounces():
    """Without drag the top of a free arc is y0 + vy0^2 / 2g; with it, and over a bounce,
    flight_apex matches the highest point of the exact flight sampled 20,000 times."""
    free = BallPhysics(gravity=9.8, drag=0.0, restitution=0.7, tangential_keep=0.75, radius=0.11,
                       net_x=0.0, net_height=0.0, net_restitution=0.2)
    assert flight_apex(np.array([0.0, 0.5, 0.0]), np.array([1.0, 7.0, 0.0]), 3.0, free) == pytest.approx(0.5 + 49 / 19.6)
    assert flight_apex(np.array([0.0, 0.5, 0.0]), np.array([1.0, 7.0, 0.0]), 0.3, free) == pytest.approx(
        0.5 + 7.0 * 0.3 - 4.9 * 0.09)                              # still rising when the time is up
    # Dropped from 2.11 m: it lands at 7 m/s and the bounce's arc rises (0.7 x 7)^2 / 2g above the
    # ground contact; over the net plane on the way (the net turns only the horizontal) all the same.
    dropped = np.array([-0.5, 2.11, 0.0]), np.array([0.0, 0.0, 0.0])
    landed = np.sqrt(2 * 9.8 * 2.0)
    for physics in (free, free._replace(net_height=3.0)):
        assert flight_apex(*dropped, 5.0, physics) == pytest.approx(2.11)
        late = np.array([-0.5, 0.11, 0.0]), np.array([0.4, -landed, 0.0])   # from the landing on
        assert flight_apex(*late, 5.0, physics) == pytest.approx(0.11 + (0.7 * landed) ** 2 / 19.6)
    no_net = BallPhysics(gravity=9.8, drag=0.2, restitution=0.7, tangential_keep=0.75, radius=0.11,
                         net_x=0.0, net_height=0.0, net_restitution=0.2)
    for v0, T in (((2.0, 6.0, 1.0), 1.1), ((2.0, -6.0, 1.0), 2.0), ((0.5, 3.0, 0.0), 2.5)):  # free; a spike; two arcs
        p0, v = np.array([0.0, 0.6, 0.0]), np.array(v0)
        path, bounces = sample_path(p0, v, no_net, T / 20000, 20000)
        assert flight_apex(p0, v, T, no_net) == pytest.approx(path[:, 1].max(), abs=1e-4)
    assert bounces.sum() >= 1
