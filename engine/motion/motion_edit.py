"""Edits of BVH channel data: crop, mirror, time-scale, turn about the vertical.

Every edit returns a new Motion on the same hierarchy, so the result plays, exports and
analyses like any clip read from a file.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from engine.linalg import axis_rotation, matmul3
from engine.motion.bvh import Motion
from engine.motion.errors import MotionError
from engine.motion.kinematics import ChannelMap, euler_from_matrix, local_rotation


def crop(motion: Motion, first: int, last: int) -> Motion:
    """Frames first..last inclusive."""
    if not 0 <= first <= last < motion.frames:
        raise MotionError(f"{motion.source}: frames [{first}, {last}] outside 0..{motion.frames - 1}")
    return replace(motion, values=motion.values[first:last + 1].copy())


def rescale(motion: Motion, factor: float) -> Motion:
    """The same motion in a unit `factor` times smaller: every offset and position channel
    times `factor` (rotations are unitless)."""
    pos = ChannelMap.of(motion.skeleton).pos_cols
    values = motion.values.copy()
    cols = pos[pos >= 0]
    values[:, cols] *= factor
    skeleton = replace(motion.skeleton, offsets=motion.skeleton.offsets * factor)
    return replace(motion, skeleton=skeleton, values=values)


def renamed(motion: Motion, names: dict[str, str]) -> Motion:
    """The same motion with joints renamed (old name -> new; the others keep theirs)."""
    return replace(motion, skeleton=replace(motion.skeleton, names=[names.get(n, n) for n in motion.skeleton.names]))


def mirror_pairs(names: list[str], prefixes: list[tuple[str, str]]) -> list[tuple[int, int]]:
    """Index pairs of left/right joints: names that differ only by one of the prefix pairs."""
    index = {n: i for i, n in enumerate(names)}
    pairs = []
    for name, i in index.items():
        for left, right in prefixes:
            if name.startswith(left) and right + name[len(left):] in index:
                pairs.append((i, index[right + name[len(left):]]))
                break
    return pairs


def mirror(motion: Motion, prefixes: list[tuple[str, str]]) -> Motion:
    """Mirror across the world YZ plane (x -> -x), keeping the hierarchy: negate the root's
    Xposition, negate every Yrotation and Zrotation, swap the channels of left/right pairs."""
    sk = motion.skeleton
    values = motion.values.copy()
    slices = sk.channel_slices()
    for joint, sl in enumerate(slices):
        for col, name in zip(range(sl.start, sl.stop), sk.channels[joint]):
            if name in ("Yrotation", "Zrotation") or (name == "Xposition" and sk.parents[joint] < 0):
                values[:, col] = -values[:, col]
    swapped = values.copy()
    for a, b in mirror_pairs(sk.names, prefixes):
        if sk.channels[a] != sk.channels[b]:
            raise MotionError(f"{motion.source}: {sk.names[a]} and {sk.names[b]} have different channels")
        swapped[:, slices[b]] = values[:, slices[a]]
        swapped[:, slices[a]] = values[:, slices[b]]
    return replace(motion, values=swapped)


def time_scale(motion: Motion, speed: float) -> Motion:
    """Play `speed` times as fast (0.5 = half speed, twice the frames), same frame time.

    Channels are interpolated linearly between frames; angles are unwrapped first so a
    jump from 179 to -179 degrees interpolates through 180.
    """
    if speed <= 0:
        raise MotionError(f"speed must be positive, got {speed}")
    n = motion.frames
    out_frames = int(np.floor((n - 1) / speed)) + 1
    t = np.arange(out_frames) * speed
    sk = motion.skeleton
    values = motion.values.copy()
    rotation_cols = [c for j, sl in enumerate(sk.channel_slices())
                     for c, name in zip(range(sl.start, sl.stop), sk.channels[j]) if name.endswith("rotation")]
    values[:, rotation_cols] = np.rad2deg(np.unwrap(np.deg2rad(values[:, rotation_cols]), axis=0))
    i = np.minimum(np.floor(t).astype(np.int64), n - 2) if n > 1 else np.zeros(out_frames, np.int64)
    w = (t - i)[:, None]
    scaled = values[i] * (1 - w) + values[np.minimum(i + 1, n - 1)] * w
    return replace(motion, values=scaled)


def turn(motion: Motion, degrees: float, pivot_xz: tuple[float, float] = (0.0, 0.0)) -> Motion:
    """Turn the whole clip about the vertical through `pivot_xz` (file units) by `degrees`
    (from +Z towards +X). Only the root's channels change; it needs three rotation channels
    and X and Z position channels."""
    sk = motion.skeleton
    cmap = ChannelMap.of(sk)
    axes, cols = cmap.rot_axes[0], cmap.rot_cols[0]
    px, pz = cmap.pos_cols[0, 0], cmap.pos_cols[0, 2]
    if np.any(axes < 0) or len(set(axes.tolist())) != 3 or px < 0 or pz < 0:
        raise MotionError(f"{motion.source}: turning needs a root with X/Z positions and three rotation channels")
    yaw = axis_rotation(1, float(degrees))
    values = motion.values.copy()
    c, s = np.cos(np.deg2rad(degrees)), np.sin(np.deg2rad(degrees))
    x, z = values[:, px] - pivot_xz[0], values[:, pz] - pivot_xz[1]
    values[:, px] = pivot_xz[0] + c * x + s * z
    values[:, pz] = pivot_xz[1] - s * x + c * z
    for f in range(motion.frames):
        turned = matmul3(yaw, local_rotation(values[f], axes, cols))
        values[f, cols] = euler_from_matrix(turned, axes)
    return replace(motion, values=values)
