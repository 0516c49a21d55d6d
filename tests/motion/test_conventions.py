"""A BVH from another tool, in another convention's joint names and another unit, is read as
the shipped clips are: the same kicks, the same speeds, the same matched clip."""

import json

import pytest

from engine.motion.bvh import read_bvh, write_bvh
from engine.motion.motion_edit import renamed, rescale
from game.config import load_motions
from game.config.skeletons import load_units, skeleton_maps
from game.motions import analyze_file
from tests.support import ROOT, run_cli

CLIP = ROOT / "data" / "mocap" / "10_02.bvh"
SPEC = load_motions()
MAPS = {m.path.stem: m for m in skeleton_maps(SPEC.user_joints)}
CMU_UNIT = SPEC.metres_per_unit


def exported(tmp_path, convention: str, unit: str):
    """The shipped clip as another tool writes it: its joints named as `convention` names
    them (a toe tip is an End Site, named after the joint it ends), its numbers in `unit`."""
    names = {}
    for ours, theirs in MAPS[convention].joints.items():
        if ours.endswith("_End"):     # the End Site takes its name from its parent joint
            ours, theirs = ours[:-len("_End")], theirs[:-len("_End")]
        names[ours] = theirs
    motion = rescale(renamed(read_bvh(CLIP), names), CMU_UNIT / load_units().metres_per_unit[unit])
    path = tmp_path / f"{convention}_{unit}.bvh"
    write_bvh(motion, path)
    return path


def kicks(path):
    return [(k["foot"], k["S_H"], k["class"], k["v_max"]) for k in analyze_file(str(path), None, (1, 590), None)["kicks"]]


@pytest.mark.parametrize("convention", sorted(MAPS))
@pytest.mark.parametrize("unit", ["centimetres", "inches", "metres", "millimetres", "cmu"])
def test_any_convention_in_any_unit_gives_the_clips_own_kicks(tmp_path, convention, unit):
    want = kicks(CLIP)
    assert want and want[0][0] == "right"
    got = kicks(exported(tmp_path, convention, unit))
    assert [k[:3] for k in got] == [k[:3] for k in want]
    assert [k[3] for k in got] == pytest.approx([k[3] for k in want], rel=1e-6)


def test_a_daz_file_in_centimetres_plays_as_the_user_and_is_matched_to_its_clip(tmp_path):
    path = exported(tmp_path, "daz", "centimetres")
    assert run_cli("check", path).returncode == 0
    done = run_cli("simulate", "--ticks", 900, "--seed", 2, "--user-motion", path, "--json")
    assert done.returncode == 0, done.stderr
    assert [(k["foot"], k["clip"]) for k in json.loads(done.stdout)["user_kicks"]] == [("right", "10_02")]


def test_a_file_whose_leg_fits_no_unit_is_one_clear_error(tmp_path):
    path = tmp_path / "tiny.bvh"
    write_bvh(rescale(read_bvh(CLIP), 1e-4), path)
    for args in (("analyze", path), ("check", path), ("simulate", "--ticks", 5, "--user-motion", path)):
        done = run_cli(*args)
        assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, args
        assert "which is a person's leg (0.6-1.3 m) in no unit" in done.stderr


def test_the_units_are_told_apart_by_the_leg():
    """No two units both make a person's leg of one length (the file says leg_range is narrow enough)."""
    units = load_units()
    low, high = units.leg_range
    sizes = sorted(units.metres_per_unit.values())
    assert all(big / small > high / low for small, big in zip(sizes, sizes[1:]))


def test_a_convention_file_missing_a_joint_is_refused_naming_it(tmp_path):
    folder = tmp_path / "skeletons"
    folder.mkdir()
    bad = folder / "mine.toml"
    bad.write_text((ROOT / "data" / "skeletons" / "daz.toml").read_text().replace('RightUpLeg = "rThigh"\n', ""))
    done = run_cli("check", bad)
    assert done.returncode == 2 and f"{bad}: joints.RightUpLeg: missing" in done.stderr, done.stderr
    assert run_cli("check", *sorted((ROOT / "data" / "skeletons").glob("*.toml"))).returncode == 0
