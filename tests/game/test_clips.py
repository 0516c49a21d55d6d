"""The user's own clips: a BVH from another tool (another convention, unit and body),
retargeted onto the runtime skeleton, joins the database and is played."""

import json
from dataclasses import replace

import numpy as np
import pytest

from engine.motion import motion_db
from engine.motion.bvh import read_bvh, write_bvh
from engine.motion.motion_edit import crop, renamed, rescale, time_scale
from game.clips import add_clip, read_library, with_library
from game.config import load_motions
from game.config.skeletons import load_units, skeleton_maps
from game.errors import DataError
from tests.support import ROOT, run_cli

SPEC = load_motions()
MAPS = {m.path.stem: m for m in skeleton_maps(SPEC.user_joints)}
CLIP = ROOT / "data" / "mocap" / "10_02.bvh"


def other_tool(tmp_path, convention: str, unit: str, legs: float = 1.0, arms: float = 1.0):
    """10_02 as another tool writes it: every joint the convention names in its names (an
    End Site takes its parent's), its numbers in `unit`, on a body with legs and arms
    `legs` and `arms` times the subject's (the same joint angles)."""
    names = {}
    for ours, theirs in MAPS[convention].every_joint.items():
        if ours.endswith("_End"):
            ours, theirs = ours[:-len("_End")], theirs[:-len("_End")]
        names.setdefault(ours, theirs)
    motion = crop(read_bvh(CLIP), 1, 590)
    offsets = motion.skeleton.offsets.copy()
    for j, name in enumerate(motion.skeleton.names):
        offsets[j] *= legs if ("Leg" in name or "Foot" in name) else arms if ("Arm" in name or "Hand" in name) else 1.0
    motion = replace(motion, skeleton=replace(motion.skeleton, offsets=offsets))
    motion = rescale(renamed(motion, names), SPEC.metres_per_unit / load_units().metres_per_unit[unit])
    path = tmp_path / f"{convention}_{unit}.bvh"
    write_bvh(motion, path)
    return path


def sections(db, name):
    ci = db.clip_names.index(name)
    rows = np.flatnonzero(db.hits.clip == ci)
    start = int(db.clip_start[ci])
    return [(int(db.hits.first[r]) - start, int(db.hits.last[r]) - start, float(db.hits.v_max[r])) for r in rows]


def test_a_kick_from_two_other_tools_gives_back_the_shipped_clip_s_hit_sections(tmp_path):
    """DAZ names in inches on a body with 10% longer legs and 10% shorter arms, and the game
    engine's names in centimetres: each added clip has 10_02's S_H within a frame, its
    foot, and its speed within 2%; so do their mirrors."""
    library = tmp_path / "lib"
    add_clip(str(other_tool(tmp_path, "daz", "inches", legs=1.1, arms=0.9)), "daz_kick", SPEC, library)
    add_clip(str(other_tool(tmp_path, "game_engine", "centimetres")), "engine_kick", SPEC, library)
    assert [c.name for c in read_library(library)] == ["daz_kick", "engine_kick"]
    assert {c.foot for c in read_library(library)} == {"right"}
    db = motion_db.build(with_library(SPEC, library))
    for suffix in ("", "_mirror"):
        ((a, b, v),) = sections(db, "10_02" + suffix)
        for name in ("daz_kick", "engine_kick"):
            ((a2, b2, v2),) = sections(db, name + suffix)
            assert abs(a2 - a) <= 1 and abs(b2 - b) <= 1, (name, (a, b), (a2, b2))
            assert v2 == pytest.approx(v, rel=0.02)


def kinect_capture(tmp_path, clip="10_02", frames=(1, 590), rate=30.0, yaw=20.0):
    """A capture of a Kinect v2 watching the clip's subject kick: SKF1 frames over serial at
    `rate`, every joint data/skeletons/trackers.toml names placed where the clip has it, in
    the camera's frame (2.5 m away, 0.8 m up, turned `yaw`), in millimetres."""
    from engine.motion.kinematics import motion_positions
    from engine.sensors import skeleton
    from engine.sensors.capture import DATA, CaptureWriter
    from engine.sensors.framing import cobs_encode
    from game.config.skeletons import load_tracker_maps

    motion = crop(read_bvh(ROOT / "data" / "mocap" / f"{clip}.bvh"), *frames)
    pos, _ = motion_positions(motion, SPEC.metres_per_unit)
    wanted = load_tracker_maps()["kinect-v2"]
    a = np.deg2rad(yaw)
    turn = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    path = tmp_path / "kinect.fvcap"
    writer = CaptureWriter(path, lambda: {"sensor": "skf1-serial:/dev/ttyUSB0", "transport": "serial",
                                          "product_id": None, "bluetooth": False})
    for seq, f in enumerate(np.arange(0, pos.shape[0], motion.fps / rate).astype(int)):
        joints = np.zeros((25, 3))
        for name, ids in wanted.items():
            joints[ids[0]] = pos[f, motion.skeleton.index(name)] @ turn.T + np.array([0.0, -0.8, 2.5])
        frame = skeleton.SkeletonFrame(skeleton.KINECT_V2, skeleton.NATIVE, 1, seq, 1_000_000 + int(f / motion.fps * 1e6),
                                       np.arange(25), joints, np.full(25, 2, np.uint8))
        writer.write(f / motion.fps, DATA, cobs_encode(skeleton.encode(frame)) + b"\x00")
    writer.close()
    return path


