"""The motion database: clips x mirror x directions, their hit and link sections, pose
features and precomputed link transitions, built once and cached on disk.

Layout (all plain arrays; "frame" means a row of the concatenated base-clip frames):
    clips        one row per base clip (a source clip or its mirror, possibly time-scaled)
    values       (frames, channels) BVH channel values of every base clip, back to back
    positions    (frames, joints, 3) their forward kinematics, metres
    feat_pos/vel (frames, bones, 3) root-aligned pose features
    hits         one row per S_H, with its S_B, F_S, speed, class, motion vector
    links        one row per S_L
    T_from/T_to/T_cost (links, links) the best transition S_T of every ordered pair
    variants     one row per (base clip, direction): the yaw that turns the clip's forward
                 direction to the variant's direction

Directional variants are stored as a yaw, not as copies of the channels: turning a clip
about the vertical changes no root-aligned feature, no motion vector and no transition,
so those are computed once per base clip and shared by its eight directions.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import warnings
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from engine.ecs.atomic import atomic_path
from engine.ecs.jit import kernel
from engine.ecs.schema import ANY, Field, Table
from engine.motion.bvh import Motion, Skeleton, read_bvh
from engine.motion.errors import MotionError
from engine.motion.foot_ik import FootLockParams
from engine.motion.hit_analysis import Hit, HitParams, arc_timing, find_hits, link_sections, motion_vector
from engine.motion.kinematics import central_velocity, motion_positions
from engine.motion.motion_edit import crop, mirror, time_scale, turn
from engine.motion.placement import HitWindow, on_ground_point, turned_vectors, wrap_degrees, yaw_degrees
from engine.motion.pose_features import held_facing, pose_features
from engine.motion.transitions import best_transitions

FORMAT = "footvolley-motiondb/4"   # bump when the analysis changes what a database holds


@dataclass(frozen=True)
class ClipSpec:
    name: str
    path: str               # the BVH file
    first: int              # frames first..last of the file are used
    last: int
    hit_bone: str | None    # None for link-only clips (a walk, a stance)
    speed: float = 1.0      # < 1: a slower variant derived by time-scaling
    derived_from: str | None = None
    kick_class: str | None = None   # its kicks' class, where the user said (`clips add --class`); else by v_max


@dataclass(frozen=True)
class TransitionParams:
    window_frames: int
    stride_frames: int
    position_weight: float  # w_p
    velocity_weight: float  # w_v


@dataclass(frozen=True)
class MatchWeights:
    speed_weight: float          # w_v of D_m
    motion_weight: float         # w_m
    timing_weight: float         # w_t
    calibration_seconds: float   # the user's stance at the start of a stream


@dataclass(frozen=True)
class Playback:
    blend_half_life: float       # s, inertialization at a link transition
    hit_blend_half_life: float   # s, into a hit section
    return_speed: float          # m/s back towards the spot, when no hit is queued
    spot_radius: float           # m, the farthest a player may stray from its spot
    min_link_frames_played: int
    turn_rate: float             # degrees per second towards the next hit's facing
    approach_speed: float        # m/s towards where the next hit must start
    hit_pre_roll_frames: int     # a hit segment starts this long before its S_H, in the same clip
    face_hit_seconds: float      # a receiver faces the ball until this long before its hit, then the hit's facing
    planted_turn_rate: float     # degrees per second a player turns with both feet planted (about their midpoint)
    home_distance: float         # m: a player with no hit queued farther than this from its spot turns to walk back
    lift_lead_frames: int        # a lifted kick starts rising this long before its S_H (the foot's last step)
    lift_fall_frames: int        # ... and comes down over at least this long after its contact
    run_up_margin: float         # m: a planned run-up keeps this far inside spot_radius (the blend's residual)
    look_ahead_frames: int       # a transition is judged by where its motion takes the root this far on ...
    goal_weight: float           # ... at this cost (D_p units) per metre outside home or off the next hit's start
    foot_weight: float           # D_p units per metre a transition lands a planted foot away from where it was
    early_entry_frames: int      # a queued hit may be entered up to this many frames before its start ...
    entry_rate: float            # ... when the way to where it has the root, per frame of run-up left, is at most this (m) ...
    entry_turn: float            # ... and this near in facing (degrees) to where its lead-in is then
    walk_turn_rate: float        # degrees per second a player turns to walk to where its hit is entered
    correction_lead_frames: int  # a run-up's correction is complete this many frames before its contact ...
    correction_min_frames: int   # ... when that leaves it at least this many frames to be spread over
    body_margin: float           # m: a planned flight keeps the ball this far from every body ...
    own_contact_frames: int      # ... but the passer's and receiver's kicking legs this near their contacts ...
    body_retry_ticks: tuple[int, ...]   # ... else these flight times longer (or shorter) are tried ...
    body_retry_hits: int         # ... and the receiver's other hits, this many; the clearest is kept ...
    body_unplayable: float       # m: ... unless an attack's clearest comes nearer a bone than this: a winner then
    winner_miss: float           # m: a winner is aimed this far beside where the receiver's foot would meet it


@dataclass(frozen=True)
class MotionSpec:
    source: str                               # the data file the spec was read from
    metres_per_unit: float
    root: str
    left_hip: str
    right_hip: str
    mirror_prefixes: tuple[tuple[str, str], ...]
    feature_bones: tuple[str, ...]
    default_hit_bone: str                     # for analysing a file that is not one of the clips
    user_joints: tuple[str, ...]              # the skeleton's joints matching a user stream's five
    clips: tuple[ClipSpec, ...]
    hit: HitParams
    motion_samples: int
    facing_seconds: float                     # a kick's facing: the hips' mean over this long up to its S_H
    min_link_frames: int
    classes: tuple[tuple[str, float], ...]    # (name, highest v_max of the class), ascending
    directions: tuple[float, ...]             # degrees from +Z towards +X
    transition: TransitionParams
    matching: MatchWeights
    playback: Playback
    foot_lock: FootLockParams

    def fingerprint(self) -> str:
        """Hash of every parameter and the bytes of every clip file: the cache key."""
        digests = {}
        for path in {c.path for c in self.clips}:
            with open(path, "rb") as f:
                digests[path] = hashlib.sha256(f.read()).hexdigest()
        spec = asdict(self)
        spec.pop("source")
        spec.pop("matching")  # used at run time only: they change nothing in the database
        spec.pop("playback")
        spec.pop("foot_lock")
        spec.pop("user_joints")
        for clip in spec["clips"]:  # by content, not location: a moved checkout keeps its cache
            clip["path"] = digests[clip["path"]]
        return hashlib.sha256((FORMAT + json.dumps(spec, sort_keys=True)).encode()).hexdigest()

    def class_of(self, clip: ClipSpec, v_max: float) -> int:
        """A clip's kick's class: the one its clip names, else the one its speed falls in."""
        return [name for name, _ in self.classes].index(clip.kick_class) if clip.kick_class else self.classify(v_max)

    def classify(self, v_max: float) -> int:
        for i, (_, top) in enumerate(self.classes):
            if v_max <= top:
                return i
        return len(self.classes) - 1


class ClipTable(Table):
    """One row per base clip: a source clip or its mirror, possibly time-scaled."""
    mirrored = Field(np.bool_)
    derived = Field(np.bool_)          # a time-scaled copy of another clip
    speed = Field(np.float64)          # its time scale (1 for a source clip)
    forward_yaw = Field(np.float64)    # degrees: the circular mean of its facings
    hit_bone = Field(np.int64)         # -1 for a link-only clip
    file_first = Field(np.int64)       # its first frame in its BVH file
    fps = Field(np.float64)


class HitTable(Table):
    """One row per hit section S_H, with its S_B, F_S, speed, class and motion vector."""
    clip = Field(np.int64)
    first = Field(np.int64)            # S_H, database frames
    last = Field(np.int64)
    S_B_first = Field(np.int64)        # S_B: the downswing from F_H to F_S
    S_B_last = Field(np.int64)
    F_S = Field(np.int64)              # the speed peak's frame (the strike)
    peak_frame = Field(np.int64)
    v_max = Field(np.float64)          # m/s, the hit bone's peak speed over S_H
    travel_time = Field(np.float64)    # s, the section's length
    kick_class = Field(np.int64)       # a row of class_names
    bone = Field(np.int64)             # the hit bone's joint
    kick_yaw = Field(np.float64)       # degrees: the kick's direction from the clip's forward
    motion = Field(np.float64, (ANY, 3))  # the motion vector's samples (D_m)
    timing = Field(np.float64, (ANY,))    # their arc-length timing (D_m)


class LinkTable(Table):
    """One row per link section S_L."""
    clip = Field(np.int64)
    first = Field(np.int64)
    last = Field(np.int64)


class VariantTable(Table):
    """One row per (base clip, direction): the yaw that turns the clip's forward to it."""
    clip = Field(np.int64)
    direction = Field(np.float64)      # degrees from +Z towards +X
    yaw = Field(np.float64)


