"""Synthetic sensor data from the real clips: what a foot IMU or a body tracker would have
sent while the captured actor kicked. Used by the tests marked `synthetic`.

IMU (the sensor note's 6.2 point 5): a_s = R^T (p'' + g up) in g, w the body-frame angular
velocity of the foot in deg/s, both taken at the clip's 120 fps and resampled to the
device's rate, then bias, noise, quantisation and clipping of the device.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine.motion.bvh import read_bvh
from engine.motion.hit_analysis import find_hits
from engine.motion.kinematics import central_velocity, motion_positions, point_speed
from engine.motion.motion_edit import crop, mirror, turn
from engine.sensors.imu_kicks import G

DATA = Path(__file__).resolve().parents[2] / "data"
METRES_PER_UNIT = 0.05644
MIRROR = [("Left", "Right"), ("L", "R")]


@dataclass
class Kick:
    fps: float
    positions: np.ndarray      # (F, J, 3) all joints, metres
    rotations: np.ndarray      # (F, J, 3, 3)
    names: list
    toe: int                   # the hit bone (toe tip) index
    S_H: tuple[int, int]
    v_max: float               # over S_H, m/s
    foot: str


def real_kick(clip: str = "10_01", frames=(1, 801), mirrored: bool = False, degrees: float = 0.0) -> Kick:
    motion = crop(read_bvh(DATA / "mocap" / f"{clip}.bvh"), *frames)
    if mirrored:
        motion = mirror(motion, MIRROR)
    if degrees:
        motion = turn(motion, degrees)
    pos, rot = motion_positions(motion, METRES_PER_UNIT)
    names = list(motion.skeleton.names)
    foot = "left" if mirrored else "right"
    toe = names.index("LeftToeBase_End" if mirrored else "RightToeBase_End")
    fps = 1.0 / motion.frame_time
    from game.config import load_motions
    params = load_motions().hit
    speed = point_speed(pos[:, toe], fps)
    hits = find_hits(pos[:, toe, 1], speed, params)[2]
    best = max(hits, key=lambda h: speed[h.S_H[0]:h.S_H[1] + 1].max())
    return Kick(fps, pos, rot, names, toe, best.S_H, float(speed[best.S_H[0]:best.S_H[1] + 1].max()), foot)


def angular_velocity(rot: np.ndarray, fps: float) -> np.ndarray:
    """Body-frame angular velocity (F, 3) rad/s of rotations (F, 3, 3), central differences."""
    rel = np.einsum("fji,fjk->fik", rot[:-1], rot[1:])       # R_k^T R_k+1
    angle = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
    axis = np.stack([rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0], rel[:, 1, 0] - rel[:, 0, 1]], 1)
    s = np.sin(angle)
    w = np.where(s[:, None] > 1e-9, axis * (angle / (2 * np.maximum(s, 1e-12)))[:, None], axis / 2) * fps
    mid = np.concatenate([w[:1], (w[1:] + w[:-1]) / 2, w[-1:]])
    return mid


def mounted(rot: np.ndarray, along: np.ndarray) -> np.ndarray:
    """Sensor frames on the foot with the sensor's +x along `along` (the toe direction in the
    joint's local frame), so the strap's forward axis is the foot's."""
    x = along / np.linalg.norm(along)
    helper = np.array([0.0, 1.0, 0.0]) if abs(x[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    z = np.cross(x, helper)
    z /= np.linalg.norm(z)
    m = np.column_stack([x, np.cross(z, x), z])               # sensor axes in joint coordinates
    return rot @ m


def held(track: np.ndarray, before: int, after: int) -> np.ndarray:
    """The track with its first and last frames held still for `before` and `after` frames."""
    return np.concatenate([np.repeat(track[:1], before, 0), track, np.repeat(track[-1:], after, 0)])


def imu_signal(pos: np.ndarray, rot: np.ndarray, fps: float, rate: float):
    """(t, accel g, gyro deg/s) of a sensor at positions (F, 3) with frames (F, 3, 3), at `rate`."""
    acc_world = central_velocity(central_velocity(pos, fps), fps)
    acc_world[:, 1] += G
    a_s = np.einsum("fji,fj->fi", rot, acc_world) / G
    w = np.rad2deg(angular_velocity(rot, fps))
    t_src = np.arange(pos.shape[0]) / fps
    t = np.arange(0.0, t_src[-1], 1.0 / rate)
    def interp(x):
        return np.column_stack([np.interp(t, t_src, x[:, k]) for k in range(3)])
    return t, interp(a_s), interp(w)


def quantised(values: np.ndarray, lsb: float, bias: np.ndarray, noise: float, rng) -> np.ndarray:
    """Device counts: scaled, biased, noisy, rounded and clipped to int16."""
    raw = (values + bias) * lsb + rng.normal(0.0, noise, values.shape)
    return np.clip(np.round(raw), -32767, 32767)


@dataclass
class ImuTrack:
    position: np.ndarray       # (F, 3) of the sensor (at the hit bone), 120 fps
    frames: np.ndarray         # (F, 3, 3) sensor axes, +x along the foot
    fps: float
    v_max: float               # the kick's true peak hit-bone speed
    direction: float           # true direction of the velocity at peak, from the foot's rest heading
    foot: str


def _yaw(v) -> float:
    return float(np.degrees(np.arctan2(v[0], v[2])))


def imu_track(kick: Kick, rest_before: float = 1.5, rest_after: float = 0.6, margin: int = 30,
              speed: float = 1.0) -> ImuTrack:
    """The hit bone over the kick's S_H (and `margin` frames either side), held still before
    and after, with a sensor strapped along the foot; played `speed` times as fast (the
    frames are then 1 / (fps * speed) apart: speeds scale by `speed`, accelerations by its
    square)."""
    a, b = kick.S_H
    lo, hi = max(0, a - margin), min(kick.positions.shape[0], b + margin)
    toe_base = kick.names.index(kick.names[kick.toe].replace("_End", ""))
    rot = kick.rotations[:, kick.toe]
    along = rot[lo].T @ (kick.positions[lo, kick.toe] - kick.positions[lo, toe_base])
    frames = mounted(rot, along)
    fps = kick.fps * speed
    before, after = int(rest_before * fps), int(rest_after * fps)
    pos = held(kick.positions[lo:hi, kick.toe], before, after)
    frames = held(frames[lo:hi], before, after)
    v = central_velocity(np.ascontiguousarray(kick.positions[:, kick.toe]), kick.fps)
    peak = a + int(np.argmax(np.linalg.norm(v[a:b + 1], axis=1)))
    rest_forward = frames[0] @ np.array([1.0, 0.0, 0.0])
    direction = (_yaw(v[peak]) - _yaw(rest_forward) + 180.0) % 360.0 - 180.0
    return ImuTrack(pos, frames, fps, kick.v_max * speed, direction, kick.foot)


def angle_gap(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


USER_BONES = ("Hips", "LeftUpLeg", "RightUpLeg", "LeftToeBase_End", "RightToeBase_End")


def body_tracker_frames(kick: Kick, layout: int, rate: float = 30.0, jitter: float = 0.005, seed: int = 0,
                        yaw: float = 20.0, camera_height: float = 0.8, distance: float = 2.5):
    """SKF1 frames a body tracker would send of the whole clip: the user's joints placed in
    the layout (the hit bone as its foot joint), in its native camera frame, at `rate` with
    `jitter` metres of noise. Other joints are zero."""
    from engine.sensors import skeleton

    lay = skeleton.LAYOUTS[layout]
    cols = [kick.names.index(b) for b in USER_BONES]
    a = np.deg2rad(yaw)
    turn = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    rng = np.random.default_rng(seed)
    keep = np.arange(0, kick.positions.shape[0], kick.fps / rate).astype(int)
    frames = []
    for seq, f in enumerate(keep):
        world = kick.positions[f, cols] @ turn.T + np.array([0.0, -camera_height, distance])
        world = world + rng.normal(0.0, jitter, world.shape)
        native = world * np.array(lay.axes)      # the runtime-to-native map is its own inverse
        pos = np.zeros((lay.joints, 3))
        for k, j in enumerate((lay.left_hip, lay.right_hip, lay.left_foot, lay.right_foot)):
            pos[j] = native[k + 1]
        for j in lay.root:
            pos[j] = native[0] if len(lay.root) == 1 else pos[j]
        frames.append(skeleton.SkeletonFrame(layout, skeleton.NATIVE, 1, seq, int(round(f / kick.fps * 1e6)) + 5_000_000,
                                             np.arange(lay.joints), pos, np.full(lay.joints, 2, np.uint8)))
    return frames


def kick_direction(kick: Kick, stance_seconds: float = 0.8) -> float:
    """The kick's facing at its S_H start relative to the stance's, in degrees."""
    from engine.motion.placement import yaw_degrees
    from engine.motion.pose_features import facing_from_hips

    lh, rh = kick.names.index("LeftUpLeg"), kick.names.index("RightUpLeg")
    stance = int(stance_seconds * kick.fps)
    forward = yaw_degrees(facing_from_hips(kick.positions[:stance, lh], kick.positions[:stance, rh]).mean(axis=0))
    a = kick.S_H[0]
    at = yaw_degrees(facing_from_hips(kick.positions[a:a + 1, lh], kick.positions[a:a + 1, rh])[0])
    return float((at - forward + 180.0) % 360.0 - 180.0)
