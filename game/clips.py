"""The user's clip library: kicks recorded or exported by other tools, retargeted onto the
runtime skeleton and joined to the motion database when asked (`--clips [DIR]`).

A library is a folder of BVH files, each with a TOML beside it saying what it is (its
name, the foot that kicks, its class if the user gave one, the file it came from). `add`
reads a BVH in any convention of data/skeletons and any unit of units.toml, or a capture
of a body tracker (its joints by data/skeletons/trackers.toml), moves it onto the shipped
clips' skeleton (engine.motion.retarget: the bones turned along the source's, the root
scaled by the legs' ratio) and writes both files through temporary names, so a library
never holds half a clip. The database's cache key covers the files' bytes, so an added
clip rebuilds it.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine.motion.bvh import BvhError, read_bvh, write_bvh
from engine.motion.kinematics import motion_positions
from engine.motion.motion_edit import crop
from engine.motion.motion_fit import fit_motion
from engine.motion.retarget import leg_length, rest_positions, retarget_positions
from game.config.skeletons import load_skeleton_map
from game.config.table import read_toml
from game.errors import DataError, UsageError
from game.user_motion import conformed, listed_clip

FEET = ("left", "right")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v")   # a SOURCE OpenCV plays, by its name
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


@dataclass(frozen=True)
class LibraryClip:
    name: str
    bvh: Path
    frames: int
    foot: str          # the kicking foot: its toe tip is the clip's hit bone
    source: str        # the file it was made from
    kick_class: str | None = None   # as the user said (--class); else by its speed


def library_dir(folder: str | os.PathLike | None = None) -> Path:
    """`folder`, else $FOOTVOLLEY_CLIPS, else ~/.local/share/footvolley/clips."""
    if folder is not None:
        return Path(folder)
    env = os.environ.get("FOOTVOLLEY_CLIPS")
    base = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    return Path(env) if env else base / "footvolley" / "clips"


def library_arg(value: str | None) -> Path | None:
    """`--clips [DIR]` as Match takes it: None (the shipped clips only), or the library's folder."""
    return None if value is None else library_dir(value or None)


def read_library(folder: Path) -> list[LibraryClip]:
    """The library's clips by name; a DataError naming the file for a bad entry."""
    if not folder.is_dir():
        return []
    out = []
    for path in sorted(folder.glob("*.toml")):
        root = read_toml(path)
        name, foot, source = root.string("name"), root.string("foot"), root.string("source")
        frames = root.integer("frames", 1, 10_000_000)
        kick_class = root.string("class") if "class" in root.values else None
        root.done()
        if foot not in FEET:
            raise DataError(f"{path}: foot: expected left or right, got {foot!r}")
        bvh = path.with_suffix(".bvh")
        if not bvh.is_file():
            raise DataError(f"{path}: its motion {bvh.name} is missing")
        out.append(LibraryClip(name=name, bvh=bvh, frames=frames, foot=foot, source=source, kick_class=kick_class))
    return out


def with_library(spec, folder: Path):
    """The motion spec with the library's clips after the shipped ones (each its whole file)."""
    from dataclasses import replace

    from engine.motion.motion_db import ClipSpec

    shipped = {c.name for c in spec.clips}
    classes = [name for name, _ in spec.classes]
    added = []
    for clip in read_library(folder):
        entry = clip.bvh.with_suffix(".toml")
        if clip.name in shipped:
            raise DataError(f"{entry}: name: {clip.name} is a shipped clip's name")
        if clip.kick_class is not None and clip.kick_class not in classes:
            raise DataError(f"{entry}: class: expected one of {', '.join(classes)}, got {clip.kick_class!r}")
        added.append(ClipSpec(name=clip.name, path=str(clip.bvh.resolve()), first=0, last=clip.frames - 1,
                              hit_bone=hit_bone(spec, clip.foot), kick_class=clip.kick_class))
    return replace(spec, clips=spec.clips + tuple(added))


def hit_bone(spec, foot: str) -> str:
    """The runtime skeleton's toe tip of `foot` (the shipped clips' hit bone, mirrored for the left)."""
    from engine.motion.motion_db import mirrored_name, side_of

    bone = spec.default_hit_bone
    return bone if side_of(bone, spec.mirror_prefixes) == foot else mirrored_name(bone, spec.mirror_prefixes)


