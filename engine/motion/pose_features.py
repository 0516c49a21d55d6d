"""Root-aligned pose features for motion matching (Clavet 2016; Choi et al. 2019, Eq. 1).

The root frame of a pose puts the root's ground projection at the origin and its facing
along +Z. Facing is read from the hips: forward = up x (right hip - left hip), on the
ground plane. Features are the positions and velocities of a few main bones in that
frame, so they do not change when a clip is turned about the vertical or moved across
the floor.
"""

from __future__ import annotations

import numpy as np


def facing_from_hips(left_hip: np.ndarray, right_hip: np.ndarray) -> np.ndarray:
    """Unit (x, z) forward per frame from (frames, 3) hip positions."""
    across = right_hip - left_hip
    forward = np.column_stack([across[:, 2], -across[:, 0]])  # (0,1,0) x across, on the ground
    return forward / np.linalg.norm(forward, axis=1, keepdims=True)


def held_facing(facing: np.ndarray, last: int, frames: int) -> np.ndarray:
    """The unit (x, z) mean of (frames, 2) facings over `frames` frames up to and including
    `last`: a kick's facing, the same for a clip and a user's stream. A sensor's jitter
    turns any one frame's facing by degrees; the mean over the run-up holds it."""
    mean = facing[max(0, last - frames):last + 1].mean(axis=0)
    return mean / max(float(np.linalg.norm(mean)), 1e-9)


def align_to_facing(vectors: np.ndarray, facing: np.ndarray) -> np.ndarray:
    """Turn (..., 3) world vectors about Y so that `facing` becomes +Z.

    facing: unit (x, z), shaped to broadcast against the vectors' leading axes.
    """
    fx, fz = facing[..., 0], facing[..., 1]
    x, z = vectors[..., 0], vectors[..., 2]
    return np.stack([x * fz - z * fx, vectors[..., 1], x * fx + z * fz], axis=-1)


def pose_features(positions: np.ndarray, velocities: np.ndarray, root: int, left_hip: int, right_hip: int,
                  bones: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per frame: (bone positions (F, B, 3), bone velocities (F, B, 3), facing (F, 2)) in the root frame."""
    facing = facing_from_hips(positions[:, left_hip], positions[:, right_hip])
    ground = positions[:, root].copy()
    ground[:, 1] = 0.0
    rel = positions[:, bones] - ground[:, None, :]
    per_bone = facing[:, None, :]
    return align_to_facing(rel, per_bone), align_to_facing(velocities[:, bones], per_bone), facing