_TABLES = (("clip_", "clips", ClipTable), ("hit_", "hits", HitTable), ("link_", "links", LinkTable),
           ("variant_", "variants", VariantTable))


@kernel
def placed_joint(positions, clip_start, clip_stop, lo, hi, joint, root, fps, c, s, stand_x, stand_z):
    """MotionDatabase.placed of database frames lo..hi-1 of a clip (clip_start..clip_stop-1):
    the joint's positions turned (c, s) and put with the root's ground point at frame lo on
    (stand_x, stand_z), and its velocities (central differences inside the clip) turned."""
    pad_lo, pad_hi = max(lo - 1, clip_start), min(hi + 1, clip_stop)
    pos = np.ascontiguousarray(positions[pad_lo:pad_hi, joint])
    vel = central_velocity(pos, fps)[lo - pad_lo:hi - pad_lo]
    placed = on_ground_point(pos[lo - pad_lo:hi - pad_lo], positions[lo, root, 0], positions[lo, root, 2], c, s,
                             stand_x, stand_z)
    return placed, turned_vectors(vel, c, s)


@dataclass
class MotionDatabase:
    """The database: frame arrays (a row per frame of the concatenated base clips), typed
    tables of clips, hit and link sections and variants, and the S_T table. `arrays` holds
    everything flat, as the cache file stores it."""

    spec_key: str
    joint_names: list[str]
    channel_names: list[list[str]]
    class_names: list[str]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    clip_names: list[str] = field(default_factory=list)
    build_seconds: float = 0.0
    clips: ClipTable = field(init=False)
    hits: HitTable = field(init=False)
    links: LinkTable = field(init=False)
    variants: VariantTable = field(init=False)

    def __post_init__(self) -> None:
        a = self.arrays
        for prefix, name, table in _TABLES:
            setattr(self, name, table(**{f.name: a[prefix + f.name] for f in table.fields}))
        self.values = a["values"]              # (frames, channels) BVH channel values
        self.positions = a["positions"]        # (frames, joints, 3) m
        self.feat_pos = a["feat_pos"]          # (frames, bones, 3) root-aligned pose features
        self.feat_vel = a["feat_vel"]
        self.facing = a["facing"]              # (frames, 2) unit ground facing
        self.clip_start = a["clip_start"]      # (clips + 1,) each clip's first frame, then the end
        self.F_H, self.F_S = a["F_H"], a["F_S"]
        self.T_from, self.T_to, self.T_cost = a["T_from"], a["T_to"], a["T_cost"]  # S_T per pair of S_L
        self.skeleton_parents = a["skeleton_parents"]
        self.skeleton_offsets = a["skeleton_offsets"]
        self.skeleton_is_end = a["skeleton_is_end"]
        self.root = int(np.flatnonzero(self.skeleton_parents < 0)[0])   # the root joint
        # each clip's directional variants (rows of `variants`) and their directions, looked up per kick
        self._variant_rows = [np.flatnonzero(self.variants.clip == c) for c in range(self.clips.forward_yaw.shape[0])]
        self._variant_directions = [self.variants.direction[rows] for rows in self._variant_rows]
        self.hits_of_class = [np.flatnonzero(self.hits.kick_class == k) for k in range(len(self.class_names))]

    def counts(self) -> dict[str, int]:
        return {
            "clips": int(self.clips.mirrored.shape[0]),
            "source_clips": int(np.sum(~self.clips.mirrored & ~self.clips.derived)),
            "derived_clips": int(np.sum(self.clips.derived)),
            "variants": int(self.variants.clip.shape[0]),
            "frames": int(self.values.shape[0]),
            "hit_sections": int(self.hits.clip.shape[0]),
            "link_sections": int(self.links.clip.shape[0]),
            "transitions": int(np.isfinite(self.T_cost).sum()),
        }

    def nbytes(self) -> int:
        return int(sum(a.nbytes for a in self.arrays.values()))

    def clip_frames(self, clip: int) -> slice:
        return slice(int(self.clip_start[clip]), int(self.clip_start[clip + 1]))

    def leg_length(self, feet: tuple[int, int], frames: int) -> float:
        """Median root-to-foot distance of both feet over the first `frames` frames of the
        first link section (a stance): the size user kicks are scaled to. A user is measured
        the same way over the same time while standing (engine.online_hits)."""
        first = int(self.links.first[0])
        last = min(int(self.links.last[0]), first + frames - 1)
        span = self.positions[first:last + 1]
        d = np.concatenate([np.linalg.norm(span[:, f] - span[:, self.root], axis=1) for f in feet])
        return float(np.median(d))

    def skeleton(self) -> Skeleton:
        return Skeleton(list(self.joint_names), self.skeleton_parents.astype(np.int32), self.skeleton_offsets,
                        [tuple(c) for c in self.channel_names], self.skeleton_is_end)

    def motion(self, clip: int) -> Motion:
        """A base clip as a Motion (its channels as stored)."""
        return Motion(self.skeleton(), 1.0 / float(self.clips.fps[clip]), self.values[self.clip_frames(clip)].copy(),
                      f"motiondb:{self.clip_names[clip]}")

    def placed(self, clip: int, frames: slice, joint: int, facing_yaw: float, stand_xz) -> tuple[np.ndarray, np.ndarray]:
        """World positions and velocities of one joint over some frames of a clip, with the
        clip turned so its forward direction is `facing_yaw` (degrees from +Z towards +X)
        and moved so the root's ground point at the first frame is at `stand_xz`."""
        base = self.clip_frames(clip)
        c, s = self.clip_turn(clip, facing_yaw)
        return placed_joint(self.positions, base.start, base.stop, base.start + frames.start, base.start + frames.stop,
                            joint, self.root, float(self.clips.fps[clip]), c, s, float(stand_xz[0]), float(stand_xz[1]))

    def clip_turn(self, clip: int, facing_yaw: float) -> tuple[float, float]:
        """R(yaw)'s cosine and sine that turn `clip` to face `facing_yaw` (degrees)."""
        a = np.deg2rad(facing_yaw - float(self.clips.forward_yaw[clip]))
        return float(np.cos(a)), float(np.sin(a))

    def on_stand(self, pos: np.ndarray, frame: int, clip: int, facing_yaw: float, stand_xz) -> np.ndarray:
        """Database positions (n, 3) of `clip` placed as `placed` places them: turned so the
        clip faces `facing_yaw`, the root's ground point at database frame `frame` on `stand_xz`."""
        root = self.positions[frame, self.root]
        c, s = self.clip_turn(clip, facing_yaw)
        return on_ground_point(np.ascontiguousarray(pos), float(root[0]), float(root[2]), c, s, float(stand_xz[0]),
                               float(stand_xz[1]))

    def nearest_variant(self, clip: int, direction: float) -> int:
        """The clip's directional variant whose direction is nearest `direction` (degrees)."""
        return int(nearest_direction(self._variant_rows[clip], self._variant_directions[clip], float(direction)))

    def hit_window(self, hit: int, facing_yaw: float, stand_xz):
        """The hit bone over a hit's S_B, placed in the world (see `placed`)."""
        clip = int(self.hits.clip[hit])
        start = int(self.clip_start[clip])
        frames = slice(int(self.hits.S_B_first[hit]) - start, int(self.hits.S_B_last[hit]) - start + 1)
        pos, vel = self.placed(clip, frames, int(self.hits.bone[hit]), facing_yaw, stand_xz)
        return HitWindow(pos, vel)

    def variant_motion(self, variant: int) -> Motion:
        """A directional variant materialised: its clip turned by the variant's yaw about the
        clip's first root position."""
        clip = int(self.variants.clip[variant])
        m = self.motion(clip)
        sk = m.skeleton
        px, pz = (sk.channel_slices()[0].start + sk.channels[0].index(a) for a in ("Xposition", "Zposition"))
        return turn(m, float(self.variants.yaw[variant]), (float(m.values[0, px]), float(m.values[0, pz])))


