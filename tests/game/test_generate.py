"""`footvolley generate`: the same bytes from any number of workers and from Ray, a run killed
or stopped and resumed, every scene's parts, its command line, and bad arguments refused
before any work."""

import json
import os
import shlex
import signal
import subprocess

import numpy as np
import pytest
from matplotlib.image import imread

from game.generate import (
    MANIFEST_FILE,
    PARTIAL,
    SUMMARY_FILE,
    GenerateRequest,
    _pool_task,
    combination_order,
    generate,
    plan,
    scene_seed,
)
from tests.support import ROOT, cli_command, cli_env, run_cli

SPORTS = [str(ROOT / "data" / "sports" / "footvolley.toml"), str(ROOT / "data" / "sports" / "sepak_takraw.toml")]
SCENES, TICKS = 6, 240


@pytest.fixture(scope="module")
def user_motions(tmp_path_factory):
    """A folder of two user motions: the shipped recording and a real clip played as a sensor."""
    folder = tmp_path_factory.mktemp("users")
    (folder / "default_kicks.rec").write_bytes((ROOT / "data" / "user" / "default_kicks.rec").read_bytes())
    (folder / "10_05.bvh").write_bytes((ROOT / "data" / "mocap" / "10_05.bvh").read_bytes())
    (folder / "notes.txt").write_text("not a motion: left out")
    return folder


def generate_args(out, user_motions, *extra):
    return ["generate", "--scenes", SCENES, "--out", out, "--ticks", TICKS, "--seed", 11, "--sport", SPORTS[0],
            "--sport", SPORTS[1], "--user-motion", user_motions, *extra]


