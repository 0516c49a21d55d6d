"""`footvolley analyze` and `footvolley db`: the motion database from the command line."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from engine.motion import motion_db
from engine.motion.bvh import read_bvh
from engine.motion.motion_db import analyze_motion, mirrored_name, side_of
from engine.motion.motion_edit import crop
from game.config import load_motions
from game.errors import UsageError
from game.figures import pyplot, save_figure
from game.user_motion import conformed, listed_clip


def analyze_file(path: str, bone: str | None, frames: tuple[int, int] | None, motions: str | None) -> dict:
    """The analysis report of one BVH file, of both feet's hit bones unless `bone` names one.
    Frame numbers are the file's (0 = first motion line).

    Without --frames a clip listed in the motion data file uses its listed range (CMU's
    frame 0 is a reference pose, not motion); any other file uses all of its frames.
    """
    spec = load_motions(motions) if motions else load_motions()
    listed = listed_clip(spec, path)
    motion = conformed(read_bvh(path), spec, path, listed is not None)   # any tool's joint names and units
    first, last = frames or ((listed.first, listed.last) if listed else (0, motion.frames - 1))
    if not 0 <= first <= last < motion.frames:
        raise UsageError(f"--frames {first},{last}: {path} has frames 0..{motion.frames - 1}")
    if bone is not None and bone not in motion.skeleton.names:
        raise UsageError(f"--bone {bone}: {path} has no such joint; it has {', '.join(motion.skeleton.names)}")
    if bone is None:
        one = listed.hit_bone if listed and listed.hit_bone else spec.default_hit_bone
        bones = [b for b in dict.fromkeys((one, mirrored_name(one, spec.mirror_prefixes)))
                 if b in motion.skeleton.names]
        if not bones:
            raise UsageError(f"{path}: no joint {one} or {mirrored_name(one, spec.mirror_prefixes)} to analyse; "
                             f"name one with --bone (it has {', '.join(motion.skeleton.names)})")
    else:
        bones = [bone]
    cropped = crop(motion, first, last)

    def f(x):
        return int(x) + first

    feet: dict[str, dict[str, Any]] = {}
    kicks: list[dict[str, Any]] = []
    curves: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for name in bones:
        a = analyze_motion(cropped, motion.skeleton.index(name), spec)
        foot = side_of(name, spec.mirror_prefixes)
        mine = []
        for h in a.hits:
            v_max = float(a.speed[h.S_H[0]:h.S_H[1] + 1].max())
            mine.append({"S_H": [f(h.S_H[0]), f(h.S_H[1])], "S_B": [f(h.S_B[0]), f(h.S_B[1])], "F_S": f(h.F_S),
                         "v_max": round(v_max, 4), "foot": foot, "bone": name,
                         "class": spec.classes[spec.classify(v_max)][0]})
        feet[foot] = {"bone": name, "F_H": [f(x) for x in a.F_H], "F_S": [f(x) for x in a.F_S],
                      "S_B": [k["S_B"] for k in mine], "S_H": [k["S_H"] for k in mine],
                      "S_L": [[f(x), f(y)] for x, y in a.links]}
        kicks += mine
        curves[foot] = (a.height, a.speed)
    kicks.sort(key=lambda k: k["S_H"][0])
    return {
        "file": str(path), "frames": motion.frames, "fps": motion.fps, "range": [first, last],
        "height_threshold": spec.hit.height_threshold, "bones": bones, "feet": feet,
        "S_B": [k["S_B"] for k in kicks], "S_H": [k["S_H"] for k in kicks],
        "S_L": _common([v["S_L"] for v in feet.values()]),
        "kicks": kicks,
        "_curves": (np.arange(first, last + 1), curves),
    }


def _common(per_foot: list[list[list[int]]]) -> list[list[int]]:
    """The frame spans [first, last] inside a span of every list: where no analysed foot kicks."""
    spans = per_foot[0]
    for other in per_foot[1:]:
        spans = [[max(a, c), min(b, d)] for a, b in spans for c, d in other if max(a, c) <= min(b, d)]
    return spans


FOOT_COLOURS = {"right": ("tab:blue", "tab:green"), "left": ("tab:orange", "tab:olive")}  # height, speed


def plot_analysis(report: dict, out: str) -> None:
    """The paper's Fig. 2 for each foot analysed: height with threshold and F_H, speed with
    F_S, S_B and S_H bars."""
    plt = pyplot()

    frames, curves = report["_curves"]
    fig, (ax_h, ax_s, ax_bar) = plt.subplots(3, 1, sharex=True, figsize=(10, 6.5),
                                             gridspec_kw={"height_ratios": [3, 3, 1]})
    ax_h.axhline(report["height_threshold"], color="grey", ls="--", lw=1, label="threshold")
    rows: list[str] = []
    for foot, (height, speed) in curves.items():
        a = report["feet"][foot]
        h_colour, s_colour = FOOT_COLOURS.get(foot, ("tab:blue", "tab:green"))
        ax_h.plot(frames, height, color=h_colour, lw=1.2, label=f"{a['bone']} height")
        fh = np.array(a["F_H"], np.int64)
        ax_h.plot(fh, height[fh - frames[0]], "v", color=h_colour, label=f"F_H ({foot})")
        ax_s.plot(frames, speed, color=s_colour, lw=1.2, label=f"{a['bone']} speed")
        fs = np.array(a["F_S"], np.int64)
        ax_s.plot(fs, speed[fs - frames[0]], "^", color=s_colour, label=f"F_S ({foot})")
        for key, colour in (("S_B", "tab:red"), ("S_H", "tab:orange")):
            for lo, hi in a[key]:
                ax_bar.barh(len(rows), hi - lo + 1, left=lo, color=colour, height=0.6)
            rows.append(f"{key} {foot}")
    ax_h.set_ylabel("height (m)")
    ax_h.legend(loc="upper left", fontsize=8)
    ax_s.set_ylabel("speed (m/s)")
    ax_s.legend(loc="upper left", fontsize=8)
    ax_bar.set_yticks(range(len(rows)), rows)
    ax_bar.set_xlabel("frame")
    fig.suptitle(f"{Path(report['file']).name}: hit-bone analysis")
    fig.tight_layout()
    save_figure(fig, out)


def _progress(stage: str, fraction: float) -> None:
    print(f"\r[db] {stage}: {fraction:4.0%}   ", end="" if fraction < 1 else "\n", file=sys.stderr, flush=True)


def db_report(motions: str | None, force: bool, clips: Path | None = None) -> dict:
    spec = load_motions(motions) if motions else load_motions()
    if clips is not None:
        from game.clips import with_library

        spec = with_library(spec, clips)
    t0 = time.perf_counter()
    db, path, built = motion_db.cached(spec, progress=_progress if sys.stderr.isatty() else None, rebuild=force)
    seconds = time.perf_counter() - t0
    return {"cache": str(path), "built_now": built, "seconds": round(seconds, 3),
            "build_seconds": round(db.build_seconds, 3), "bytes_in_memory": db.nbytes(),
            "bytes_on_disk": path.stat().st_size, **db.counts(),
            "classes": {name: int(np.sum(db.hits.kick_class == i)) for i, name in enumerate(db.class_names)}}