@kernel
def nearest_direction(rows: np.ndarray, directions: np.ndarray, direction: float) -> int:
    """The row whose direction (degrees) is nearest `direction` (ties: the first): a kick asks
    it once for its variant, on the planner's path, where an array's worth of numpy calls costs
    ten times the search."""
    best, best_gap = -1, np.inf
    for k in range(rows.shape[0]):
        gap = abs(wrap_degrees(directions[k] - direction))
        if gap < best_gap:
            best, best_gap = rows[k], gap
    return best


# -- building -----------------------------------------------------------------------

def _load_clips(spec: MotionSpec) -> list[tuple[str, Motion, ClipSpec, bool]]:
    """(name, motion, spec, mirrored) for every base clip, in spec order, mirrors after."""
    files: dict[str, Motion] = {}
    base = []
    for c in spec.clips:
        if c.path not in files:
            files[c.path] = read_bvh(c.path)
        m = crop(files[c.path], c.first, c.last)
        if c.speed != 1.0:
            m = time_scale(m, c.speed)
        base.append((c.name, m, c, False))
    mirrored = [(n + "_mirror", mirror(m, list(spec.mirror_prefixes)), c, True) for n, m, c, _ in base]
    names = base[0][1].skeleton.names
    for _, m, _, _ in base:
        if m.skeleton.names != names or not np.array_equal(m.skeleton.parents, base[0][1].skeleton.parents):
            raise MotionError(f"{m.source}: its skeleton differs from {base[0][1].source}'s")
    return base + mirrored


