"""Hit sections of a hit bone's height and speed curves (Choi et al. 2019, section 3).

    F_H  height peaks: frames higher than both neighbours and above a threshold height
    F_S  speed peaks: local maxima of speed, at least a minimum speed; of two peaks in one
         flight of the foot closer than a merge distance only the faster is kept
    S_B  the hittable section, between an F_H and its neighbouring F_S
    S_H  the hit motion section: from the lowest frame before its F_H to the lowest after
    S_L  link sections: what lies between hit sections and at the ends

One speed peak is one strike. A ground kick has a height peak on each side of it (the
backswing and the follow-through); both neighbour the same F_S, so they form one hit
whose S_H runs from the lowest frame before the first peak to the lowest after the last,
and whose S_B is the swing from the F_H before the F_S to the F_S (or, when the foot is
still rising at the speed peak, from the F_S to the F_H after it). S_H is widened where
needed to contain its S_B. Frames are indices into the curves; sections are [first, last].

"Lowest" is where the foot is back down: at most `landed_height` high and no longer
falling. Peaks are grouped only within one flight of the foot (no landed frame between
them), so a foot's flat-topped swing or a follow-through's second bump stays one kick,
and nothing after the landing can change it.

The same functions run offline on clips and online on the user's stream (causally: a
hit is final once the foot is back down and the frames the smoothing needs have arrived).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.ecs.jit import kernel
from engine.motion.pose_features import align_to_facing


@dataclass(frozen=True)
class HitParams:
    height_smoothing_frames: int  # centred moving-average window (odd, 1 = none)
    speed_smoothing_frames: int
    height_threshold: float       # metres
    min_peak_speed: float         # m/s
    merge_peaks_frames: int       # two F_S closer than this: keep the faster
    max_hit_gap_frames: int       # an F_H farther than this from every F_S forms no hit
    descent_epsilon: float        # metres per frame: a slower fall ends the descent to S_H's ends ...
    landed_height: float          # metres: ... once the foot is no higher than this
    landed_speed: float           # m/s: a foot this low and no faster is down (between two flights)


@dataclass(frozen=True)
class Hit:
    S_H: tuple[int, int]
    S_B: tuple[int, int]
    F_H: tuple[int, ...]   # the height peaks of this hit
    F_S: int               # its speed peak


@kernel
def smooth(x, window):
    """Centred moving average with the ends held (window odd; 1 returns a copy)."""
    n = x.shape[0]
    half = window // 2
    out = np.empty(n)
    for i in range(n):
        acc = 0.0
        for k in range(i - half, i + half + 1):
            acc += x[min(max(k, 0), n - 1)]
        out[i] = acc / (2 * half + 1)
    return out


@kernel
def local_maxima(x, floor):
    """Frames higher than the previous frame and at least the next, and >= floor."""
    out = []
    for i in range(1, x.shape[0] - 1):
        if x[i] > x[i - 1] and x[i] >= x[i + 1] and x[i] >= floor:
            out.append(i)
    return np.array(out, np.int64)


@kernel
def merge_close_peaks(peaks, values, distance, landings):
    """Of two neighbouring peaks closer than `distance` with no landing between them, keep
    only the higher, repeatedly. landings: the running count of landed frames (landing_counts)."""
    kept = list(peaks)
    changed = True
    while changed:
        changed = False
        for k in range(len(kept) - 1):
            if kept[k + 1] - kept[k] < distance and landings[kept[k + 1] + 1] == landings[kept[k]]:
                if values[kept[k]] >= values[kept[k + 1]]:
                    kept.pop(k + 1)
                else:
                    kept.pop(k)
                changed = True
                break
    return np.array(kept, np.int64)


@kernel
def descend(height, down, start, step, stop, epsilon):
    """Walk from a height peak `start` in direction `step` to where the foot is back down:
    on past every frame at which it is not `down` (a peak's flat top and a follow-through's
    second bump are still the kick), then on while the curve falls by more than `epsilon`
    per frame. The tolerance makes the end independent of the sampling rate and of a
    sensor's jitter (a 30 Hz stream resampled to 120 Hz has none of the millimetre
    wiggles that stop a strict descent)."""
    f = start
    while f + step != stop and (not down[f] or height[f + step] < height[f] - epsilon):
        f += step
    return f


@kernel
def down_frames(smooth_height, smooth_speed, landed_height, landed_speed):
    """Frames at which the foot is down: low and slow (a ground kick's swing passes low but
    fast), on the smoothed curves."""
    return (smooth_height <= landed_height) & (smooth_speed <= landed_speed)


@kernel
def landing_counts(down):
    """(frames + 1,) how many frames before each one the foot is down: frames a <= b have no
    landing between them when counts[b + 1] == counts[a]."""
    counts = np.zeros(down.shape[0] + 1, np.int64)
    for i in range(down.shape[0]):
        counts[i + 1] = counts[i] + down[i]
    return counts


def find_hits(height: np.ndarray, speed: np.ndarray, p: HitParams) -> tuple[np.ndarray, np.ndarray, list[Hit]]:
    """(F_H, F_S, hits) of one curve pair."""
    fh, fs, owner, table, _ = hit_table(height, speed, *hit_numbers(p))
    return fh, fs, [Hit((int(a), int(b)), (int(c), int(d)), tuple(int(f) for f in fh[owner == j]), int(fs[j]))
                    for a, b, c, d, j in table]


def hit_numbers(p: HitParams) -> tuple:
    """HitParams in hit_table's order."""
    return (p.height_smoothing_frames, p.speed_smoothing_frames, p.height_threshold, p.min_peak_speed,
            p.merge_peaks_frames, p.max_hit_gap_frames, p.descent_epsilon, p.landed_height, p.landed_speed)