def test_a_kick_recorded_by_a_body_tracker_becomes_a_clip_with_the_same_hit_section(tmp_path):
    """10_02 seen by a Kinect v2 at 30 Hz (a capture, as `record` writes one): the added clip
    kicks with the right foot, its S_H within 3 frames of 10_02's at 120 Hz."""
    library = tmp_path / "lib"
    added = run_cli("clips", "add", kinect_capture(tmp_path), "--name", "tracked", "--clips", library, "--json")
    assert added.returncode == 0, added.stderr
    assert json.loads(added.stdout)["foot"] == "right"
    db = motion_db.build(with_library(SPEC, library))
    ((a, b, v),) = sections(db, "10_02")
    ((a2, b2, v2),) = sections(db, "tracked")
    assert abs(a2 - a) <= 3 and abs(b2 - b) <= 3, ((a, b), (a2, b2))
    assert v2 == pytest.approx(v, rel=0.1)


def test_an_added_kick_is_matched_and_played_in_a_match(tmp_path):
    """A user's own kick (10_05 slowed to 0.85, a kick no shipped clip is) added to a library,
    then kicked by the user in a match run with that library: matched to it, and played."""
    own = tmp_path / "slow_10_05.bvh"
    write_bvh(time_scale(crop(read_bvh(ROOT / "data" / "mocap" / "10_05.bvh"), 1, 436), 0.85), own)
    library = tmp_path / "lib"
    added = run_cli("clips", "add", own, "--name", "mine", "--clips", library, "--json")
    assert added.returncode == 0, added.stderr
    report = json.loads(added.stdout)
    assert report["foot"] == "right" and [k["foot"] for k in report["kicks"]] == ["right"]
    sim = run_cli("simulate", "--ticks", 1200, "--seed", 1, "--clips", library, "--user-motion", own, "--json")
    assert sim.returncode == 0, sim.stderr
    out = json.loads(sim.stdout)
    assert [k["clip"] for k in out["user_kicks"]] == ["mine"]
    assert any(p["clip"] == "mine" and p["D_m"] is not None for p in out["passes"])
    plain = run_cli("simulate", "--ticks", 1200, "--seed", 1, "--user-motion", own, "--json")
    assert [k["clip"] for k in json.loads(plain.stdout)["user_kicks"]] != ["mine"]   # without the library: a shipped clip


def test_the_library_is_listed_removed_and_in_the_database_s_key(tmp_path):
    library = tmp_path / "lib"
    base = SPEC.fingerprint()
    assert with_library(SPEC, library).fingerprint() == base              # no library yet: the shipped clips
    add_clip(str(CLIP), "copy", SPEC, library)
    key = with_library(SPEC, library).fingerprint()
    assert key != base
    listed = run_cli("clips", "list", "--clips", library, "--json")
    assert [c["name"] for c in json.loads(listed.stdout)["clips"]] == ["copy"]
    bvh = library / "copy.bvh"
    bvh.write_text(bvh.read_text() + "\n")   # other bytes, the same motion
    assert with_library(SPEC, library).fingerprint() not in (base, key)
    gone = run_cli("clips", "remove", "copy", "--clips", library)
    assert gone.returncode == 0 and read_library(library) == [] and not bvh.exists()


def test_bad_clips_are_one_clear_error(tmp_path):
    library = tmp_path / "lib"
    taken = run_cli("clips", "add", CLIP, "--name", "10_02", "--clips", library)
    assert taken.returncode == 2 and "10_02" in taken.stderr and "shipped" in taken.stderr
    bad_name = run_cli("clips", "add", CLIP, "--name", "../x", "--clips", library)
    assert bad_name.returncode == 2 and "--name" in bad_name.stderr
    strange = tmp_path / "strange.bvh"
    motion = renamed(crop(read_bvh(CLIP), 1, 50), {"Hips": "pelvis_root", "LeftUpLeg": "thighL"})
    write_bvh(motion, strange)
    unknown = run_cli("clips", "add", strange, "--name", "s", "--clips", library)
    assert unknown.returncode == 2 and "Hips" in unknown.stderr and "LeftUpLeg" in unknown.stderr
    forced = run_cli("clips", "add", strange, "--name", "s", "--clips", library,
                     "--skeleton", ROOT / "data" / "skeletons" / "daz.toml")
    assert forced.returncode == 2 and "hip" in forced.stderr and "lThigh" in forced.stderr
    assert not library.exists() or list(library.iterdir()) == []      # nothing written by a refused add
    library.mkdir(exist_ok=True)
    (library / "orphan.toml").write_text('name = "orphan"\nfoot = "left"\nframes = 10\nsource = "x"\n')
    with pytest.raises(DataError, match="orphan.bvh"):
        read_library(library)
    broken = run_cli("simulate", "--ticks", 1, "--clips", library)
    assert broken.returncode == 2 and "orphan" in broken.stderr


