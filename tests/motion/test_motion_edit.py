from dataclasses import replace

import numpy as np

from engine.motion.bvh import read_bvh
from engine.motion.kinematics import motion_positions
from engine.motion.motion_edit import crop, mirror, mirror_pairs, time_scale, turn
from tests.support import ROOT

PREFIXES = [("Left", "Right"), ("L", "R")]
SCALE = 0.05644


def clip(name="10_06"):
    return crop(read_bvh(ROOT / "data" / "mocap" / f"{name}.bvh"), 1, 572 if name == "10_06" else 300)


def test_mirror_is_exact_on_a_symmetric_skeleton():
    m = clip()
    sk = m.skeleton
    offsets = sk.offsets.copy()
    pairs = mirror_pairs(sk.names, PREFIXES)
    paired = {j for pair in pairs for j in pair}
    for j in set(range(len(sk.names))) - paired:
        offsets[j, 0] = 0.0  # the centre line (spine, neck, head) on the mirror plane
    for a, b in pairs:  # and the left limbs the image of the right ones
        offsets[a] = sk.offsets[b] * np.array([-1, 1, 1])
    sym = replace(m, skeleton=replace(sk, offsets=offsets))
    pos, _ = motion_positions(sym, SCALE)
    mpos, _ = motion_positions(mirror(sym, PREFIXES), SCALE)
    image = pos * np.array([-1, 1, 1])
    for a, b in mirror_pairs(sk.names, PREFIXES):
        assert np.abs(mpos[:, a] - image[:, b]).max() < 1e-9
        assert np.abs(mpos[:, b] - image[:, a]).max() < 1e-9
    assert np.abs(mpos[:, 0] - image[:, 0]).max() < 1e-9


def test_mirrored_left_toe_follows_the_right_toe_on_the_real_skeleton():
    m = clip()
    sk = m.skeleton
    right, left = sk.index("RightToeBase_End"), sk.index("LeftToeBase_End")
    pos, _ = motion_positions(m, SCALE)
    mpos, _ = motion_positions(mirror(m, PREFIXES), SCALE)
    gap = np.linalg.norm(mpos[:, left] - pos[:, right] * np.array([-1, 1, 1]), axis=1)
    # The subject's left and right limbs differ (hip offsets 1.35 vs 1.15 units), so the
    # mirrored toe runs beside the image: about 3 cm (data README), never far off.
    assert gap.mean() < 0.03 and gap.max() < 0.04


def test_mirroring_twice_is_the_identity():
    m = clip()
    assert np.array_equal(mirror(mirror(m, PREFIXES), PREFIXES).values, m.values)


def test_turn_rotates_every_joint_about_the_vertical():
    m = clip("10_02")
    pos, _ = motion_positions(m, SCALE)
    for degrees in (-135, 45, 90, 180):
        tpos, _ = motion_positions(turn(m, degrees), SCALE)
        c, s = np.cos(np.deg2rad(degrees)), np.sin(np.deg2rad(degrees))
        expected = np.stack([c * pos[..., 0] + s * pos[..., 2], pos[..., 1], -s * pos[..., 0] + c * pos[..., 2]], -1)
        assert np.abs(tpos - expected).max() < 1e-9


def test_time_scale_slows_the_motion_down():
    m = clip()
    slow = time_scale(m, 0.5)
    assert slow.frames == 2 * (m.frames - 1) + 1
    # Every other frame is an original frame (angles unwrapped, so equal modulo 360).
    assert np.allclose((slow.values[::2] - m.values + 180) % 360 - 180, 0, atol=1e-9)
    toe = m.skeleton.index("RightToeBase_End")
    fast_pos, _ = motion_positions(m, SCALE)
    slow_pos, _ = motion_positions(slow, SCALE)
    fast_speed = np.linalg.norm(np.diff(fast_pos[:, toe], axis=0), axis=1).max() * 120
    slow_speed = np.linalg.norm(np.diff(slow_pos[:, toe], axis=0), axis=1).max() * 120
    assert abs(slow_speed / fast_speed - 0.5) < 0.05
