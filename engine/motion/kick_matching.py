"""Matching a user's kick to the database's hit sections (Choi et al. 2019, Eq. 2).

    D_m = w_v |v_max - v'_max| + w_m sum_i |m_i - m'_i| + w_t sum_i |t_i - t'_i|

v_max is the hit bone's peak speed over S_H, m_i the motion-vector samples (hit-bone
displacement relative to the root, in the hips' facing held over the run-up to S_H) and
t_i the arc-length timing samples. The user's kick is first scaled to the database's body
size (leg length). Only sections of the same foot are candidates; the directional variant
is the one whose direction is nearest the user's facing relative to the calibrated forward,
and the kick's aim is that facing plus the matched section's own kick direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.motion.hit_analysis import arc_timing, motion_vector
from engine.motion.kinematics import point_speed
from engine.motion.motion_db import MatchWeights, MotionDatabase, side_of
from engine.motion.placement import wrap_degrees, yaw_degrees


@dataclass(frozen=True)
class KickFeatures:
    foot: str                 # "left" or "right"
    v_max: float              # m/s, at database scale
    motion: np.ndarray        # (samples, 3) m, at database scale
    timing: np.ndarray        # (samples,) s
    facing_yaw: float         # degrees, relative to the user's calibrated forward


@dataclass(frozen=True)
class KickMatch:
    hit: int                  # row of the database's hit table
    variant: int              # row of its variant table
    clip: int
    D_m: float
    aim: float                # degrees from the user's calibrated forward: where the kick sends the ball


def kick_features(foot: str, foot_pos: np.ndarray, root_pos: np.ndarray, facing: np.ndarray, fps: float,
                  samples: int, scale: float, forward_yaw: float) -> KickFeatures:
    """Features of one S_H of a stream at `fps`: positions (frames, 3) in metres; facing the
    unit (x, z) forward of the kick (held_facing); scale = database leg / user leg."""
    v_max = float(point_speed(foot_pos, fps).max())
    motion = motion_vector(foot_pos, root_pos, facing, samples) * scale
    timing = arc_timing(foot_pos, fps, samples)
    rel = wrap_degrees(float(yaw_degrees(facing)) - forward_yaw)
    return KickFeatures(foot, v_max * scale, motion, timing, rel)


def hit_sides(db: MotionDatabase, prefixes) -> np.ndarray:
    """The foot ("left" or "right") each hit section of the database kicks with."""
    return np.array([side_of(db.joint_names[b], prefixes) for b in db.hits.bone])


def distances(db: MotionDatabase, kick: KickFeatures, w: MatchWeights, prefixes) -> tuple[np.ndarray, np.ndarray]:
    """(candidate hit rows, their D_m): every section kicked with the user's foot."""
    rows = np.flatnonzero(hit_sides(db, prefixes) == kick.foot)
    d = (w.speed_weight * np.abs(db.hits.v_max[rows] - kick.v_max)
         + w.motion_weight * np.linalg.norm(db.hits.motion[rows] - kick.motion, axis=2).sum(axis=1)
         + w.timing_weight * np.abs(db.hits.timing[rows] - kick.timing).sum(axis=1))
    return rows, d


def match_kick(db: MotionDatabase, kick: KickFeatures, w: MatchWeights, prefixes) -> KickMatch | None:
    rows, d = distances(db, kick, w, prefixes)
    if rows.shape[0] == 0:
        return None
    best = int(np.argmin(d))  # ties: the first row, so the answer never depends on anything else
    hit = int(rows[best])
    clip = int(db.hits.clip[hit])
    aim = float(wrap_degrees(kick.facing_yaw + float(db.hits.kick_yaw[hit])))  # the matched kick's own direction
    return KickMatch(hit=hit, variant=db.nearest_variant(clip, kick.facing_yaw), clip=clip, D_m=float(d[best]), aim=aim)


class KickMatcher:
    """What matching needs, prepared once (a resource): the database, its spec, the
    database's leg length measured as a user's is (both feet, over the calibration time),
    and the foot each hit section kicks with."""

    def __init__(self, db, spec):
        self.db, self.spec = db, spec
        joints = [db.joint_names.index(j) for j in spec.user_joints]
        frames = int(round(spec.matching.calibration_seconds * float(db.clips.fps[0])))
        self.leg_length = db.leg_length((joints[3], joints[4]), frames)
        self.hit_sides = hit_sides(db, spec.mirror_prefixes)