def retargeted(source_path: str, spec, skeleton_file: str | None = None):
    """The motion of `source_path` (a BVH of any shipped convention and unit, a capture of a
    body tracker, or a video) on the shipped clips' skeleton, in their unit."""
    from engine.sensors.capture import is_capture

    shipped = read_bvh(spec.clips[0].path)   # the runtime skeleton and frame rate: the shipped clips'
    scale = spec.metres_per_unit
    if is_capture(source_path):
        tracked, names, times = tracked_positions(source_path)
        return _onto(on_frame_grid(tracked, times, shipped.frame_time), names, spec, shipped)
    if Path(source_path).suffix.lower() in VIDEO_SUFFIXES:   # tracked as `--sensor video:` would be, then as its capture
        import tempfile

        from game.recording import record

        with tempfile.TemporaryDirectory() as tmp:
            capture = str(Path(tmp) / "video.fvcap")
            record(f"video:{source_path}", capture, None, None)
            return retargeted(capture, spec)
    try:
        motion = read_bvh(source_path)
    except BvhError as e:
        raise DataError(str(e)) from None
    except OSError as e:
        raise DataError(f"{source_path}: {e.strerror or e}") from None
    listed = listed_clip(spec, source_path)
    if listed:   # a shipped file: its listed frames (CMU's frame 0 is a reference pose)
        motion = crop(motion, listed.first, listed.last)
    convention = load_skeleton_map(skeleton_file, spec.user_joints) if skeleton_file else None
    motion = conformed(motion, spec, source_path, listed is not None, convention)
    missing = [j for j in spec.user_joints if j not in motion.skeleton.names]
    if missing:
        raise DataError(f"{source_path}: its joints are in no convention of data/skeletons (no joint "
                        f"{', '.join(missing)} under any of their names); name one with --skeleton FILE")
    source = on_frame_grid(motion_positions(motion, scale)[0], np.arange(motion.frames) * motion.frame_time,
                           shipped.frame_time)
    return _onto(source, motion.skeleton.names, spec, shipped, rest_positions(motion.skeleton, scale))


LEG = ("UpLeg", "Leg", "Foot", "ToeBase_End")   # a side's leg joints below the root, by the runtime's names


def _onto(source: np.ndarray, names: list[str], spec, shipped, source_rest: np.ndarray | None = None):
    """The shipped clips' skeleton moved as `source` (F, J, 3 metres, named `names`) moves,
    the root scaled by the legs' ratio: the source's rest pose's legs, or (a tracker's, with
    no rest pose) the median of its frames'."""
    target, scale = shipped.skeleton, spec.metres_per_unit
    left, right = spec.mirror_prefixes[0]   # the runtime's side prefixes: Left, Right
    chains = [[spec.root] + [side + j for j in LEG] for side in (left, right)]
    shared = [[j for j in chain if j in names and j in target.names] for chain in chains]
    theirs = leg_length(source_rest if source_rest is not None else source,
                        [[names.index(j) for j in chain] for chain in shared])
    ours = leg_length(rest_positions(target, scale), [[target.index(j) for j in chain] for chain in shared])
    positions = retarget_positions(source, names, target, scale, ours / theirs)
    return fit_motion(positions, target, scale, shipped.frame_time)


