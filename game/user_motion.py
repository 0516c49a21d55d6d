"""The user's motion from files: a BVH played as if a sensor sent it, and the shipped
default recording made from the real clips.

A user stream is samples of the five joints of engine.motion.online_hits.JOINTS; in the
input queue each is one UserJoints record (its time and the joints), stamped with the first
tick at which it has arrived (so a replay is fed exactly as a live sensor would be).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from components.user import UserJoints
from engine.ecs import InputQueue
from engine.motion.bvh import read_bvh
from engine.motion.kinematics import motion_positions
from engine.motion.motion_edit import crop, renamed, rescale
from game.config.skeletons import SkeletonMap, load_units, skeleton_maps
from game.errors import DataError

DEFAULT_SEQUENCE = ("10_01", "10_02_mirror", "10_05", "10_01_mirror")  # right, left, right, left
DEFAULT_RATE = 30.0       # Hz, a Kinect's rate
BLEND_SECONDS = 0.5       # between two clips of the default stream


def push_stream(queue: InputQueue, times: np.ndarray, joints: np.ndarray, tick_hz: float) -> None:
    for t, j in zip(times, joints):
        queue.push(UserJoints, tick=int(np.ceil(t * tick_hz - 1e-9)), t=t, joints=j)


def bvh_stream(path, spec) -> tuple[np.ndarray, np.ndarray]:
    """(times, joints (n, 5, 3)) of a BVH at its own rate; a clip listed in the motion
    data file plays its listed frames (CMU's frame 0 is a reference pose)."""
    motion = read_bvh(path)
    listed = listed_clip(spec, path)
    if listed:
        motion = crop(motion, listed.first, listed.last)
    motion = conformed(motion, spec, path, listed is not None)
    cols = user_joint_rows(motion.skeleton, spec, path)
    pos, _ = motion_positions(motion, spec.metres_per_unit)
    return np.arange(motion.frames) * motion.frame_time, pos[:, cols]


def listed_clip(spec, path):
    """The motion data file's clip read from `path` (not a derived one), or None."""
    return next((c for c in spec.clips if c.derived_from is None and Path(c.path) == Path(path).resolve()), None)


def conformed(motion, spec, where, listed: bool, convention: SkeletonMap | None = None):
    """A BVH from any tool as the motion data file's clips are: its joints renamed from the
    convention whose names it has (data/skeletons; `convention` forces one), and (unless it
    is a listed clip, whose unit the motion data file gives) rescaled into the clips' unit
    from the one unit in which its leg is a person's. A DataError naming the file when a
    forced convention's joints are missing or no unit fits."""
    names = set(motion.skeleton.names)
    if convention is not None:
        missing = [theirs for theirs in convention.joints.values() if theirs not in names]
        if missing:
            raise DataError(f"{where}: not in {convention.name}'s names ({convention.path.name}): no joint "
                            f"{', '.join(missing)}")
        fits = [convention]
    else:
        fits = [m for m in skeleton_maps(spec.user_joints) if set(m.joints.values()) <= names]
    if fits:
        motion = renamed(motion, {theirs: ours for ours, theirs in fits[0].every_joint.items() if theirs in names})
    elif not set(spec.user_joints) <= names:
        return motion   # user_joint_rows names what is missing
    if listed:
        return motion
    units = load_units()
    legs = motion_positions(crop(motion, 0, 0), 1.0)[0][0]
    hips = legs[motion.skeleton.index(spec.user_joints[0])]
    leg = max(float(np.linalg.norm(legs[motion.skeleton.index(j)] - hips)) for j in spec.user_joints[3:])
    low, high = units.leg_range
    fitting = [(name, size) for name, size in units.metres_per_unit.items() if low <= leg * size <= high]
    if len(fitting) != 1:
        raise DataError(f"{where}: its leg is {leg:.4g} units long, which is a person's leg ({low:g}-{high:g} m) in "
                        f"{'no unit' if not fitting else 'more than one unit'} of data/skeletons/units.toml")
    return rescale(motion, fitting[0][1] / spec.metres_per_unit)


def user_joint_rows(skeleton, spec, where) -> list[int]:
    """The rows of the five joints a user stream needs (the motion data file's user_joints);
    a DataError naming those missing when the skeleton lacks any."""
    missing = [j for j in spec.user_joints if j not in skeleton.names]
    if missing:
        raise DataError(f"{where}: no joint {', '.join(missing)}: a user stream needs {', '.join(spec.user_joints)} "
                        f"(this skeleton has {', '.join(skeleton.names[:8])}...)")
    return [skeleton.index(j) for j in spec.user_joints]


def default_stream(db, spec) -> tuple[np.ndarray, np.ndarray]:
    """The shipped user: the kicks of DEFAULT_SEQUENCE one after another, each clip moved to
    start where the last ended and blended into it, sampled at DEFAULT_RATE."""
    cols = [db.joint_names.index(j) for j in spec.user_joints]
    fps = float(db.clips.fps[0])
    pieces: list[np.ndarray] = []
    for name in DEFAULT_SEQUENCE:
        frames = db.clip_frames(db.clip_names.index(name))
        piece = db.positions[frames][:, cols].copy()
        if pieces:
            prev = pieces[-1]
            piece += (prev[-1, 0] - piece[0, 0]) * np.array([1.0, 0.0, 1.0])  # root ground to root ground
            n = int(BLEND_SECONDS * fps)
            w = np.linspace(0.0, 1.0, n)[:, None, None]
            bridge = prev[-1] * (1 - w) + piece[0] * w
            pieces.append(bridge)
        pieces.append(piece)
    joints = np.concatenate(pieces)
    step = fps / DEFAULT_RATE
    keep = np.arange(0, joints.shape[0], step).astype(int)
    return keep / fps, joints[keep]


def write_default_recording(db, spec, path, tick_hz: float) -> None:
    from game.schedule import input_queue

    queue = input_queue()
    queue.record_to(path)
    push_stream(queue, *default_stream(db, spec), tick_hz)
    for tick in queue.pending_ticks():  # a recording holds what is drained, tick by tick
        queue.drain(tick)
    queue.close()


def load_user_motion(queue: InputQueue, path, spec, tick_hz: float) -> None:
    """Queue a BVH (played as a sensor) or one of our input recordings."""
    if str(path).lower().endswith(".bvh"):
        push_stream(queue, *bvh_stream(path, spec), tick_hz)
    else:
        queue.load(path)


def main() -> None:
    """Rewrite the shipped default recording: `python -m game.user_motion`."""
    from engine.motion import motion_db
    from game.config import load_engine, load_motions, load_sport
    from game.match import DEFAULT_USER_MOTION

    spec = load_motions(load_sport().motions)
    db, _, _ = motion_db.cached(spec)
    DEFAULT_USER_MOTION.parent.mkdir(parents=True, exist_ok=True)
    write_default_recording(db, spec, DEFAULT_USER_MOTION, load_engine().clock.tick_hz)
    print(f"wrote {DEFAULT_USER_MOTION}")


if __name__ == "__main__":
    main()