def tree(folder) -> dict[str, bytes]:
    """Every file under `folder`, by its path inside it."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory, user_motions):
    out = tmp_path_factory.mktemp("one") / "library"
    done = run_cli(*generate_args(out, user_motions, "--workers", 1, "--json"))
    assert done.returncode == 0, done.stderr
    return out, [json.loads(line) for line in done.stdout.splitlines()]


def test_two_workers_make_the_same_bytes_as_one(one_worker, user_motions, tmp_path):
    out = tmp_path / "library"
    done = run_cli(*generate_args(out, user_motions, "--workers", 2))
    assert done.returncode == 0, done.stderr
    first, second = tree(one_worker[0]), tree(out)
    assert sorted(first) == sorted(second)
    assert [name for name in first if first[name] != second[name]] == []


def test_ray_makes_the_same_bytes_as_the_pool(one_worker, user_motions, tmp_path):
    out = tmp_path / "library"
    done = run_cli(*generate_args(out, user_motions, "--ray", "--workers", 2), timeout=600)
    assert done.returncode == 0, done.stderr
    first, second = tree(one_worker[0]), tree(out)
    assert sorted(first) == sorted(second)
    assert [name for name in first if first[name] != second[name]] == []


def test_every_scene_has_its_files_and_the_combinations_are_covered(one_worker):
    out, printed = one_worker
    lines = [json.loads(line) for line in (out / MANIFEST_FILE).read_text().splitlines()]
    assert [line["scene"] for line in lines] == list(range(SCENES))
    assert printed[-1] == {**json.loads((out / SUMMARY_FILE).read_text()), "skipped": 0}   # the summary, printed last
    assert sorted(line["scene"] for line in printed[:-1]) == list(range(SCENES))  # a line per scene as it finished
    assert all(line["status"] == "done" for line in lines)
    assert len({line["seed"] for line in lines}) == SCENES
    combos = [(line["sport"], line["user_motion"]) for line in lines]
    counts = sorted(combos.count(c) for c in set(combos))
    assert counts == [1, 1, 2, 2]   # 2 sports x 2 user motions, 6 scenes: every combination, evenly
    for line in lines:
        folder = out / line["folder"]
        scene = json.loads((folder / "scene.json").read_text())
        assert len(scene["players"]) == (4 if line["sport"] == SPORTS[0] else 6)
        for p in scene["players"]:
            assert (folder / p["file"]).read_text().startswith("HIERARCHY")
        assert len((folder / "ball.csv").read_text().splitlines()) == TICKS + 1
        qa = json.loads((folder / "qa.json").read_text())
        assert qa["frames"] == TICKS and qa["scene"] == line["folder"]
        assert line["aims"] == {name: a["value"] for name, a in qa["aims"].items()}
        assert (folder / "command.txt").read_text() == line["command"] + "\n"
        picture = imread(folder / "thumbnail.png")
        assert picture.shape[:2] == (180, 320)
        assert picture[..., :3].std() > 0.05     # a drawn court and players, not a blank frame
    summary = json.loads((out / SUMMARY_FILE).read_text())
    assert summary["done"] == SCENES and summary["failed"] == 0
    values = [line["aims"]["contact_error"] for line in lines]
    assert summary["qa"]["contact_error"]["max"] == max(values)
    assert summary["qa"]["contact_error"]["median"] == pytest.approx(float(np.median(values)))


def test_the_user_motions_of_a_folder_are_its_bvh_files_and_recordings(one_worker, user_motions):
    lines = [json.loads(line) for line in (one_worker[0] / MANIFEST_FILE).read_text().splitlines()]
    assert {line["user_motion"] for line in lines} == {str(user_motions / "10_05.bvh"),
                                                       str(user_motions / "default_kicks.rec")}


def test_a_scenes_command_line_makes_its_motion_and_ball(one_worker, tmp_path):
    out, _ = one_worker
    line = json.loads((out / MANIFEST_FILE).read_text().splitlines()[1])
    words = shlex.split(line["command"])
    assert words[:2] == ["footvolley", "simulate"]
    done = run_cli(*words[1:], cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    made, library = tree(tmp_path / line["folder"]), tree(out / line["folder"])
    assert made and all(made[name] == library[name] for name in made)
    assert set(library) - set(made) == {"qa.json", "thumbnail.png", "command.txt"}


def _start(out, user_motions):
    return subprocess.Popen(cli_command(*generate_args(out, user_motions, "--workers", 1, "--json")), cwd=ROOT,
                            env=cli_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)   # its own process group: the signal reaches its workers too


def _scene_folders(out):
    return sorted(p.name for p in out.iterdir() if p.is_dir())


def test_a_killed_run_resumed_finishes_without_touching_the_finished_scenes(one_worker, user_motions, tmp_path):
    out = tmp_path / "library"
    run = _start(out, user_motions)
    finished = [json.loads(run.stdout.readline()) for _ in range(2)]
    os.killpg(run.pid, signal.SIGKILL)
    run.wait()
    run.stdout.close()
    run.stderr.close()
    before = _scene_folders(out)
    # whatever was renamed is whole; whatever was being written is a partial folder, not a scene
    assert {f["folder"] for f in finished} <= set(before)
    expected = tree(one_worker[0])
    whole = [name for name in before if not name.startswith(PARTIAL)]
    stamps = {}
    for name in whole:
        for path in (out / name).iterdir():
            assert path.read_bytes() == expected[f"{name}/{path.name}"]
            stamps[path] = (path.stat().st_ino, path.stat().st_mtime_ns)
    done = run_cli(*generate_args(out, user_motions, "--workers", 1, "--json"))
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout.splitlines()[-1])
    assert summary["skipped"] == len(whole) < SCENES and summary["done"] == SCENES
    assert {path: (path.stat().st_ino, path.stat().st_mtime_ns) for path in stamps} == stamps
    assert tree(out) == expected
    assert not any(name.startswith(PARTIAL) for name in _scene_folders(out))


def test_ctrl_c_stops_the_run_cleanly(user_motions, tmp_path):
    out = tmp_path / "library"
    run = _start(out, user_motions)
    first = json.loads(run.stdout.readline())
    os.killpg(run.pid, signal.SIGINT)      # as a terminal's Ctrl-C: to the whole process group
    stdout, stderr = run.communicate(timeout=120)
    assert run.returncode == 130
    assert stderr.strip().splitlines()[-1].startswith("footvolley: generate stopped")
    assert "Traceback" not in stderr
    folders = _scene_folders(out)
    assert not any(name.startswith(PARTIAL) for name in folders)
    lines = [json.loads(line) for line in (out / MANIFEST_FILE).read_text().splitlines()]
    assert first["folder"] in folders and [line["folder"] for line in lines] == folders
    assert json.loads((out / SUMMARY_FILE).read_text())["done"] == len(folders) < SCENES


def test_seeds_and_combinations_come_from_the_run_seed_and_the_scene():
    seeds = {scene_seed(s, k) for s in (0, 1) for k in range(100)}
    assert len(seeds) == 200                      # no scene of one run is a scene of another
    assert scene_seed(5, 3) == scene_seed(5, 3)
    assert sorted(combination_order(5, 7)) == list(range(7))
    assert not np.array_equal(combination_order(5, 7), combination_order(6, 7))


def test_a_scene_whose_files_differ_from_the_plan_fails_and_is_reported(user_motions, tmp_path):
    request = GenerateRequest(scenes=2, out=tmp_path / "library", seed=0, ticks=24, sports=(SPORTS[0],), teams=(),
                              user_motions=(), workers=1, ray=None)
    job = plan(request)[0]
    result = _pool_task(type(job)(**{**job.__dict__, "fingerprint": "0" * 64}))
    assert result.files is None and "differ from the ones the run was planned with" in result.error


def test_a_failed_scene_is_in_the_manifest_and_made_by_the_next_run(user_motions, tmp_path, monkeypatch):
    import game.generate as g

    request = GenerateRequest(scenes=2, out=tmp_path / "library", seed=0, ticks=24, sports=(SPORTS[0],), teams=(),
                              user_motions=(), workers=1, ray=None)
    good = plan(request)
    broken = [good[0], type(good[1])(**{**good[1].__dict__, "fingerprint": "0" * 64})]   # as a node with other files
    monkeypatch.setattr(g, "plan", lambda r: broken)
    report = generate(request, quiet=True)
    assert (report["done"], report["failed"]) == (1, 1)
    lines = [json.loads(line) for line in (request.out / MANIFEST_FILE).read_text().splitlines()]
    assert [(line["scene"], line["status"]) for line in lines] == [(0, "done"), (1, "failed")]
    assert "DataError" in lines[1]["error"] and not (request.out / "scene_00001").exists()
    monkeypatch.setattr(g, "plan", lambda r: good)
    report = generate(request, quiet=True)
    assert (report["done"], report["failed"], report["skipped"]) == (2, 0, 1)


@pytest.mark.parametrize("case, needle", [
    (["--scenes", "0"], "--scenes"),
    (["--workers", "0"], "--workers"),
    (["--sport", "nowhere.toml"], "--sport nowhere.toml: no such file"),
    (["--user-motion", "EMPTY"], "holds no BVH file or input recording"),
    (["--sport", str(ROOT / "data" / "sports" / "jokgu.toml"), "--teams", "SMALL"], "jokgu needs 4"),
    (["--out", "FILE"], "not a folder"),
    (["--out", "FOREIGN"], "holds other files"),
    (["--ray", "127.0.0.1:1"], "--ray 127.0.0.1:1: no Ray answers there"),
])
def test_a_bad_argument_is_one_error_before_any_work(case, needle, tmp_path):
    (tmp_path / "empty").mkdir()
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "holiday.jpg").write_text("x")
    small = tmp_path / "small.toml"
    small.write_text((ROOT / "data" / "teams" / "default.toml").read_text()
                     .replace('"Marta", "Rafa", "Duda", "Leo"', '"Marta", "Rafa"'))
    swap = {"EMPTY": tmp_path / "empty", "SMALL": small, "FILE": tmp_path / "a_file", "FOREIGN": tmp_path / "foreign"}
    args = [str(swap.get(a, a)) for a in case]
    out = tmp_path / "library"
    if "--out" in args:
        out = args[args.index("--out") + 1]
        args = args[:args.index("--out")] + args[args.index("--out") + 2:]
    before = tree(tmp_path)
    done = run_cli("generate", "--scenes", 2, "--ticks", 24, "--out", out, *args)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and needle in done.stderr, done.stderr
    assert tree(tmp_path) == before and not (tmp_path / "library").exists()