def test_a_convention_naming_a_joint_twice_is_refused(tmp_path):
    from game.config.skeletons import load_skeleton_map

    text = (ROOT / "data" / "skeletons" / "daz.toml").read_text().replace('LeftLeg = "lShin"', 'LeftLeg = "lThigh"')
    path = tmp_path / "twice.toml"
    path.write_text(text)
    with pytest.raises(DataError, match="twice.toml: body.LeftLeg"):
        load_skeleton_map(path, SPEC.user_joints)


def test_a_clip_s_class_is_the_one_the_user_gives(tmp_path):
    """10_02 is an attack by its speed; added with --class pass its kicks are passes in the
    database (and shown so); a class the motion data file does not have is refused."""
    library = tmp_path / "lib"
    added = run_cli("clips", "add", CLIP, "--name", "set_up", "--class", "pass", "--clips", library, "--json")
    assert added.returncode == 0, added.stderr
    assert [k["class"] for k in json.loads(added.stdout)["kicks"]] == ["pass"]
    db = motion_db.build(with_library(SPEC, library))
    names = db.class_names
    for clip, wanted in (("10_02", "attack"), ("set_up", "pass"), ("set_up_mirror", "pass")):
        rows = np.flatnonzero(db.hits.clip == db.clip_names.index(clip))
        assert [names[int(c)] for c in db.hits.kick_class[rows]] == [wanted], clip
    bad = run_cli("clips", "add", CLIP, "--name", "other", "--class", "volley", "--clips", library)
    assert bad.returncode == 2 and "volley" in bad.stderr and "toss" in bad.stderr


def test_clips_record_cuts_each_kick_of_a_take_and_adds_it(tmp_path):
    """`clips record` on a Kinect v2 take (a capture replayed as the sensor, so no countdown):
    the one kick of 10_02 is cut as the game cuts a user's kick, kept with a second of its
    run-up and half a second after it, and added as NAME_1 with its S_H inside; a take with
    no kick (10_02's stance only) adds nothing and says so."""
    library = tmp_path / "lib"
    take = kinect_capture(tmp_path)
    rec = run_cli("clips", "record", "--sensor", f"replay:{take}", "--name", "take", "--seconds", 20,
                  "--clips", library, "--json")
    assert rec.returncode == 0, rec.stderr
    (clip,) = json.loads(rec.stdout)["added"]
    assert clip["name"] == "take_1" and clip["foot"] == "right"
    ((first, last),) = [k["S_H"] for k in clip["kicks"]]
    lead, tail = 120, 60                       # LEAD_SECONDS and TAIL_SECONDS at 120 fps
    assert abs(first - lead) <= 3 and abs(clip["frames"] - 1 - last - tail) <= 3
    ((a, b, _),) = sections(motion_db.build(load_motions()), "10_02")
    assert abs((last - first) - (b - a)) <= 4   # the same kick, as long as 10_02's S_H
    still = tmp_path / "still"
    still.mkdir()
    none = run_cli("clips", "record", "--sensor", f"replay:{kinect_capture(still, frames=(1, 250))}", "--name", "n",
                   "--seconds", 20, "--clips", library)
    assert none.returncode == 2 and "no kick" in none.stderr
    assert [c.name for c in read_library(library)] == ["take_1"]


def test_generate_joins_a_library_and_each_scene_s_command_says_so(tmp_path):
    """`generate --clips DIR`: the scene's command line carries --clips, and run again it makes
    the same files; a library folder that is not there is one error before any work."""
    import shlex

    library = tmp_path / "lib"
    add_clip(str(CLIP), "copy", SPEC, library)
    out = tmp_path / "scenes"
    done = run_cli("generate", "--scenes", 1, "--ticks", 24, "--out", out, "--clips", library, "--workers", 1, "--json")
    assert done.returncode == 0, done.stderr
    (line,) = [json.loads(text) for text in (out / "manifest.jsonl").read_text().splitlines()]
    assert line["clips"] == str(library)
    words = shlex.split(line["command"])
    assert words[words.index("--clips") + 1] == str(library)
    again = tmp_path / "again"
    again.mkdir()
    assert run_cli(*words[1:], cwd=again).returncode == 0
    for name in ("ball.csv", "player_0_Marta.bvh"):
        assert (again / line["folder"] / name).read_bytes() == (out / line["folder"] / name).read_bytes()
    missing = run_cli("generate", "--scenes", 1, "--ticks", 24, "--out", tmp_path / "none", "--clips", tmp_path / "nowhere")
    assert missing.returncode == 2 and "--clips" in missing.stderr and not (tmp_path / "none").exists()
