import numpy as np

from engine.motion.inertialization import inertialize_transition, inertialize_update


def test_offsets_follow_the_exact_critically_damped_spring():
    half_life, dt = 0.1, 1 / 120
    x = np.array([[1.0, -2.0, 0.5]])
    v = np.zeros((1, 3))
    y = 2 * np.log(2) / half_life
    for k in range(1, 121):
        inertialize_update(x, v, half_life, dt)
        t = k * dt
        expected = np.array([1.0, -2.0, 0.5]) * (1 + y * t) * np.exp(-y * t)  # x0 (1 + y t) e^{-y t}
        assert np.allclose(x[0], expected, rtol=1e-12, atol=1e-15)
    assert np.abs(x).max() < 1e-3  # a second is ten half-lives


def test_a_decaying_offset_never_overshoots_or_jumps():
    x, v = np.array([0.3]), np.array([4.0])  # moving away at first
    path = []
    for _ in range(240):
        inertialize_update(x, v, 0.1, 1 / 120)
        path.append(x[0])
    path = np.array(path)
    assert path.min() > -1e-9                     # critically damped: no crossing of zero
    assert np.abs(np.diff(path)).max() < 4.0 / 120 + 1e-3  # never faster than it started


def test_a_transition_carries_the_source_on_from_the_destination():
    rng = np.random.default_rng(2)
    src_pos, src_vel, dst_pos, dst_vel = (rng.normal(size=(4, 3)) for _ in range(4))
    offset, velocity = np.zeros((4, 3)), np.zeros((4, 3))
    inertialize_transition(offset, velocity, src_pos, src_vel, dst_pos, dst_vel)
    # what is shown right after the jump, destination + offset, is the source: no joint jumps
    assert np.allclose(dst_pos + offset, src_pos, atol=1e-15) and np.allclose(dst_vel + velocity, src_vel, atol=1e-15)
