"""A sensor's samples as the user's body: the five joints the online hit detector reads.

Skeleton sources give the five joints directly; a native camera frame is levelled by the
floor found in the stance (the lowest foot over the calibration time). A foot IMU gives
swings (engine.sensors.imu_kicks); it drives a virtual body: hips and the other foot
still, the strapped foot resting on the floor and moving along each swing, the hips
turned to the swing's direction so the detector reads the kick's direction as a facing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from engine.sensors.imu import ImuSamples
from engine.sensors.imu_kicks import FootSwing, ImuKickEstimator, ImuKickParams
from engine.sensors.sources import SkeletonSample, Source


@dataclass(frozen=True)
class BodyParams:
    estimator: ImuKickParams     # the foot IMU's swing estimator
    foot_clearance: float        # m, a resting foot's joint above the floor
    hip_width: float             # m, the virtual body's
    hold_seconds: float          # a virtual body's rest samples wait this long (a swing may still claim them)
    rest_rate_hz: float          # rest samples per second between swings


class FloorLeveller:
    """Holds a native skeleton stream until the stance has shown where the floor is."""

    def __init__(self, calibration_seconds: float, clearance: float):
        self.calibration_seconds, self.clearance = calibration_seconds, clearance
        self.floor: float | None = None
        self._held: list[tuple[float, np.ndarray]] = []

    def push(self, t: float, joints: np.ndarray) -> list[tuple[float, np.ndarray]]:
        if self.floor is None:
            self._held.append((t, joints))
            if t - self._held[0][0] < self.calibration_seconds:
                return []
            self.floor = min(float(j[3:, 1].min()) for _, j in self._held) - self.clearance
            held, self._held = self._held, []
            return [(s, j - [0.0, self.floor, 0.0]) for s, j in held]
        return [(t, joints - [0.0, self.floor, 0.0])]


class VirtualBody:
    """The five user joints of a person known only by one foot's IMU."""

    def __init__(self, params: BodyParams, foot: str, leg_length: float):
        self.estimator = ImuKickEstimator(params.estimator)
        self.foot = foot
        self.hold = params.hold_seconds
        self.rest_step = 1.0 / params.rest_rate_hz
        self.half_hips = params.hip_width / 2
        self.clearance = params.foot_clearance
        self.root_height = params.foot_clearance + math.sqrt(max(leg_length ** 2 - self.half_hips ** 2, 1e-6))
        self.facing = 0.0                     # degrees from forward toward +X (left)
        self.foot_spot = np.zeros(3)          # where the strapped foot rests, relative to its stance
        self._held: list[float] = []          # times of rest samples not yet sent
        self._last_rest: float | None = None

    def push(self, samples: ImuSamples) -> list[tuple[float, np.ndarray]]:
        out = []
        for swing in self.estimator.push(samples):
            out += self._swing(swing)
        est = self.estimator
        t = float(samples.t[-1])
        if est.attitude is not None and est.swing is None and (self._last_rest is None
                                                              or t - self._last_rest >= self.rest_step):
            self._held.append(t)
            self._last_rest = t
        while self._held and t - self._held[0] >= self.hold:
            s = self._held.pop(0)
            out.append((s, self.pose(np.zeros(3))))
        return out

    def _swing(self, swing: FootSwing) -> list[tuple[float, np.ndarray]]:
        self.facing = swing.direction
        held = [s for s in self._held if s < swing.t[0]]
        self._held = []
        out = [(s, self.pose(np.zeros(3))) for s in held]
        out += [(float(t), self.pose(p)) for t, p in zip(swing.t, swing.position)]
        end = swing.position[-1]
        self.foot_spot = self.foot_spot + np.array([end[0], 0.0, end[2]])
        self._last_rest = float(swing.t[-1])
        return out

    def pose(self, foot_offset: np.ndarray) -> np.ndarray:
        """root, left hip, right hip, left foot, right foot for the strapped foot at
        foot_offset from its spot, hips turned to the current facing."""
        yaw = math.radians(self.facing)
        left = np.array([math.cos(yaw), 0.0, -math.sin(yaw)]) * self.half_hips
        root = np.array([0.0, self.root_height, 0.0])
        ground = np.array([0.0, self.clearance, 0.0])
        strapped_side = left if self.foot == "left" else -left
        strapped = ground + strapped_side + self.foot_spot + foot_offset
        other = ground - strapped_side
        feet = (strapped, other) if self.foot == "left" else (other, strapped)
        return np.array([root, root + left, root - left, feet[0], feet[1]])


class BodyStream:
    """One source's samples as the user's five joints (root, left hip, right hip, left
    foot, right foot; metres, Y up, on a levelled floor), timed from its first sample."""

    def __init__(self, source: Source, params: BodyParams, foot: str, leg_length: float,
                 calibration_seconds: float):
        self.source = source
        self.leveller = FloorLeveller(calibration_seconds, params.foot_clearance)
        self.body = VirtualBody(params, foot, leg_length)
        self._t0: float | None = None
        self.sent = 0

    def poll(self, now: float) -> list[tuple[float, np.ndarray]]:
        """Poll the source at `now`: (seconds since the stream's first sample, (5, 3) joints)."""
        timed = []
        for sample in self.source.poll(now):
            if isinstance(sample, SkeletonSample):
                timed += [(sample.t, sample.joints)] if sample.levelled else self.leveller.push(sample.t, sample.joints)
            else:
                timed += self.body.push(sample)
        if timed and self._t0 is None:
            self._t0 = timed[0][0]
        self.sent += len(timed)
        t0 = 0.0 if self._t0 is None else self._t0
        return [(t - t0, joints) for t, joints in timed]