def tracked_positions(path: str) -> tuple[np.ndarray, list[str], np.ndarray]:
    """(positions (F, J, 3) in metres, the runtime's axes, the floor at the lowest toe; the
    runtime joint names they are, by data/skeletons/trackers.toml; times (F,) in seconds
    from the first) of a capture of a body tracker. A DataError naming the file otherwise."""
    from engine.ecs.errors import RecordingError
    from engine.sensors import skeleton
    from engine.sensors.capture import DATA, read_capture
    from engine.sensors.sources import SOURCE_CLASSES, ReplayTransport, SkeletonSource
    from engine.sensors.spec import SensorSpecError, parse_spec
    from game.config import load_sensors
    from game.config.skeletons import load_tracker_maps

    try:
        header, chunks = read_capture(path)
        kind = parse_spec(header["sensor"], {"skf1-serial": 1, "imu-serial": 1}, 0).kind
    except (RecordingError, SensorSpecError) as e:
        raise DataError(f"{path}: {e}") from None
    settings = load_sensors().source
    source = SOURCE_CLASSES[kind](path, ReplayTransport(header, chunks), settings) if kind in SOURCE_CLASSES else None
    if not isinstance(source, SkeletonSource):
        raise DataError(f"{path}: a capture of {header['sensor']}, which tracks no body: a clip comes from a body "
                        "tracker's capture (skf1-serial, skf1-udp, camera, video)")
    frames = [f for c in chunks if c.kind == DATA for f in source.frames(c.data)]
    layout = {code: lay.name for code, lay in skeleton.LAYOUTS.items()}
    maps = load_tracker_maps()
    frames = [f for f in frames if layout.get(f.layout) in maps and f.ids.shape[0] == f.positions.shape[0]]
    if len(frames) < 2:
        raise DataError(f"{path}: fewer than two whole frames of a tracker in data/skeletons/trackers.toml "
                        f"({', '.join(maps)})")
    wanted = maps[layout[frames[0].layout]]
    rows = np.array(sorted({r for ids in wanted.values() for r in ids}))
    frames = [f for f in frames if f.layout == frames[0].layout
              and (f.confidence is None or f.confidence[rows].min() >= settings.min_confidence)]   # every joint seen
    if len(frames) < 2:
        raise DataError(f"{path}: fewer than two frames in which the tracker saw every joint of the body "
                        f"(data/skeletons/trackers.toml)")
    names = list(wanted)
    out = np.empty((len(frames), len(names), 3))
    for k, f in enumerate(frames):
        axes = np.array(skeleton.LAYOUTS[f.layout].axes) if f.frame == skeleton.NATIVE else np.ones(3)
        out[k] = [f.positions[list(ids)].mean(axis=0) * axes for ids in wanted.values()]
    feet = [names.index(n) for n in names if n.endswith("ToeBase_End")]
    out[..., 1] -= out[:, feet, 1].min()   # the sand: where the feet come down
    times = np.array([f.t_us for f in frames], np.float64) * 1e-6
    keep = np.concatenate([[True], np.diff(times) > 0])   # a repeated time is one frame heard twice
    return out[keep], names, times[keep] - times[0]


def on_frame_grid(positions: np.ndarray, times: np.ndarray, grid_time: float) -> np.ndarray:
    """(F', J, 3): positions at `times` (seconds, rising), resampled linearly every grid_time."""
    if positions.shape[0] > 1 and np.allclose(np.diff(times), grid_time, rtol=1e-9, atol=0.0):
        return positions
    grid = np.arange(0.0, times[-1] + 1e-9, grid_time)
    flat = positions.reshape(positions.shape[0], -1)
    return np.stack([np.interp(grid, times, flat[:, k]) for k in range(flat.shape[1])], axis=1).reshape(
        (grid.shape[0],) + positions.shape[1:])


def add_clip(source_path: str, name: str, spec, folder: Path, foot: str | None = None,
             skeleton_file: str | None = None, kick_class: str | None = None) -> LibraryClip:
    """Retarget `source_path` into the library as `name`; the foot is the faster-kicking one
    unless given, the class its kicks' speed's unless given. A UsageError for a bad name, a
    name taken or an unknown class, a DataError for a bad file."""
    _check_new(name, kick_class, spec, folder)
    return _write_clip(retargeted(source_path, spec, skeleton_file), name, spec, folder, foot, kick_class,
                       str(Path(source_path).resolve()))


def _check_new(name: str, kick_class: str | None, spec, folder: Path) -> None:
    if not NAME.fullmatch(name):
        raise UsageError(f"--name {name!r}: expected letters, digits, '_', '.' or '-' (at most 64)")
    classes = [c for c, _ in spec.classes]
    if kick_class is not None and kick_class not in classes:
        raise UsageError(f"--class {kick_class}: expected one of {', '.join(classes)} (the motion data file's classes)")
    shipped = {c.name for c in spec.clips}
    if name in shipped or (folder / f"{name}.toml").exists():
        raise UsageError(f"--name {name}: a clip of that name is already {'shipped' if name in shipped else 'in ' + str(folder)}")