@dataclass
class ClipAnalysis:
    """One clip's hit-bone curves and sections; frames index the clip's own frames."""

    positions: np.ndarray   # (frames, joints, 3) metres
    velocities: np.ndarray
    height: np.ndarray      # hit-bone height per frame (empty without a hit bone)
    speed: np.ndarray
    F_H: np.ndarray
    F_S: np.ndarray
    hits: list
    links: list[tuple[int, int]]


def analyze_motion(motion: Motion, hit_bone: int, spec: MotionSpec) -> ClipAnalysis:
    """Kinematics, F_H, F_S, S_H/S_B and S_L of one clip (hit_bone -1: link motion only)."""
    pos, _ = motion_positions(motion, spec.metres_per_unit)
    vel = central_velocity(pos, motion.fps)
    none = np.zeros(0, np.int64)
    hits: list[Hit] = []
    height, speed, fh, fs = np.zeros(0), np.zeros(0), none, none
    if hit_bone >= 0:
        height = pos[:, hit_bone, 1]
        speed = np.linalg.norm(vel[:, hit_bone], axis=1)
        fh, fs, hits = find_hits(height, speed, spec.hit)
    links = link_sections(0, motion.frames - 1, hits, spec.min_link_frames)
    return ClipAnalysis(pos, vel, height, speed, fh, fs, hits, links)


