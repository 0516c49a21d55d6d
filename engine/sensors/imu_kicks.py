"""A foot IMU's swings as foot trajectories (the sensor note's section 5, after Yu, Huang
and Ma 2022 and zero-velocity updating, Foxlin 2005).

    rest        |gyro - bias| and ||accel| - 1 g| small over a window; a long rest gives
                the gyro bias and re-levels the attitude by gravity (yaw is kept)
    calibrate   the first long rest: yaw 0 is where the strap's forward axis points
    swing       onset when the low-passed |gyro - bias| passes onset_dps; end at the next
                rest; too short or too long swings are dropped
    attitude    gyro-only integration through the swing (tilt correction by the
                accelerometer is wrong under swing accelerations; drift in < 1.5 s is small)
    velocity    a_world = R a_sensor - g up, integrated from v = 0 at the onset, the residual
                at the end (where the foot is at rest again) removed linearly; then position

Output frame: the runtime's (metres, Y up, +Z the calibrated forward, +X to its left),
relative to where the foot rested before the swing.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from engine.linalg import rotations_between
from engine.sensors.imu import ImuSamples

G = 9.80665


@dataclass(frozen=True)
class ImuKickParams:
    rest_gyro_dps: float          # at rest |gyro - bias| stays below this ...
    rest_accel_g: float           # ... and ||accel| - 1 g| below this
    bias_rest_seconds: float      # a rest this long gives bias and gravity (the first calibrates)
    turn_gyro_dps: float          # |gyro - bias| below this is noise, not turning
    onset_dps: float              # low-passed |gyro - bias| above this starts a swing
    lowpass_hz: float
    end_rest_seconds: float       # rest this long ends a swing
    min_swing_seconds: float
    max_swing_seconds: float
    forward_axis: tuple[float, float, float]  # sensor axis along the foot, toward the toes


@dataclass(frozen=True)
class FootSwing:
    t: np.ndarray                 # (n,) seconds, device clock
    position: np.ndarray          # (n, 3) metres, relative to the resting foot, runtime axes
    velocity: np.ndarray          # (n, 3) m/s
    peak_speed: float             # m/s
    direction: float              # degrees from forward (toward +X) of the velocity at peak speed
    duration: float               # s
    clipped: int                  # samples at a sensor's full scale


def _rodrigues(w: np.ndarray, dt: float) -> np.ndarray:
    """The rotation of angular velocity w (rad/s, body frame) over dt."""
    angle = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) * dt
    if angle < 1e-12:
        return np.eye(3)
    k = w * (dt / angle)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * (kx @ kx)


def levelled(up_sensor: np.ndarray, forward_sensor: np.ndarray) -> np.ndarray:
    """Sensor-to-runtime rotation with `up_sensor` to +Y and `forward_sensor`, flattened, to +Z."""
    y = up_sensor / np.linalg.norm(up_sensor)
    z = forward_sensor - np.dot(forward_sensor, y) * y
    z /= np.linalg.norm(z)
    return np.array([np.cross(y, z), y, z])  # rows: the runtime axes in sensor coordinates


class ImuKickEstimator:
    """Feed samples in arrival order; finished swings come out."""

    def __init__(self, params: ImuKickParams):
        self.p = params
        self.bias = [0.0, 0.0, 0.0]              # deg/s
        self.attitude: np.ndarray | None = None   # sensor -> runtime; None until calibrated
        self.last_t: float | None = None
        self.level = 0.0                          # low-passed |gyro - bias|, deg/s
        self.rest_run: list = []                  # (accel, gyro) of the current rest
        self.rest_time = 0.0
        self.settled = False                      # this rest has given bias and gravity
        self.swing: list | None = None            # (t, accel, R, clipped, at rest) of the swing so far
        self.need_rest = False                    # after a dropped swing: wait for rest
        self.recent: deque = deque(maxlen=64)     # the same of the last samples, for the onset
        self.rejected = 0                         # swings dropped for their length or for NaN

    def push(self, s: ImuSamples) -> list[FootSwing]:
        out = []
        # Plain floats per sample: a sample at rest costs a few float operations.
        for t, a, g, c in zip(s.t.tolist(), s.accel.tolist(), s.gyro.tolist(), s.clipped.tolist()):
            swing = self._sample(t, a, g, c)
            if swing is not None:
                out.append(swing)
        return out

    def _sample(self, t: float, accel: list, gyro: list, clipped: bool) -> FootSwing | None:
        p = self.p
        if not (math.isfinite(t) and all(map(math.isfinite, accel)) and all(map(math.isfinite, gyro))):
            return None
        dt = 0.0 if self.last_t is None else t - self.last_t
        if dt < 0.0:
            return None
        self.last_t = t
        b = self.bias
        wx, wy, wz = gyro[0] - b[0], gyro[1] - b[1], gyro[2] - b[2]
        rate = math.sqrt(wx * wx + wy * wy + wz * wz)
        alpha = 1.0 - math.exp(-2.0 * math.pi * p.lowpass_hz * dt) if dt > 0 else 1.0
        self.level += alpha * (rate - self.level)
        g_norm = math.sqrt(accel[0] * accel[0] + accel[1] * accel[1] + accel[2] * accel[2])
        at_rest = rate < p.rest_gyro_dps and abs(g_norm - 1.0) < p.rest_accel_g
        if self.attitude is not None and dt > 0 and rate > p.turn_gyro_dps:  # slower is noise
            self.attitude = self.attitude @ _rodrigues(np.deg2rad([wx, wy, wz]), dt)
        if at_rest:
            self.rest_run.append((accel, gyro))
            self.rest_time += dt
        else:
            self.rest_run, self.rest_time, self.settled = [], 0.0, False
        if self.rest_time >= p.bias_rest_seconds and self.swing is None and not self.settled:
            self._settle()
            self.settled = True
        entry = (t, accel, self.attitude, clipped, at_rest)
        if self.swing is None:
            self.recent.append(entry)
            if self.need_rest and self.rest_time >= p.end_rest_seconds:
                self.need_rest = False
            if self.attitude is not None and self.level > p.onset_dps and not self.need_rest:
                start = max((i for i, e in enumerate(self.recent) if e[4]), default=0)
                self.swing = list(self.recent)[start:]
            return None
        self.swing.append(entry)
        if self.rest_time >= p.end_rest_seconds:
            swing, self.swing = self.swing, None
            self.recent.clear()
            return self._integrate(swing)
        if t - self.swing[0][0] > p.max_swing_seconds + p.end_rest_seconds:
            self.swing, self.need_rest = None, True  # no new swing until the foot rests again
            self.rejected += 1
        return None

    def _settle(self) -> None:
        """A long rest: gyro bias and gravity from it; the first one sets yaw 0."""
        acc = np.mean([a for a, _ in self.rest_run], axis=0)
        self.bias = np.mean([g for _, g in self.rest_run], axis=0).tolist()
        if self.attitude is None:
            self.attitude = levelled(acc, np.asarray(self.p.forward_axis, np.float64))
        else:  # re-level: turn the measured up onto +Y, keep the heading
            up_world = self.attitude @ (acc / np.linalg.norm(acc))
            self.attitude = rotations_between(up_world[None], np.array([[0.0, 1.0, 0.0]]))[0] @ self.attitude

    def _integrate(self, swing: list) -> FootSwing | None:
        t = np.array([e[0] for e in swing])
        duration = t[-1] - t[0]
        if not (self.p.min_swing_seconds <= duration <= self.p.max_swing_seconds + self.p.end_rest_seconds):
            self.rejected += 1
            return None
        acc_world = np.array([e[2] @ e[1] for e in swing]) * G - np.array([0.0, G, 0.0])
        dt = np.diff(t)
        v = np.concatenate([[np.zeros(3)], np.cumsum((acc_world[1:] + acc_world[:-1]) * 0.5 * dt[:, None], axis=0)])
        v -= ((t - t[0]) / duration)[:, None] * v[-1]          # zero velocity at both ends
        x = np.concatenate([[np.zeros(3)], np.cumsum((v[1:] + v[:-1]) * 0.5 * dt[:, None], axis=0)])
        speed = np.linalg.norm(v, axis=1)
        peak = int(np.argmax(speed))
        direction = math.degrees(math.atan2(v[peak, 0], v[peak, 2]))
        return FootSwing(t, x, v, float(speed[peak]), direction, float(duration), sum(e[3] for e in swing))