def _write_clip(motion, name: str, spec, folder: Path, foot: str | None, kick_class: str | None,
                source: str) -> LibraryClip:
    """`motion` (on the runtime skeleton) into the library as `name`, the motion first and
    its entry last, each through a temporary name; `source` says where it came from."""
    from engine.motion.kinematics import point_speed

    if foot is None:
        positions, _ = motion_positions(motion, spec.metres_per_unit)
        speed = {f: float(point_speed(positions[:, motion.skeleton.index(hit_bone(spec, f))], motion.fps).max())
                 for f in FEET}
        foot = max(FEET, key=lambda f: (speed[f], f))
    folder.mkdir(parents=True, exist_ok=True)
    bvh, toml = folder / f"{name}.bvh", folder / f"{name}.toml"
    part_bvh, part_toml = folder / f".{name}.bvh.part", folder / f".{name}.toml.part"
    write_bvh(motion, part_bvh)
    part_toml.write_text(f'name = "{name}"\nfoot = "{foot}"\nframes = {motion.frames}\n'
                         + (f'class = "{kick_class}"\n' if kick_class else "")
                         + f'source = {_toml_string(source)}\n')
    os.replace(part_bvh, bvh)      # the motion first: a TOML is the clip's entry, and comes last
    os.replace(part_toml, toml)
    return LibraryClip(name=name, bvh=bvh, frames=motion.frames, foot=foot, source=source, kick_class=kick_class)


def remove_clip(name: str, folder: Path) -> None:
    toml = folder / f"{name}.toml"
    if not toml.exists():
        known = ", ".join(c.name for c in read_library(folder)) or "none"
        raise UsageError(f"no clip {name} in {folder} (its clips: {known})")
    toml.unlink()                  # the entry first: a BVH without one is never read
    toml.with_suffix(".bvh").unlink(missing_ok=True)


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


LEAD_SECONDS, TAIL_SECONDS = 1.0, 0.5   # kept before a recorded kick's S_H (its run-up) and after (its landing)


def recorded_kicks(tracked: np.ndarray, names: list[str], times: np.ndarray, spec,
                   fps: float) -> list[tuple[int, int, str]]:
    """(first, last, foot) of every kick in a body tracker's positions (tracked_positions),
    in frames of their `fps` grid (on_frame_grid), cut as the game cuts a user's kicks online
    (engine.motion.online_hits, after the stance it calibrates on)."""
    from components.user import USER_WINDOW_FRAMES
    from engine.motion.kick_matching import KickMatcher
    from engine.motion.motion_db import cached
    from engine.motion.online_hits import DetectorState, OnlineHitDetector

    rows = [names.index(j) for j in spec.user_joints]
    detector = OnlineHitDetector(spec.hit, fps, spec.motion_samples, KickMatcher(cached(spec)[0], spec).leg_length,
                                 spec.matching.calibration_seconds, spec.facing_seconds,
                                 DetectorState(USER_WINDOW_FRAMES))
    kicks = [k for t, joints in zip(times, tracked[:, rows]) for k in detector.push(float(t), joints)]
    return [(k.first_frame, k.last_frame, k.foot) for k in kicks]


def record_clips(sensor: str, name: str, spec, folder: Path, seconds: float, kick_class: str | None = None,
                 say=print) -> list[LibraryClip]:
    """`clips record`: capture `sensor` for `seconds` (a replayed capture or a video: to its
    end), cut the kicks found and add each, with its run-up and landing, as NAME_1, NAME_2,
    ... A UsageError when no kick is found (nothing is added)."""
    import tempfile

    from game.recording import record

    _check_new(f"{name}_1", kick_class, spec, folder)
    with tempfile.TemporaryDirectory() as tmp:
        capture = str(Path(tmp) / "take.fvcap")
        summary = record(sensor, capture, seconds, None)
        say(f"recorded {summary['seconds']:.1f} s, {summary['frames']} frames from {sensor}")
        if not os.path.exists(capture):
            raise UsageError(f"--sensor {sensor}: nothing was recorded")
        tracked, names, times = tracked_positions(capture)
        shipped = read_bvh(spec.clips[0].path)
        kicks = recorded_kicks(tracked, names, times, spec, shipped.fps)
        if not kicks:
            raise UsageError(f"--sensor {sensor}: no kick in the {summary['seconds']:.1f} s recorded (stand still "
                             f"for {spec.matching.calibration_seconds:g} s first, then kick)")
        grid = on_frame_grid(tracked, times, shipped.frame_time)
        lead, tail = int(LEAD_SECONDS / shipped.frame_time), int(TAIL_SECONDS / shipped.frame_time)
        out = []
        for k, (first, last, foot) in enumerate(kicks, start=1):
            piece = grid[max(0, first - lead):min(grid.shape[0], last + tail + 1)]
            clip_name = f"{name}_{k}"
            _check_new(clip_name, kick_class, spec, folder)
            out.append(_write_clip(_onto(piece, names, spec, shipped), clip_name, spec, folder, foot, kick_class,
                                   f"{sensor} (kick {k} of {len(kicks)})"))
    return out