def side_of(bone: str, prefixes) -> str:
    """'left', 'right' or the bone's own name, by the mirror prefixes ([left, right] pairs)."""
    for left, right in prefixes:
        if bone.startswith(left):
            return "left"
        if bone.startswith(right):
            return "right"
    return bone


def mirrored_name(name: str, prefixes) -> str:
    for left, right in prefixes:
        if name.startswith(left):
            return right + name[len(left):]
        if name.startswith(right):
            return left + name[len(right):]
    return name


def build(spec: MotionSpec, progress: Callable[[str, float], None] | None = None) -> MotionDatabase:
    t0 = time.perf_counter()
    say = progress or (lambda stage, fraction: None)
    clips = _load_clips(spec)
    sk = clips[0][1].skeleton
    idx = sk.index
    root, lhip, rhip = idx(spec.root), idx(spec.left_hip), idx(spec.right_hip)
    bones = np.array([idx(b) for b in spec.feature_bones], np.int64)
    out: dict[str, list] = {k: [] for k in (
        "values", "positions", "feat_pos", "feat_vel", "facing")}
    clip_rows, hit_rows, link_rows, fh_rows, fs_rows = [], [], [], [], []
    start = 0
    for ci, (_, motion, cs, is_mirror) in enumerate(clips):
        say("kinematics and sections", ci / len(clips))
        hit_bone = -1
        if cs.hit_bone:
            hit_bone = idx(mirrored_name(cs.hit_bone, spec.mirror_prefixes) if is_mirror else cs.hit_bone)
        a = analyze_motion(motion, hit_bone, spec)
        pos, vel = a.positions, a.velocities
        fpos, fvel, facing = pose_features(pos, vel, root, lhip, rhip, bones)
        forward = float(_mean_yaw(facing))
        fh_rows += [(ci, start + int(f)) for f in a.F_H]
        fs_rows += [(ci, start + int(f)) for f in a.F_S]
        for h in a.hits:
            hit_rows.append(_hit_row(ci, start, h, pos, vel, facing, hit_bone, root, motion.fps, forward, spec, cs))
        for first, last in a.links:
            link_rows.append((ci, start + first, start + last))
        clip_rows.append((start, is_mirror, cs.derived_from is not None, cs.speed, forward, hit_bone,
                          cs.first, motion.fps))
        out["values"].append(motion.values)
        out["positions"].append(pos)
        out["feat_pos"].append(fpos)
        out["feat_vel"].append(fvel)
        out["facing"].append(facing)
        start += motion.frames
    arrays = {k: np.concatenate(v) for k, v in out.items()}
    arrays.update(_columns(clip_rows, ("clip_first_frame", "clip_mirrored", "clip_derived", "clip_speed",
                                       "clip_forward_yaw", "clip_hit_bone", "clip_file_first", "clip_fps"),
                           (np.int64, np.bool_, np.bool_, np.float64, np.float64, np.int64, np.int64, np.float64)))
    arrays["clip_start"] = np.append(arrays.pop("clip_first_frame"), start).astype(np.int64)
    arrays.update(_hit_columns(hit_rows, spec.motion_samples))
    arrays.update(_columns(link_rows, ("link_clip", "link_first", "link_last"), (np.int64,) * 3))
    arrays.update(_columns(fh_rows, ("F_H_clip", "F_H"), (np.int64,) * 2))
    arrays.update(_columns(fs_rows, ("F_S_clip", "F_S"), (np.int64,) * 2))
    say("link transitions", 0.0)
    tp = spec.transition
    sections = np.column_stack([arrays["link_first"], arrays["link_last"]]).astype(np.int64).reshape(-1, 2)
    arrays["T_from"], arrays["T_to"], arrays["T_cost"] = best_transitions(
        arrays["feat_pos"], arrays["feat_vel"], sections, tp.window_frames, tp.stride_frames,
        tp.position_weight, tp.velocity_weight)
    variants = [(ci, d, wrap_degrees(d - clip_rows[ci][4])) for ci in range(len(clips)) for d in spec.directions]
    arrays.update(_columns(variants, ("variant_clip", "variant_direction", "variant_yaw"),
                           (np.int64, np.float64, np.float64)))
    say("done", 1.0)
    arrays["skeleton_parents"] = sk.parents.astype(np.int64)
    arrays["skeleton_offsets"] = sk.offsets
    arrays["skeleton_is_end"] = sk.is_end
    db = MotionDatabase(spec.fingerprint(), list(sk.names), [list(c) for c in sk.channels],
                        [n for n, _ in spec.classes], arrays, [c[0] for c in clips])
    db.build_seconds = time.perf_counter() - t0
    return db


