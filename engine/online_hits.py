"""Online hit detection on a user's motion stream (Choi et al. 2019, section 4).

The stream (root, hips and feet positions at the sensor's rate, 30 to 120 Hz) is
resampled onto the simulation's frame grid by linear interpolation, then the same F_H /
F_S / S_H analysis as the offline clips runs on a sliding window, so a user's kick is cut
exactly as a clip's would be. A hit section is final, and reported once, when nothing
still to come can change it: its last frame has been followed by one that no longer
falls (plus the height smoothing's look-ahead), and it is far enough past its F_S that no
later height peak could join it (max_hit_gap_frames) and no faster speed peak could
replace it (merge_peaks_frames). Usually the section's end comes last, so a kick is
reported the tick after it ends; a kick with a short follow-through waits for the gap.

Both feet are watched; where sections of the two feet overlap, the faster one is the
kick (the other foot's is the plant step).

The first `calibration_seconds` are a stance: they give the user's leg length (root to
foot, so kicks are scaled to the database's body size) and, unless given, the forward
direction (the user faces the sensor).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .hit_analysis import HitParams, find_hits
from .kick_matching import KickFeatures, kick_features
from .kinematics import central_velocity
from .pose_features import facing_from_hips, yaw_degrees

JOINTS = ("root", "left_hip", "right_hip", "left_foot", "right_foot")
ROOT, LEFT_HIP, RIGHT_HIP, LEFT_FOOT, RIGHT_FOOT = range(5)
FEET = (("left", LEFT_FOOT), ("right", RIGHT_FOOT))


@dataclass(frozen=True)
class UserKick:
    foot: str
    first_frame: int          # S_H on the resampled grid (frame k is at start + k / fps)
    last_frame: int
    final_frame: int          # the frame whose arrival made it final
    features: KickFeatures


class OnlineHitDetector:
    def __init__(self, params: HitParams, fps: float, window_seconds: float, samples: int, db_leg_length: float,
                 calibration_seconds: float = 1.0, forward_yaw: float | None = None):
        self.params = params
        self.fps = float(fps)
        self.samples = samples
        self.db_leg = db_leg_length
        self.calibration_frames = max(2, int(round(calibration_seconds * fps)))
        self.forward_yaw = forward_yaw
        self.scale = None                                  # database leg / user leg, after calibration
        self.capacity = max(int(window_seconds * fps), 4 * self.calibration_frames)
        self.frames = np.zeros((self.capacity, len(JOINTS), 3))
        self.count = 0                                     # frames in the buffer
        self.base = 0                                      # grid index of buffer row 0
        self.start_time = None
        self.last = None                                   # (time, joints) of the newest sample
        self.rejected = 0                                  # samples out of order or not finite
        self._reported = {foot: -1 for foot, _ in FEET}    # last S_H frame reported per foot
        self._lookahead = params.height_smoothing_frames // 2 + 1
        # Frames after F_S before its group is settled (see the module's text).
        self._settle = max(params.max_hit_gap_frames + 1,
                           params.merge_peaks_frames + params.speed_smoothing_frames // 2 + 1)

    def push(self, t: float, joints: np.ndarray) -> list[UserKick]:
        """One sample: joints (5, 3) in metres, Y up, in JOINTS order. Returns kicks now final."""
        joints = np.asarray(joints, np.float64)
        if joints.shape != (len(JOINTS), 3) or not np.all(np.isfinite(joints)) or not np.isfinite(t):
            self.rejected += 1
            return []
        if self.last is None:
            self.start_time, self.last = t, (t, joints)
            self._append(joints)
            return self._calibrate_and_detect()
        t0, j0 = self.last
        if t <= t0:
            self.rejected += 1
            return []
        added = False
        while True:  # every grid time in (t0, t]
            g = self.start_time + (self.base + self.count) / self.fps
            if g > t + 1e-12:
                break
            w = (g - t0) / (t - t0)
            self._append((j0 + (joints - j0) * w) * (self.scale or 1.0))
            added = True
        self.last = (t, joints)
        return self._calibrate_and_detect() if added else []

    def _append(self, frame: np.ndarray) -> None:
        if self.count == self.capacity:
            keep = self.capacity // 2  # slide: drop the older half
            self.frames[:keep] = self.frames[self.count - keep:self.count]
            self.base += self.count - keep
            self.count = keep
        self.frames[self.count] = frame
        self.count += 1

    def _calibrate_and_detect(self) -> list[UserKick]:
        if self.scale is None:
            if self.base + self.count < self.calibration_frames:
                return []
            stance = self.frames[:self.count]
            legs = np.concatenate([np.linalg.norm(stance[:, f] - stance[:, ROOT], axis=1) for _, f in FEET])
            # From now on the stream is at the database's body size, so the analysis's
            # thresholds (metres, m/s) mean the same for every user.
            self.scale = self.db_leg / float(np.median(legs))
            self.frames[:self.count] *= self.scale
            if self.forward_yaw is None:
                self.forward_yaw = float(yaw_degrees(facing_from_hips(stance[:, LEFT_HIP],
                                                                      stance[:, RIGHT_HIP]).mean(axis=0)))
            self._reported = {foot: self.base + self.count - 1 for foot, _ in FEET}  # nothing from the stance
        return self._detect()

    def _detect(self) -> list[UserKick]:
        buf = self.frames[:self.count]
        newest = self.count - 1
        found = []  # (foot, joint, hit, v_max) of both feet
        for foot, joint in FEET:
            pos = np.ascontiguousarray(buf[:, joint])
            speed = np.linalg.norm(central_velocity(pos, self.fps), axis=1)
            for h in find_hits(pos[:, 1], speed, self.params)[2]:
                found.append((foot, joint, h, float(speed[h.S_H[0]:h.S_H[1] + 1].max())))
        out = []
        for foot, joint, h, v_max in found:
            first, last = self.base + h.S_H[0], self.base + h.S_H[1]
            settled = h.S_H[1] + self._lookahead <= newest and h.F_S + self._settle <= newest
            if first <= self._reported[foot] or not settled or h.S_H[0] == 0:
                continue  # already told, not final yet, or cut by the window's start
            self._reported[foot] = last
            if any(f != foot and g.S_H[0] <= h.S_H[1] and h.S_H[0] <= g.S_H[1] and v > v_max
                   for f, _, g, v in found):
                continue  # the other foot's overlapping section is faster: this is the plant step
            a, b = h.S_H
            facing = facing_from_hips(buf[a:a + 1, LEFT_HIP], buf[a:a + 1, RIGHT_HIP])[0]
            features = kick_features(foot, buf[a:b + 1, joint], buf[a:b + 1, ROOT], facing, self.fps,
                                     self.samples, 1.0, self.forward_yaw)
            out.append(UserKick(foot, first, last, self.base + newest, features))
        return out
