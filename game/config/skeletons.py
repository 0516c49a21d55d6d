"""data/skeletons/*.toml: how BVH conventions name the joints a user's motion and `analyze`
need and the body joints a clip is retargeted by, and (units.toml) the units a BVH from
another tool may be in."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from game.config.table import DATA_DIR, read_toml

SKELETONS_DIR = DATA_DIR / "skeletons"
UNITS_FILE = SKELETONS_DIR / "units.toml"
TRACKERS_FILE = SKELETONS_DIR / "trackers.toml"


@dataclass(frozen=True)
class SkeletonMap:
    path: Path
    name: str
    joints: dict[str, str]      # the motion data file's joint name -> this convention's
    body: dict[str, str]        # the same for the rest of the runtime skeleton's joints it names ([body])

    @property
    def every_joint(self) -> dict[str, str]:
        return {**self.joints, **self.body}


@dataclass(frozen=True)
class UnitsConfig:
    metres_per_unit: dict[str, float]   # a unit's name -> its size in metres
    leg_range: tuple[float, float]      # m: hips to toe tip, the leg a unit must give to be the file's


def load_skeleton_map(path: str | Path, wanted: Sequence[str]) -> SkeletonMap:
    """One convention's file; it must name every joint in `wanted` (the motion data file's user_joints)."""
    root = read_toml(path)
    name = root.string("name")
    t = root.table("joints")
    joints = {j: t.string(j) for j in wanted}
    if len(set(joints.values())) != len(joints):
        raise t.error(wanted[0], "expected a different joint for each name")
    t.done()
    body: dict[str, str] = {}
    if "body" in root.values:
        b = root.table("body")
        body = {j: b.string(j) for j in sorted(b.values)}
        named = list(joints.values()) + list(body.values())
        again = [j for j, theirs in body.items() if j in joints or named.count(theirs) > 1]
        if again:
            raise b.error(again[0], "expected each joint named once in [joints] and [body]")
        b.done()
    root.done()
    return SkeletonMap(path=Path(path), name=name, joints=joints, body=body)


def skeleton_maps(wanted: Sequence[str]) -> list[SkeletonMap]:
    """Every shipped convention, in file-name order."""
    return [load_skeleton_map(p, wanted) for p in sorted(SKELETONS_DIR.glob("*.toml")) if p not in (UNITS_FILE, TRACKERS_FILE)]


def load_units(path: str | Path = UNITS_FILE) -> UnitsConfig:
    root = read_toml(path)
    low, high = root.numbers("leg_range", 2)
    if not 0 < low < high:
        raise root.error("leg_range", f"expected 0 < low < high, got [{low:g}, {high:g}]")
    t = root.table("metres_per_unit")
    units = {name: t.number(name, 0, 1e3, low_open=True) for name in sorted(t.values)}
    if not units:
        raise root.error("metres_per_unit", "expected at least one unit")
    t.done()
    root.done()
    return UnitsConfig(metres_per_unit=units, leg_range=(low, high))


def load_tracker_maps(path: str | Path = TRACKERS_FILE) -> dict[str, dict[str, tuple[int, ...]]]:
    """Per body-tracker layout (by its name): the runtime joint -> the layout's joint ids
    averaged into it. Every layout's ids must be its own; the root must be among them."""
    from engine.sensors.skeleton import LAYOUTS

    joints = {lay.name: lay.joints for lay in LAYOUTS.values()}
    root = read_toml(path)
    out = {}
    for name in sorted(root.values):
        if name not in joints:
            raise root.error(name, f"expected a tracker layout ({', '.join(sorted(joints))})")
        t = root.table(name)
        ids = {j: tuple(t.integers(j)) for j in sorted(t.values)}
        for j, rows in ids.items():
            if not rows or not all(0 <= r < joints[name] for r in rows):
                raise t.error(j, f"expected joint ids of {name} (0-{joints[name] - 1}), got {list(rows)}")
        t.done()
        out[name] = ids
    root.done()
    return out
