"""What an animator sees wrong in a motion, measured on joint positions (frames, joints, 3),
metres, Y up, one frame per tick. `footvolley qa` runs these on exported scenes; the
tests run them on cases with known answers.

    stance       a toe below stance_height for at least stance_seconds (a planted foot)
    drift        how far a toe moves horizontally from where its stance began, at most
    slip         a toe's horizontal move in one tick, inside a stance
    lowest       the lowest joint, and the frames where some joint is below a floor limit
    pop          a frame where a joint moves more than factor x the most that joint moves in
                 one tick anywhere in the source clips
    clearance    the ball's centre within radius + margin of a bone (a segment from a joint
                 to its parent): the ball in a body
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.ecs.jit import kernel


def runs(mask: np.ndarray, min_length: int) -> list[tuple[int, int]]:
    """[(first, last)] of every run of True in `mask` at least min_length long."""
    m = np.concatenate([[False], np.asarray(mask, np.bool_), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2]) if b - a >= min_length]


def stances(toe: np.ndarray, height: float, min_frames: int) -> list[tuple[int, int]]:
    """The stances of one toe (frames, 3): below `height` for at least min_frames."""
    return runs(toe[:, 1] < height, min_frames)


def horizontal(d: np.ndarray) -> np.ndarray:
    return np.hypot(d[..., 0], d[..., 2])


def stance_drift(toe: np.ndarray, stance_runs: list[tuple[int, int]]) -> np.ndarray:
    """Per stance: the farthest the toe gets, horizontally, from where the stance began (m)."""
    return np.array([horizontal(toe[a:b + 1] - toe[a]).max() for a, b in stance_runs], np.float64)


def stance_slip(toe: np.ndarray, stance_runs: list[tuple[int, int]]) -> np.ndarray:
    """Every tick's horizontal toe move inside the stances (m per tick)."""
    moves = [horizontal(np.diff(toe[a:b + 1], axis=0)) for a, b in stance_runs if b > a]
    return np.concatenate(moves) if moves else np.zeros(0)


def joint_steps(positions: np.ndarray) -> np.ndarray:
    """(frames - 1, joints): how far each joint moves from one frame to the next (m)."""
    return np.linalg.norm(np.diff(positions, axis=0), axis=2)


def step_limits(positions: np.ndarray, segment_starts: np.ndarray) -> np.ndarray:
    """(joints,): the most each joint moves in one frame within the source clips (the
    frames from one segment start to the next are one clip; no step across a boundary)."""
    steps = joint_steps(positions)
    crossing = np.asarray(segment_starts, np.int64)
    crossing = crossing[(crossing > 0) & (crossing < positions.shape[0])] - 1
    steps[crossing] = 0.0
    return steps.max(axis=0)


def pop_frames(positions: np.ndarray, limits: np.ndarray, factor: float) -> np.ndarray:
    """Frames (the later of each step) where some joint moves more than factor x its limit."""
    over = joint_steps(positions) > factor * limits[None, :]
    return np.flatnonzero(over.any(axis=1)) + 1


@kernel
def segment_distance(point, a, b):
    """The distance from a point (3,) to the segment a-b (each (3,)): to its nearest point."""
    ab0, ab1, ab2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    ap0, ap1, ap2 = point[0] - a[0], point[1] - a[1], point[2] - a[2]
    t = (ap0 * ab0 + ap1 * ab1 + ap2 * ab2) / max(ab0 * ab0 + ab1 * ab1 + ab2 * ab2, 1e-18)
    t = min(max(t, 0.0), 1.0)
    d0, d1, d2 = ap0 - t * ab0, ap1 - t * ab1, ap2 - t * ab2
    return np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


def bones_of(parents: np.ndarray, positions: np.ndarray, min_length: float = 1e-6) -> np.ndarray:
    """The joints j whose bone (parent(j) -> j) has length: the segments of a body."""
    j = np.flatnonzero(np.asarray(parents) >= 0)
    rest = np.linalg.norm(positions[0, j] - positions[0, np.asarray(parents)[j]], axis=1)
    return j[rest > min_length]


@dataclass(frozen=True)
class Clearance:
    """The ball's least clearance from one player's body per frame, and the bone it is nearest."""
    gap: np.ndarray      # (frames,) distance from the ball's centre to the nearest bone, m
    bone: np.ndarray     # (frames,) the joint ending that bone


def clearance(ball: np.ndarray, positions: np.ndarray, parents: np.ndarray, bones: np.ndarray,
              excluded: np.ndarray | None = None) -> Clearance:
    """The ball (frames, 3) against one body (frames, joints, 3), over the bones listed;
    excluded (frames, joints) bool masks bones out (a player's own contact)."""
    if excluded is None:
        excluded = np.zeros(positions.shape[:2], np.bool_)
    gap, bone = _nearest_bones(np.ascontiguousarray(ball, np.float64), np.ascontiguousarray(positions, np.float64),
                               np.asarray(parents, np.int64), np.asarray(bones, np.int64),
                               np.ascontiguousarray(excluded, np.bool_))
    return Clearance(gap=gap, bone=bone)


@kernel
def _nearest_bones(ball, positions, parents, bones, excluded):
    """clearance's loop: per frame the nearest bone not excluded (inf and the first bone when all are)."""
    gap = np.full(ball.shape[0], np.inf)
    bone = np.full(ball.shape[0], bones[0], np.int64)
    for i in range(ball.shape[0]):
        for j in bones:
            if excluded[i, j]:
                continue
            d = segment_distance(ball[i], positions[i, parents[j]], positions[i, j])
            if d < gap[i]:
                gap[i], bone[i] = d, j
    return gap, bone


def percentiles(values: np.ndarray) -> dict:
    """median, p95, max and count of a sample (None when it is empty)."""
    v = np.asarray(values, np.float64)
    if not v.shape[0]:
        return {"median": None, "p95": None, "max": None, "count": 0}
    return {"median": float(np.median(v)), "p95": float(np.percentile(v, 95)), "max": float(v.max()),
            "count": int(v.shape[0])}