def _mean_yaw(facing: np.ndarray) -> float:
    """The clip's forward direction: the circular mean of its facings, degrees."""
    return float(yaw_degrees(facing.mean(axis=0)))


def _hit_row(ci, start, h, pos, vel, facing, hit_bone, root, fps, forward, spec: MotionSpec, clip: ClipSpec):
    a, b = h.S_H
    speed = np.linalg.norm(vel[a:b + 1, hit_bone], axis=1)
    peak = a + int(np.argmax(speed))
    v_max = float(speed.max())
    foot = pos[a:b + 1, hit_bone]
    kick_facing = held_facing(facing, a, int(round(spec.facing_seconds * fps)))  # as a user's is held
    mvec = motion_vector(foot, pos[a:b + 1, root], kick_facing, spec.motion_samples)
    timing = arc_timing(foot, fps, spec.motion_samples)
    kick_yaw = wrap_degrees(float(yaw_degrees(vel[peak, hit_bone, [0, 2]])) - forward)
    return (ci, start + a, start + b, start + h.S_B[0], start + h.S_B[1], start + h.F_S, start + peak,
            v_max, (b - a) / fps, spec.class_of(clip, v_max), hit_bone, kick_yaw, mvec, timing)


_HIT_FIELDS = ("hit_clip", "hit_first", "hit_last", "hit_S_B_first", "hit_S_B_last", "hit_F_S", "hit_peak_frame",
               "hit_v_max", "hit_travel_time", "hit_kick_class", "hit_bone", "hit_kick_yaw")
