"""data/motions/*.toml: the motion database's clips, skeleton names and analysis parameters."""

from __future__ import annotations

from pathlib import Path

from components.rally import KickClass
from engine.motion.foot_ik import FootLockParams
from engine.motion.hit_analysis import HitParams
from engine.motion.motion_db import ClipSpec, MatchWeights, MotionSpec, Playback, TransitionParams
from game.config.table import DATA_DIR, Table, read_toml
from game.errors import DataError

MOTIONS_FILE = DATA_DIR / "motions" / "footvolley.toml"


def load_motions(path: str | Path = MOTIONS_FILE) -> MotionSpec:
    """The motion database spec of a sport: clips, skeleton names, analysis parameters."""
    root = read_toml(path)
    units = root.table("units")
    metres = units.number("metres_per_unit", 0, 100, low_open=True)
    units.done()
    sk = root.table("skeleton")
    skeleton = {k: sk.string(k) for k in ("root", "left_hip", "right_hip")}
    pairs = sk._get("mirror_prefixes")
    if not (isinstance(pairs, list) and all(isinstance(p, list) and len(p) == 2
                                            and all(isinstance(x, str) and x for x in p) for p in pairs)):
        raise sk.error("mirror_prefixes", f"expected a list of [left, right] name prefixes, got {pairs!r}")
    bones = tuple(sk.strings("feature_bones"))
    default_bone = sk.string("default_hit_bone")
    user_joints = tuple(sk.strings("user_joints"))
    if len(user_joints) != 5:
        raise sk.error("user_joints", f"expected 5 names (root, left hip, right hip, left foot, right foot), "
                                      f"got {len(user_joints)}")
    sk.done()

    clips = []
    for t in root.tables("clips"):
        first, last = t.integers("frames", 2)
        if not 0 <= first <= last:
            raise t.error("frames", f"expected [first, last] with 0 <= first <= last, got {[first, last]}")
        clips.append(ClipSpec(name=t.string("name"), path=str(t.file("file")), first=first, last=last,
                              hit_bone=t.string("hit_bone", True) or None))
        t.done()
    by_name = {c.name: c for c in clips}
    for t in root.tables("derived", required=False):
        source = t.string("from")
        if source not in by_name:
            raise t.error("from", f"no clip named {source!r}; clips are {', '.join(by_name)}")
        base = by_name[source]
        first, last = t.integers("frames", 2)
        if not base.first <= first <= last <= base.last:
            raise t.error("frames", f"expected a range inside {source}'s [{base.first}, {base.last}], "
                                    f"got {[first, last]}")
        clips.append(ClipSpec(name=t.string("name"), path=base.path, first=first, last=last, hit_bone=base.hit_bone,
                              speed=t.number("speed", 0.05, 1.0, low_open=True), derived_from=source))
        t.done()
    names = [c.name for c in clips]
    if len(set(names)) != len(names):
        raise DataError(f"{root.path}: clip name {next(n for n in names if names.count(n) > 1)!r} is used twice")

    a = root.table("analysis")
    hit = HitParams(
        height_smoothing_frames=_odd(a, "height_smoothing_frames"),
        speed_smoothing_frames=_odd(a, "speed_smoothing_frames"),
        height_threshold=a.number("height_threshold", -10, 10),
        min_peak_speed=a.number("min_peak_speed", 0, 100),
        merge_peaks_frames=a.integer("merge_peaks_frames", 0, 10_000),
        max_hit_gap_frames=a.integer("max_hit_gap_frames", 1, 10_000),
        descent_epsilon=a.number("descent_epsilon", 0, 1),
        landed_height=a.number("landed_height", -10, 10),
        landed_speed=a.number("landed_speed", 0, 100),
    )
    if hit.landed_height >= hit.height_threshold:
        raise a.error("landed_height", f"{hit.landed_height} must be below height_threshold {hit.height_threshold} "
                                       "(a foot at a height peak is not yet back down)")
    samples = a.integer("motion_samples", 2, 1000)
    facing_seconds = a.number("facing_seconds", 0, 1)
    min_link = a.integer("min_link_frames", 1, 100_000)
    a.done()

    classes = []
    for t in root.tables("classes"):
        classes.append((t.string("name"), t.number("max_speed", 0, 1e6, low_open=True)))
        t.done()
    if [c[1] for c in classes] != sorted(c[1] for c in classes):
        raise DataError(f"{root.path}: classes: max_speed must rise from one class to the next")
    wanted = [k.name.lower() for k in KickClass]
    if [c[0] for c in classes] != wanted:
        raise DataError(f"{root.path}: classes: expected {', '.join(wanted)} (the tactics' kick classes, slowest "
                        f"first), got {', '.join(c[0] for c in classes)}")

    d = root.table("directions")
    directions = tuple(float(x) for x in d.numbers("degrees"))
    d.done()
    tr = root.table("transitions")
    window = tr.integer("window_frames", 1, 10_000)
    transition = TransitionParams(window_frames=window, stride_frames=tr.integer("stride_frames", 1, 10_000),
                                  position_weight=tr.number("position_weight", 0, 1e6),
                                  velocity_weight=tr.number("velocity_weight", 0, 1e6))
    tr.done()
    mt = root.table("matching")
    matching = MatchWeights(speed_weight=mt.number("speed_weight", 0, 1e6),
                            motion_weight=mt.number("motion_weight", 0, 1e6),
                            timing_weight=mt.number("timing_weight", 0, 1e6),
                            calibration_seconds=mt.number("calibration_seconds", 0.1, 10))
    mt.done()
    pb = root.table("playback")
    playback = Playback(blend_half_life=pb.number("blend_half_life", 0, 10, low_open=True),
                        hit_blend_half_life=pb.number("hit_blend_half_life", 0, 10, low_open=True),
                        return_speed=pb.number("return_speed", 0, 100), spot_radius=pb.number("spot_radius", 0, 100),
                        min_link_frames_played=pb.integer("min_link_frames_played", 1, 100_000),
                        turn_rate=pb.number("turn_rate", 0, 100_000),
                        approach_speed=pb.number("approach_speed", 0, 100),
                        hit_pre_roll_frames=pb.integer("hit_pre_roll_frames", 0, 10_000),
                        face_hit_seconds=pb.number("face_hit_seconds", 0, 60),
                        planted_turn_rate=pb.number("planted_turn_rate", 0, 100_000),
                        run_up_margin=pb.number("run_up_margin", 0, 1),
                        lift_lead_frames=pb.integer("lift_lead_frames", 0, 10_000),
                        lift_fall_frames=pb.integer("lift_fall_frames", 1, 10_000),
                        home_distance=pb.number("home_distance", 0, 100),
                        look_ahead_frames=pb.integer("look_ahead_frames", 1, 10_000),
                        goal_weight=pb.number("goal_weight", 0, 1e6),
                        foot_weight=pb.number("foot_weight", 0, 1e6),
                        early_entry_frames=pb.integer("early_entry_frames", 0, 100_000),
                        entry_rate=pb.number("entry_rate", 0, 10),
                        body_unplayable=pb.number("body_unplayable", -1, 1),
                        correction_lead_frames=pb.integer("correction_lead_frames", 0, 1_000),
                        correction_min_frames=pb.integer("correction_min_frames", 0, 10_000),
                        entry_turn=pb.number("entry_turn", 0, 180),
                        walk_turn_rate=pb.number("walk_turn_rate", 0, 10_000),
                        body_margin=pb.number("body_margin", 0, 1),
                        own_contact_frames=pb.integer("own_contact_frames", 0, 10_000),
                        body_retry_ticks=tuple(pb.integers("body_retry_ticks")),
                        body_retry_hits=pb.integer("body_retry_hits", 0, 100),
                        winner_miss=pb.number("winner_miss", 0, 10))
    pb.done()
    fl = root.table("foot_lock")
    legs: list[tuple[str, str, str, str]] = []
    for side in ("left", "right"):
        chain = fl.strings(f"{side}_leg")
        if len(chain) != 4:
            raise fl.error(f"{side}_leg", f"expected 4 joint names (hip, knee, ankle, toe), got {chain}")
        legs.append((chain[0], chain[1], chain[2], chain[3]))
    foot_lock = FootLockParams(legs=(legs[0], legs[1]), contact_height=fl.number("contact_height", 0, 1),
                               contact_speed=fl.number("contact_speed", 0, 100),
                               touch_height=fl.number("touch_height", 0, 1),
                               blend_seconds=fl.number("blend_seconds", 0, 10, low_open=True),
                               max_reach=fl.number("max_reach", 0, 1, low_open=True),
                               max_slip=fl.number("max_slip", 0, 10),
                               max_pivot=fl.number("max_pivot", 0, 90),
                               release_lift=fl.number("release_lift", 0, 2),
                               max_gap=fl.number("max_gap", 0, 10),
                               hold_frames=fl.integer("hold_frames", 0, 10_000),
                               adjust_ratio=fl.number("adjust_ratio", 0, 10),
                               slack_cap=fl.number("slack_cap", 0, 1, low_open=True),
                               floor=fl.number("floor", -1, 0),
                               min_fold=fl.number("min_fold", 0, 1),
                               max_step_ratio=fl.number("max_step_ratio", 1, 100))
    fl.done()
    if min_link < window:
        raise DataError(f"{root.path}: analysis.min_link_frames ({min_link}) must be at least "
                        f"transitions.window_frames ({window})")
    root.done()
    return MotionSpec(source=str(Path(path)), metres_per_unit=metres, root=skeleton["root"],
                      left_hip=skeleton["left_hip"], right_hip=skeleton["right_hip"],
                      mirror_prefixes=tuple((p[0], p[1]) for p in pairs), feature_bones=bones,
                      default_hit_bone=default_bone, user_joints=user_joints, clips=tuple(clips), hit=hit,
                      motion_samples=samples, facing_seconds=facing_seconds, min_link_frames=min_link,
                      classes=tuple(classes), directions=directions,
                      transition=transition, matching=matching, playback=playback, foot_lock=foot_lock)


def _odd(t: Table, key: str) -> int:
    value = t.integer(key, 1, 999)
    if value % 2 == 0:
        raise t.error(key, f"expected an odd number of frames, got {value}")
    return value
