"""Online hit detection on a user's motion stream (Choi et al. 2019, section 4).

The stream (root, hips and feet positions at the sensor's rate, 30 to 120 Hz) is
resampled onto the simulation's frame grid by linear interpolation, then the same F_H /
F_S / S_H analysis as the offline clips runs on a sliding window, so a user's kick is cut
exactly as a clip's would be. A hit section is final, and reported once, when nothing
still to come can change it: the foot is back down (the analysis groups peaks only
within one flight of the foot) and its last frame has been followed by one that no
longer falls (plus the height smoothing's look-ahead). So a kick is reported the frame
after its foot lands.

Both feet are watched; where sections of the two feet overlap, the faster one is the
kick (the other foot's is the plant step), so a section is also held until the other
foot has been down since it ended: a hop of the plant foot waits for the kick beside it.

The first `calibration_seconds` are a stance: they give the user's leg length (root to
foot) and, unless given, the forward direction (the user faces the sensor). Kicks are cut,
and their features measured, at the database's body size, so every user's kick is cut as
the clips are; the speed and height thresholds must hold there and in the user's own
motion as measured, so a small user's slow step, scaled up, is no kick.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.ecs.jit import kernel
from engine.motion.hit_analysis import SH_FIRST, SH_LAST, HitParams, hit_numbers, hit_table
from engine.motion.kick_matching import KickFeatures, kick_features
from engine.motion.kinematics import point_speed
from engine.motion.placement import yaw_degrees
from engine.motion.pose_features import facing_from_hips, held_facing

JOINTS = ("root", "left_hip", "right_hip", "left_foot", "right_foot")
ROOT, LEFT_HIP, RIGHT_HIP, LEFT_FOOT, RIGHT_FOOT = range(5)
FEET = (("left", LEFT_FOOT), ("right", RIGHT_FOOT))
# Plausibility, not tuning: what a person in front of a sensor can be.
MAX_COORDINATE = 1_000.0  # m: a joint farther from the sensor's origin is a broken sample
LEG_RANGE = (0.3, 2.5)    # m: a standing person's root-to-toe distance (the stance calibration)


@dataclass(frozen=True)
class UserKick:
    foot: str
    first_frame: int          # S_H on the resampled grid (frame k is at start + k / fps)
    last_frame: int
    final_frame: int          # the frame whose arrival made it final
    v_max: float              # m/s, the foot's peak speed over S_H as the user moved it
    features: KickFeatures    # at the database's body size, for matching


class DetectorState:
    """The detector's whole state, as plain attributes. The game keeps it in a component
    row instead, so snapshots carry it (components.user.UserStream: its samples taken by
    take_stream_samples on the columns, the analysis given the row as a RowCopy)."""

    def __init__(self, window_frames: int, forward_yaw: float | None = None):
        self.frames = np.zeros((window_frames, len(JOINTS), 3))
        self.count = self.base = self.rejected = 0
        self.start_time = self.last_time = 0.0
        self.last_joints = np.zeros((len(JOINTS), 3))
        self.has_last = False
        self.scale = 0.0
        self.forward_yaw = 0.0 if forward_yaw is None else float(forward_yaw)
        self.forward_known = forward_yaw is not None
        self.reported_left = self.reported_right = -1


class OnlineHitDetector:
    def __init__(self, params: HitParams, fps: float, samples: int, db_leg_length: float,
                 calibration_seconds: float, facing_seconds: float, state):
        self.params = params
        self.fps = float(fps)
        self.samples = samples
        self.db_leg = db_leg_length
        self.calibration_frames = max(2, int(round(calibration_seconds * fps)))
        self.facing_frames = int(round(facing_seconds * fps))
        self.s = state
        self.capacity = state.frames.shape[0]
        if self.capacity < 2 * self.calibration_frames:
            raise ValueError("the stream window must hold at least two calibration periods")
        self._lookahead = params.height_smoothing_frames // 2 + 1
        self._hit_numbers = hit_numbers(params)
        self._gate = analysis_gate(params)

    def push(self, t: float, joints: np.ndarray) -> list[UserKick]:
        """One sample: joints (5, 3) in metres, Y up, in JOINTS order. Returns kicks now final."""
        s = self.s
        joints = np.asarray(joints, np.float64)
        if joints.shape != (len(JOINTS), 3):
            s.rejected += 1
            return []
        _, due, s.has_last, s.count, s.base, s.start_time, s.last_time, s.rejected = take_samples(
            np.array([float(t)]), joints[None], s.frames, s.last_joints, bool(s.has_last), int(s.count), int(s.base),
            float(s.start_time), float(s.last_time), int(s.rejected), self.fps, float(s.scale), int(s.reported_left),
            int(s.reported_right), *self._gate)
        return self.analyse() if due else []

    def analyse(self) -> list[UserKick]:
        """After a sample that asked for it (take_samples): calibrate from the stance, or cut
        the kicks now final."""
        s = self.s
        if s.scale == 0.0:
            if s.base + s.count < self.calibration_frames:
                return []
            stance = s.frames[:s.count]
            legs = np.concatenate([np.linalg.norm(stance[:, f] - stance[:, ROOT], axis=1) for _, f in FEET])
            leg = float(np.median(legs))
            if not LEG_RANGE[0] <= leg <= LEG_RANGE[1]:  # no person stood there: start the stream again
                s.rejected += s.count
                s.count, s.base, s.has_last = 0, 0, False
                return []
            s.scale = self.db_leg / leg   # the stream stays as measured; _detect scales what it cuts
            if not s.forward_known:
                s.forward_yaw = float(yaw_degrees(facing_from_hips(stance[:, LEFT_HIP],
                                                                   stance[:, RIGHT_HIP]).mean(axis=0)))
                s.forward_known = True
            s.reported_left = s.reported_right = s.base + s.count - 1  # nothing from the stance
            if not self._may_have_new_hit():   # (take_samples asked before there was a scale to gate by)
                return []
        return self._detect()

    def _may_have_new_hit(self) -> bool:
        """Whether some foot may have a hit not reported yet (may_have_new_hit)."""
        s = self.s
        half, threshold = self._gate
        return may_have_new_hit(s.frames, int(s.count), int(s.reported_left) - int(s.base),
                                int(s.reported_right) - int(s.base), half, float(s.scale), threshold)

    def _analysed_from(self) -> int:
        return analysed_from(int(self.s.count), self.capacity)

    def _detect(self) -> list[UserKick]:
        s = self.s
        lo = self._analysed_from()
        newest = s.count - 1 - lo
        sections, peaks, feet_down = feet_sections(s.frames, lo, int(s.count), float(s.scale), self.fps,
                                                   *self._hit_numbers)
        found = [("left" if joint == LEFT_FOOT else "right", joint, (a, b), v_max)
                 for (joint, a, b), v_max in zip(sections.tolist(), peaks.tolist())]
        down = {LEFT_FOOT: feet_down[0], RIGHT_FOOT: feet_down[1]}
        buf = None   # the window at the database's body size, for a kick now final
        out = []
        for foot, joint, (a, b), v_max in found:
            first, last = s.base + lo + a, s.base + lo + b
            other = RIGHT_FOOT if joint == LEFT_FOOT else LEFT_FOOT
            settled = b + self._lookahead <= newest and bool(down[other][b:newest + 1].any())
            reported = f"reported_{foot}"
            if first <= getattr(s, reported) or not settled or a == 0:
                continue  # already told, not final yet, or cut by the window's start
            setattr(s, reported, last)
            if any(f != foot and g0 <= b and a <= g1 and v > v_max for f, _, (g0, g1), v in found):
                continue  # the other foot's overlapping section is faster: this is the plant step
            if buf is None:
                buf = s.frames[lo:s.count] * s.scale
            facing = held_facing(facing_from_hips(buf[:a + 1, LEFT_HIP], buf[:a + 1, RIGHT_HIP]), a, self.facing_frames)
            features = kick_features(foot, buf[a:b + 1, joint], buf[a:b + 1, ROOT], facing, self.fps,
                                     self.samples, 1.0, s.forward_yaw)
            out.append(UserKick(foot=foot, first_frame=first, last_frame=last, final_frame=s.base + lo + newest,
                                v_max=v_max / s.scale, features=features))
        return out


@kernel
def feet_sections(frames, lo, count, scale, fps, height_smoothing, speed_smoothing, height_threshold, min_peak_speed,
                  merge_frames, max_gap, epsilon, landed_height, landed_speed):
    """Both feet's S_H in window rows [lo, count), cut at the database's body size (the
    rows times `scale`, as its clips are), that are kicks also as the user moved: a small
    user's slow step, scaled up, is none. Returns (foot joint, first, last row from lo)
    (n, 3), the left foot's first; their peak speeds (at the database's size); the rows
    at which each foot (left, right) is down (2, rows)."""
    rows = count - lo
    sections, peaks = np.empty((2 * rows, 3), np.int64), np.empty(2 * rows)
    down = np.zeros((2, rows), np.bool_)
    n = 0
    for f in range(2):
        joint = LEFT_FOOT if f == 0 else RIGHT_FOOT
        pos = frames[lo:count, joint] * scale
        speed = point_speed(pos, fps)
        _, _, _, hits, foot_down = hit_table(pos[:, 1], speed, height_smoothing, speed_smoothing, height_threshold,
                                             min_peak_speed, merge_frames, max_gap, epsilon, landed_height,
                                             landed_speed)
        down[f, :] = foot_down
        for h in range(hits.shape[0]):
            a, b = hits[h, SH_FIRST], hits[h, SH_LAST]
            v_max = speed[a:b + 1].max()
            if v_max >= min_peak_speed * scale and pos[a:b + 1, 1].max() >= height_threshold * scale:
                sections[n, 0], sections[n, 1], sections[n, 2], peaks[n] = joint, a, b, v_max
                n += 1
    return sections[:n], peaks[:n], down


REJECTED, NO_NEW_FRAME, APPENDED = -1, 0, 1   # what take_sample did with a sample


def analysis_gate(params: HitParams) -> tuple[int, float]:
    """may_have_new_hit's numbers: the height smoothing's half width, the height threshold."""
    return params.height_smoothing_frames // 2, params.height_threshold


@kernel
def analysed_from(count, capacity):
    """The window row the analysis starts at. Only the newest half of the window is
    analysed: it is what the window keeps after sliding (two seconds at 120 Hz), and a
    kick with its settling time is well under one."""
    return max(0, count - capacity // 2)


@kernel
def take_samples(ts, joints, frames, last_joints, has_last, count, base, start_time, last_time, rejected, fps, scale,
                 reported_left, reported_right, half, threshold):
    """Samples (times ts, joints (n, 5, 3)) into the window in order (take_sample; one with
    a time that is not finite is rejected too), until one whose new frame asks for the
    analysis: the stream is not calibrated yet (scale 0), or some foot may have a hit not
    reported yet (may_have_new_hit; most samples come between kicks). Returns (samples
    taken, whether the last asks for the analysis, has_last, count, base, start_time,
    last_time, rejected)."""
    for k in range(ts.shape[0]):
        taken = REJECTED
        if np.isfinite(ts[k]):
            taken, count, base, start_time, last_time = take_sample(ts[k], joints[k], frames, last_joints, has_last,
                                                                    count, base, start_time, last_time, fps)
        if taken == REJECTED:
            rejected += 1
            continue
        has_last = True
        if taken == APPENDED and (scale == 0.0 or may_have_new_hit(frames, count, reported_left - base,
                                                                   reported_right - base, half, scale, threshold)):
            return k + 1, True, has_last, count, base, start_time, last_time, rejected
    return ts.shape[0], False, has_last, count, base, start_time, last_time, rejected


@kernel
def take_stream_samples(ts, joints, row, frames, last_joints, has_last, count, base, start_time, last_time, rejected,
                        scale, reported_left, reported_right, fps, half, threshold):
    """take_samples on row `row` of a stream's columns (components.user.UserStream's), in
    place: (samples taken, whether the last asks for the analysis)."""
    taken, due, has_last[row], count[row], base[row], start_time[row], last_time[row], rejected[row] = take_samples(
        ts, joints, frames[row], last_joints[row], has_last[row], count[row], base[row], start_time[row], last_time[row],
        rejected[row], fps, scale[row], reported_left[row], reported_right[row], half, threshold)
    return taken, due


@kernel
def take_sample(t, joints, frames, last_joints, has_last, count, base, start_time, last_time, fps):
    """One sample (time t, joints (5, 3)) into the resampled window `frames` (rows
    [0, count); row r is grid frame base + r, at start_time + (base + r) / fps): each grid
    time in (last_time, t] gets the joints interpolated linearly from the last sample's
    (`last_joints`, updated in place); the first sample starts the grid. A full window first
    drops its older half. A sample out of order, or with a joint farther than MAX_COORDINATE
    or not finite, is rejected. Returns (REJECTED | NO_NEW_FRAME | APPENDED, count, base,
    start_time, last_time)."""
    for j in range(joints.shape[0]):
        for a in range(3):
            if not abs(joints[j, a]) <= MAX_COORDINATE:   # (false for a NaN too)
                return REJECTED, count, base, start_time, last_time
    if not has_last:
        count, base = _appended(frames, count, base, joints)
        last_joints[:] = joints
        return APPENDED, count, base, t, t
    if t <= last_time:
        return REJECTED, count, base, start_time, last_time
    j0 = last_joints.copy()
    last_joints[:] = joints
    frame = np.empty_like(joints)
    taken = NO_NEW_FRAME
    k = base + count   # the next grid frame (sliding keeps base + count)
    while start_time + k / fps <= t + 1e-12:
        w = (start_time + k / fps - last_time) / (t - last_time)
        for j in range(joints.shape[0]):
            for a in range(3):
                frame[j, a] = j0[j, a] + (joints[j, a] - j0[j, a]) * w
        count, base = _appended(frames, count, base, frame)
        taken = APPENDED
        k += 1
    return taken, count, base, start_time, t


@kernel
def _appended(frames, count, base, frame):
    """(count, base) once `frame` is on the window; a full window first drops its older half."""
    if count == frames.shape[0]:
        keep = frames.shape[0] // 2
        frames[:keep] = frames[count - keep:count].copy()
        base += count - keep
        count = keep
    frames[count] = frame
    return count + 1, base


@kernel
def may_have_new_hit(frames, count, left_reported, right_reported, half, scale, threshold):
    """Whether some foot may have a hit not reported yet (its last reported S_H frame is on
    window row left_reported or right_reported), so the analysis runs only then: a new
    hit's first F_H comes after the foot's reported frame, and as a height smoothed over
    2 half + 1 frames it is at least `threshold`, so some frame within `half` of it (and
    in the analysed rows, analysed_from) is that high."""
    lo = analysed_from(count, frames.shape[0])
    for joint, reported in ((LEFT_FOOT, left_reported), (RIGHT_FOOT, right_reported)):
        for row in range(max(lo, reported + 1 - half), count):
            if frames[row, joint, 1] * scale >= threshold:
                return True
    return False