_HIT_TYPES = (np.int64,) * 7 + (np.float64, np.float64, np.int64, np.int64, np.float64)


def _hit_columns(rows, samples):
    out = _columns([r[:12] for r in rows], _HIT_FIELDS, _HIT_TYPES)
    out["hit_motion"] = np.array([r[12] for r in rows], np.float64).reshape(-1, samples, 3)
    out["hit_timing"] = np.array([r[13] for r in rows], np.float64).reshape(-1, samples)
    return out


def _columns(rows, names, dtypes) -> dict[str, np.ndarray]:
    cols: list[Sequence[Any]] = list(zip(*rows)) if rows else [[] for _ in names]
    return {n: np.array(c, dt) for n, c, dt in zip(names, cols, dtypes)}


# -- the cache ------------------------------------------------------------------------

def cache_dir() -> Path:
    env = os.environ.get("FOOTVOLLEY_CACHE_DIR")
    base = Path(env) if env else Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "footvolley"
    return base / "motiondb"


def save(db: MotionDatabase, path: Path) -> None:
    meta = {"format": FORMAT, "spec_key": db.spec_key, "joint_names": db.joint_names, "channel_names": db.channel_names,
            "class_names": db.class_names, "clip_names": db.clip_names, "build_seconds": db.build_seconds}
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        named: dict[str, Any] = dict(db.arrays, __meta__=np.frombuffer(json.dumps(meta).encode(), np.uint8))
        np.savez(f, **named)


def load(path: Path) -> MotionDatabase:
    with np.load(path, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(bytes(arrays.pop("__meta__")).decode())
    if meta.get("format") != FORMAT:
        raise ValueError(f"format {meta.get('format')!r}")
    db = MotionDatabase(meta["spec_key"], meta["joint_names"], meta["channel_names"], meta["class_names"], arrays,
                        meta["clip_names"])
    db.build_seconds = meta["build_seconds"]
    return db


def cached(spec: MotionSpec, progress=None, rebuild: bool = False) -> tuple[MotionDatabase, Path, bool]:
    """(database, cache file, built now?). A missing, stale or corrupt cache is rebuilt;
    a corrupt one with a warning."""
    key = spec.fingerprint()
    path = cache_dir() / f"{key[:24]}.npz"
    if path.exists() and not rebuild:
        try:
            db = load(path)
            if db.spec_key == key:
                return db, path, False
            warnings.warn(f"{path}: cached motion database has another key; rebuilding", stacklevel=2)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, UnicodeDecodeError) as exc:
            warnings.warn(f"{path}: corrupt motion database cache ({exc}); rebuilding", stacklevel=2)
    db = build(spec, progress)
    save(db, path)
    return db, path, True
