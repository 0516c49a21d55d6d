import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.motion.bvh import read_bvh
from engine.motion.kinematics import central_velocity, euler_from_matrix, motion_positions, point_speed
from tests.support import ROOT

CLIP = ROOT / "data" / "mocap" / "10_02.bvh"


def reference_fk(motion, scale):
    """Independent FK: per joint, per channel, Rodrigues matrices in plain numpy."""
    sk = motion.skeleton
    axes = {"X": np.array([1.0, 0, 0]), "Y": np.array([0, 1.0, 0]), "Z": np.array([0, 0, 1.0])}

    def rot(axis, deg):
        k = axes[axis]
        a = np.deg2rad(deg)
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        return np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * kx @ kx

    out = np.zeros((motion.frames, len(sk.names), 3))
    for f in range(motion.frames):
        g_rot = [None] * len(sk.names)
        for j, sl in enumerate(sk.channel_slices()):
            t = sk.offsets[j].astype(float).copy()
            r = np.eye(3)
            for name, v in zip(sk.channels[j], motion.values[f, sl]):
                if name.endswith("position"):
                    t["XYZ".index(name[0])] += v
                else:
                    r = r @ rot(name[0], v)
            p = sk.parents[j]
            if p < 0:
                out[f, j], g_rot[j] = t * scale, r
            else:
                out[f, j], g_rot[j] = out[f, p] + g_rot[p] @ t * scale, g_rot[p] @ r
    return out


def test_fk_kernel_matches_an_independent_implementation_on_real_data():
    m = read_bvh(CLIP)
    m.values = m.values[::40]  # 15 frames spread over the clip
    pos, _ = motion_positions(m, 0.05644)
    assert np.allclose(pos, reference_fk(m, 0.05644), atol=1e-12)
    # Facts from the data README: hips about 1.0 m up, toes bottom out near the floor.
    assert abs(pos[1:, 0, 1].mean() - 1.0) < 0.05
    assert pos[1:, m.skeleton.index("RightToeBase_End"), 1].min() < 0.05


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-179, 179), min_size=3, max_size=3), st.sampled_from(list(itertools.permutations(range(3)))))
def test_euler_from_matrix_inverts_every_order(angles, order):
    from engine.linalg import axis_rotation, matmul3

    a, b, c = angles
    b = float(np.clip(b, -85, 85))  # away from gimbal lock, where angles are not unique
    axes = np.array(order, np.int64)
    r = matmul3(matmul3(axis_rotation(axes[0], a), axis_rotation(axes[1], b)), axis_rotation(axes[2], c))
    back = euler_from_matrix(r, axes)
    r2 = matmul3(matmul3(axis_rotation(axes[0], back[0]), axis_rotation(axes[1], back[1])),
                 axis_rotation(axes[2], back[2]))
    assert np.allclose(r, r2, atol=1e-10)
    assert np.allclose(back, [a, b, c], atol=1e-7)


def test_central_velocity_of_a_parabola_is_exact_inside():
    t = np.arange(50) / 120.0
    p = np.stack([3 * t, -4.9 * t ** 2, np.ones_like(t)], axis=1)
    v = central_velocity(p, 120.0)
    assert np.allclose(v[1:-1, 0], 3.0) and np.allclose(v[1:-1, 1], -9.8 * t[1:-1]) and np.allclose(v[:, 2], 0)


def test_point_speed_is_the_length_of_central_velocity_to_the_bit_on_a_real_toe():
    motion = read_bvh(CLIP)
    toe = motion.skeleton.names.index("RightToeBase")
    track = motion_positions(motion, 0.05644)[0][:, toe]     # a strided view, as the online detector passes
    assert np.array_equal(point_speed(track, 120.0), np.linalg.norm(central_velocity(np.ascontiguousarray(track), 120.0),
                                                                     axis=1))
    t = np.arange(3) / 120.0
    line = np.stack([3 * t, 4 * t, 0 * t], axis=1)            # 5 m/s along a line: ends one-sided, exact
    assert np.allclose(point_speed(line, 120.0), 5.0) and point_speed(line[:1], 120.0).tolist() == [0.0]


def test_rotations_between_turn_each_direction_onto_the_other_even_when_opposite():
    from engine.linalg import rotations_between

    rng = np.random.default_rng(5)
    a = rng.normal(size=(40, 3))
    b = rng.normal(size=(40, 3))
    b[0], b[1] = -a[0], 3.0 * a[1]                   # opposite, and the same direction
    r = rotations_between(a, b)
    unit = lambda v: v / np.linalg.norm(v, axis=1, keepdims=True)  # noqa: E731
    assert np.abs(np.einsum("nij,nj->ni", r, unit(a)) - unit(b)).max() < 1e-12
    assert np.allclose(np.linalg.det(r), 1.0) and np.allclose(r[1], np.eye(3))
    assert np.allclose(np.einsum("nji,njk->nik", r, r), np.eye(3))