# hit_table's rows: S_H's first and last frames, S_B's, and the row of its F_S in F_S
SH_FIRST, SH_LAST, SB_FIRST, SB_LAST, FS_ROW = range(5)


@kernel
def hit_table(height, speed, height_smoothing, speed_smoothing, height_threshold, min_peak_speed, merge_frames,
              max_gap, epsilon, landed_height, landed_speed):
    """The analysis of one curve pair: (F_H, F_S, for each F_H the row in F_S of the speed
    peak it belongs to (-1: none), the hits (n, 5) in time order (SH_FIRST ... FS_ROW), the
    frames at which the foot is down).

    Each F_H neighbours its nearest F_S in the same flight of the foot (ties: the earlier),
    if that is within max_gap: what comes after the foot is back down is another strike,
    so a hit is settled once its foot lands. A hit overlapping an earlier one is the weaker
    reading and is dropped."""
    h = smooth(height, height_smoothing)
    s = smooth(speed, speed_smoothing)
    down = down_frames(h, s, landed_height, landed_speed)
    landings = landing_counts(down)
    fh = local_maxima(h, height_threshold)
    fs = merge_close_peaks(local_maxima(s, min_peak_speed), s, merge_frames, landings)
    owner = np.full(fh.shape[0], -1, np.int64)
    for i in range(fh.shape[0]):
        peak, best = fh[i], -1
        for j in range(fs.shape[0]):
            f = fs[j]
            if landings[max(f, peak) + 1] == landings[min(f, peak)] and (
                    best < 0 or abs(f - peak) < abs(fs[best] - peak)):
                best = j
        if best >= 0 and abs(fs[best] - peak) <= max_gap:
            owner[i] = best
    table = np.empty((fs.shape[0], 5), np.int64)
    n, last = 0, h.shape[0]
    for j in range(fs.shape[0]):
        first_peak, last_peak, before = -1, -1, -1
        for i in range(fh.shape[0]):
            if owner[i] == j:
                if first_peak < 0:
                    first_peak = fh[i]
                last_peak = fh[i]
                if fh[i] <= fs[j]:
                    before = fh[i]
        if first_peak < 0:
            continue
        b0, b1 = (before, fs[j]) if before >= 0 else (fs[j], first_peak)
        lo = descend(h, down, first_peak, -1, -1, epsilon)
        hi = descend(h, down, last_peak, 1, last, epsilon)
        a, b = min(lo, b0), max(hi, b1)
        if n and a <= table[n - 1, SH_LAST]:
            continue
        table[n, SH_FIRST], table[n, SH_LAST], table[n, SB_FIRST], table[n, SB_LAST], table[n, FS_ROW] = a, b, b0, b1, j
        n += 1
    return fh, fs, owner, table[:n], down


def link_sections(first: int, last: int, hits: list[Hit], min_frames: int) -> list[tuple[int, int]]:
    """S_L: the spans of [first, last] outside every S_H that are at least min_frames long."""
    out, start = [], first
    for hit in hits:
        if hit.S_H[0] - start >= min_frames:
            out.append((start, hit.S_H[0] - 1))
        start = hit.S_H[1] + 1
    if last + 1 - start >= min_frames:
        out.append((start, last))
    return out


def resample(curve: np.ndarray, samples: int) -> np.ndarray:
    """`samples` points of a (frames, ...) curve, evenly spaced in time, ends included."""
    t = np.linspace(0.0, curve.shape[0] - 1, samples)
    i = np.minimum(np.floor(t).astype(np.int64), curve.shape[0] - 2) if curve.shape[0] > 1 else np.zeros(samples, np.int64)
    w = (t - i).reshape((-1,) + (1,) * (curve.ndim - 1))
    if curve.shape[0] == 1:
        return np.repeat(curve, samples, axis=0)
    return curve[i] * (1 - w) + curve[i + 1] * w


def motion_vector(foot: np.ndarray, root: np.ndarray, facing: np.ndarray, samples: int) -> np.ndarray:
    """The hit bone's displacement over a section, relative to the moving root, in the kick's
    facing frame: (samples, 3), the first row zero.

    foot, root: (frames, 3) positions; facing: unit (x, z), the kick's (pose_features.held_facing).
    """
    rel = foot - np.column_stack([root[:, 0], np.zeros(root.shape[0]), root[:, 2]])
    return resample(align_to_facing(rel - rel[0], facing), samples)


def arc_timing(foot: np.ndarray, fps: float, samples: int) -> np.ndarray:
    """Seconds from the section start at which the foot has covered k/(samples-1) of its path."""
    step = np.linalg.norm(np.diff(foot, axis=0), axis=1)
    travelled = np.concatenate([[0.0], np.cumsum(step)])
    if travelled[-1] <= 0:
        return np.linspace(0.0, (foot.shape[0] - 1) / fps, samples)
    targets = np.linspace(0.0, travelled[-1], samples)
    return np.interp(targets, travelled, np.arange(foot.shape[0]) / fps)
