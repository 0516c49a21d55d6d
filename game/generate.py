"""`footvolley generate`: a library of scenes made unattended, on every core or on a Ray cluster.

Scene k of a run with seed S is what `simulate --ticks T --seed s_k [--sport F] [--teams F]
[--user-motion F] --export DIR` writes, with its `qa` report, a thumbnail and that command
line. s_k comes from S and k through numpy's SeedSequence (so two runs with different S
share no scene), and its sport, teams and user motion are the k-th of all their
combinations in an order shuffled by S (so N scenes cover the combinations evenly).

A worker (a process of the pool, or a Ray task on any node) makes a scene in a temporary
folder of its own and returns the files' bytes; only this process writes into --out: each
scene into a hidden partial folder, renamed when it is whole. So an interrupted run leaves
no half scene, a rerun skips the scenes already there, and a scene's bytes do not depend on
which worker or node made it. The distribution is the pool's or Ray's (Ray's own retries
run a task again whose worker or node was lost); a scene that fails is reported in the
manifest, and the next run tries it again.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import multiprocessing
import os
import shlex
import shutil
import signal
import socket
import sys
import tempfile
from collections.abc import Generator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from itertools import product
from pathlib import Path

import numpy as np

from game.config import load_engine
from game.config.qa import QA_FILE
from game.errors import DataError, UsageError
from game.export import simulate_scene

MANIFEST_FILE = "manifest.jsonl"     # one line per scene, in scene order once the run ends
SUMMARY_FILE = "summary.json"        # the run's counts and the qa aims' distributions over its scenes
QA_REPORT = "qa.json"
THUMBNAIL = "thumbnail.png"
COMMAND = "command.txt"
PARTIAL = ".partial-"                # a scene being written; never a finished one
USER_MOTION_SUFFIXES = (".bvh", ".rec")


@dataclass(frozen=True)
class InputFile:
    """A data file a scene reads."""
    given: str      # as on the command line: what the scene's command says
    path: str       # resolved here: what a worker opens (on a cluster, the same path on every node)


@dataclass(frozen=True)
class SceneJob:
    """Everything a worker needs to make scene `index`, and nothing it could read differently."""
    index: int
    seed: int
    ticks: int
    sport: InputFile | None         # None: the shipped sport
    teams: InputFile | None         # None: the shipped teams, the sport's user player
    user_motion: InputFile | None   # None: the shipped recording
    fingerprint: str                # of every file the scene is made from (scene_fingerprint)
    clips: InputFile | None = None  # a clip library joined to the shipped clips (a folder); None: none

    @property
    def folder(self) -> str:
        return f"scene_{self.index:05d}"

    def command(self) -> str:
        """The `simulate` line that makes this scene's motion and ball files."""
        words = ["footvolley", "simulate", "--ticks", str(self.ticks), "--seed", str(self.seed)]
        for flag, f in (("--sport", self.sport), ("--teams", self.teams), ("--user-motion", self.user_motion),
                        ("--clips", self.clips)):
            if f is not None:
                words += [flag, f.given]
        return shlex.join(words + ["--export", self.folder])

    def describe(self) -> dict:
        """The manifest's words for this job."""
        return {"scene": self.index, "folder": self.folder, "seed": self.seed, "ticks": self.ticks,
                "sport": _given(self.sport), "teams": _given(self.teams), "user_motion": _given(self.user_motion),
                "clips": _given(self.clips), "command": self.command()}


def _given(f: InputFile | None) -> str | None:
    return None if f is None else f.given


def _opened(f: InputFile | None) -> str | None:
    return None if f is None else f.path


def _folder(f: InputFile | None) -> Path | None:
    return None if f is None else Path(f.path)


@dataclass(frozen=True)
class GenerateRequest:
    """`footvolley generate`'s arguments."""
    scenes: int
    out: Path
    seed: int
    ticks: int
    sports: tuple[str, ...]             # empty: the shipped sport
    teams: tuple[str, ...]              # empty: the shipped teams
    user_motions: tuple[str, ...]       # files or folders; empty: the shipped recording
    workers: int
    ray: str | None                     # None: the process pool; "local": a Ray started here; else its address
    clips: str | None = None            # a clip library's folder joined to every scene's database; None: none


@dataclass(frozen=True)
class SceneResult:
    index: int
    files: dict[str, bytes] | None      # name -> bytes; None when the scene failed
    error: str | None = None


# -- seeds and combinations ---------------------------------------------------------
def scene_seed(run_seed: int, index: int) -> int:
    """Scene `index`'s world seed: a stream of its own from the run's seed."""
    return int(np.random.SeedSequence(run_seed, spawn_key=(index,)).generate_state(1, np.uint32)[0])


def combination_order(run_seed: int, count: int) -> np.ndarray:
    """The order in which a run with this seed takes the `count` combinations."""
    return np.random.default_rng(np.random.SeedSequence(run_seed)).permutation(count)


# -- fingerprints ---------------------------------------------------------------------
def _digest(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def scene_fingerprint(match, user_motion: str | None) -> str:
    """What a scene is made from: the match's data files (engine, sport, motions and their
    clips, teams), the user's motion and the qa measures. A worker that reads other bytes
    (a node with other files) makes another scene, so it refuses instead."""
    from game.match import DEFAULT_USER_MOTION

    parts = dict(match.fingerprint(), user_motion=_digest(user_motion or DEFAULT_USER_MOTION), qa=_digest(QA_FILE))
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()


# -- planning: every argument checked before any work ---------------------------------
def _input(given: str, what: str) -> InputFile:
    path = Path(given)
    if not path.is_file():
        raise UsageError(f"{what} {given}: no such file")
    return InputFile(given=given, path=str(path.resolve()))


def _user_motions(items: tuple[str, ...]) -> list[InputFile | None]:
    """--user-motion's files, a folder standing for its BVH files and input recordings."""
    if not items:
        return [None]
    out: list[InputFile | None] = []
    for item in items:
        if Path(item).is_dir():
            found = sorted(p for p in Path(item).iterdir() if p.is_file() and p.suffix.lower() in USER_MOTION_SUFFIXES)
            if not found:
                raise UsageError(f"--user-motion {item}: the folder holds no BVH file or input recording "
                                 f"({', '.join(USER_MOTION_SUFFIXES)})")
            out += [_input(str(p), "--user-motion") for p in found]
        else:
            out.append(_input(item, "--user-motion"))
    return out


def plan(request: GenerateRequest) -> list[SceneJob]:
    """The run's scenes; a UsageError or DataError naming the argument or file when any
    combination cannot be made (each sport with each teams file and each user motion)."""
    from game.match import Match
    from game.user_input import UserInput

    _check_out(request.out)
    sports: list[InputFile | None] = [_input(s, "--sport") for s in request.sports] or [None]
    teams: list[InputFile | None] = [_input(t, "--teams") for t in request.teams] or [None]
    motions = _user_motions(request.user_motions)
    clips = None
    if request.clips is not None:
        if not Path(request.clips).is_dir():
            raise UsageError(f"--clips {request.clips}: no such folder")
        clips = InputFile(given=request.clips, path=str(Path(request.clips).resolve()))
    combos = []
    for sport, team in product(sports, teams):
        match = Match(seed=0, sport_file=_opened(sport), teams_file=_opened(team), clips=_folder(clips))
        for motion in motions:
            UserInput(match, None, _opened(motion)).close()   # a motion it cannot play: a DataError naming the file
            combos.append((sport, team, motion, scene_fingerprint(match, _opened(motion))))
        match.inputs.close()
    order = combination_order(request.seed, len(combos))
    jobs = []
    for k in range(request.scenes):
        sport, team, motion, fingerprint = combos[order[k % len(combos)]]
        jobs.append(SceneJob(index=k, seed=scene_seed(request.seed, k), ticks=request.ticks, sport=sport, teams=team,
                             user_motion=motion, fingerprint=fingerprint, clips=clips))
    return jobs


def _check_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: not a folder")
    if out.is_dir() and any(out.iterdir()) and not (out / MANIFEST_FILE).is_file():
        raise UsageError(f"--out {out}: the folder holds other files (no {MANIFEST_FILE}): give an empty or new folder, "
                         f"or one an earlier `generate` wrote")


# -- one scene, on any worker -----------------------------------------------------------
def make_scene(job: SceneJob) -> dict[str, bytes]:
    """Scene `job`'s files, name -> bytes, made in a temporary folder of this worker's."""
    from game.play import still_frame
    from game.qa import run_qa

    match, scene = simulate_scene(job.ticks, job.seed, _opened(job.sport), _opened(job.teams), _opened(job.user_motion),
                                  _folder(job.clips))
    here = scene_fingerprint(match, _opened(job.user_motion))
    if here != job.fingerprint:
        raise DataError(f"{socket.gethostname()}: the data files of scene {job.index} differ from the ones the run was "
                        f"planned with (fingerprint {here[:12]}, planned {job.fingerprint[:12]}): "
                        "every node needs the same footvolley and the same files at the same paths")
    with tempfile.TemporaryDirectory(prefix="footvolley-scene-") as tmp:
        scene.write(tmp)
        report = {**run_qa(tmp, _opened(job.sport)), "scene": job.folder}   # named as it lands, not where it was made
        Path(tmp, QA_REPORT).write_text(json.dumps(report, indent=1) + "\n")
        still_frame(match, Path(tmp, THUMBNAIL), load_engine().generate.thumbnail_shrink)
        Path(tmp, COMMAND).write_text(job.command() + "\n")
        return {p.name: p.read_bytes() for p in sorted(Path(tmp).iterdir())}


def _failure(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def _pool_task(job: SceneJob) -> SceneResult:
    """make_scene in a pool worker: a scene that fails is reported, not the run stopped."""
    try:
        return SceneResult(job.index, make_scene(job))
    except Exception as exc:  # any failure of one scene belongs in the manifest; the other scenes go on
        return SceneResult(job.index, None, _failure(exc))


def _pool_worker_start() -> None:
    # Ctrl-C is the run's to handle (it stops the workers); a stop from it leaves no temporary folder behind
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))


# -- the two ways to run them ----------------------------------------------------------
def pool_results(jobs: list[SceneJob], workers: int) -> Generator[SceneResult, None, None]:
    """The scenes made by a pool of `workers` processes, as they finish."""
    if not jobs:
        return
    context = multiprocessing.get_context("spawn")   # a fresh interpreter: no GL or numba state inherited
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_pool_worker_start)
    finished = False
    try:
        futures = {pool.submit(_pool_task, job): job for job in jobs}
        for future in as_completed(futures):
            job = futures.pop(future)   # a scene's bytes are let go once written
            try:
                yield future.result()
            except Exception as exc:   # the pool lost a worker process (killed, out of memory): this scene is lost
                yield SceneResult(job.index, None, _failure(exc))
        finished = True
    finally:
        if not finished:   # stopped early (Ctrl-C): the scenes being made are given up
            for child in multiprocessing.active_children():
                child.terminate()
        pool.shutdown(wait=True, cancel_futures=True)


def connect_ray(address: str, workers: int) -> None:
    """Start a Ray here with `workers` CPUs (address "local"), or join the cluster at
    `address` (host:port, ray://host:port, or auto); a UsageError when no Ray answers there
    (Ray itself would keep trying for minutes)."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")   # no usage-stats server to report to
    import ray

    local = address == "local"
    if not local and address != "auto":
        host, _, port = address.removeprefix("ray://").rpartition(":")
        try:
            socket.create_connection((host, int(port)), timeout=load_engine().generate.ray_connect_seconds).close()
        except (OSError, ValueError) as exc:
            raise UsageError(f"--ray {address}: no Ray answers there ({exc})") from None
    try:
        ray.init(address=None if local else address, num_cpus=workers if local else None, include_dashboard=False,
                 log_to_driver=False, logging_level=logging.ERROR)
    except ConnectionError as exc:
        raise UsageError(f"--ray {address}: {exc}") from None


def ray_results(jobs: list[SceneJob]) -> Generator[SceneResult, None, None]:
    """The scenes made as Ray tasks (connect_ray first), as they finish."""
    import ray
    from ray.exceptions import RayError, RayTaskError

    # app errors are not retried (a scene that fails fails again); lost workers and nodes are, by Ray
    task = ray.remote(num_cpus=1, max_retries=load_engine().generate.ray_retries)(make_scene)
    pending = {task.remote(job): job for job in jobs}
    try:
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                job = pending.pop(ref)
                try:
                    yield SceneResult(job.index, ray.get(ref))
                except RayTaskError as exc:
                    yield SceneResult(job.index, None, _failure(exc.cause) if exc.cause is not None else str(exc))
                except RayError as exc:
                    yield SceneResult(job.index, None, _failure(exc))
    finally:
        for ref in pending:   # stopped early (Ctrl-C)
            ray.cancel(ref, force=True)


# -- writing: only here ----------------------------------------------------------------
def write_scene_folder(out: Path, job: SceneJob, files: dict[str, bytes]) -> None:
    """The scene's files into a partial folder, then renamed: it is whole or absent."""
    partial = out / f"{PARTIAL}{job.folder}"
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir()
    for name, data in files.items():
        with open(partial / name, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    os.rename(partial, out / job.folder)


def finished(out: Path, job: SceneJob) -> bool:
    """Whether the scene is already there; a folder this run would make otherwise is an error."""
    folder = out / job.folder
    if not folder.is_dir():
        return False
    try:
        made = (folder / COMMAND).read_text().strip()
    except OSError:
        made = None
    if made != job.command():
        raise UsageError(f"{folder}: made by another run ({made or 'no ' + COMMAND}; this one makes {job.command()}): "
                         "give another --out, or the same arguments")
    return True


def done_line(job: SceneJob, qa_report: bytes) -> dict:
    """The manifest line of a finished scene, from its qa report's bytes."""
    aims = json.loads(qa_report)["aims"]
    return {**job.describe(), "status": "done", "aims": {name: a["value"] for name, a in aims.items()},
            "met": all(a["met"] for a in aims.values())}


def summary(request: GenerateRequest, lines: list[dict]) -> dict:
    """The library's counts and, per qa aim, its distribution over the finished scenes."""
    done = [line for line in lines if line["status"] == "done"]
    qa = {}
    for name in (done[0]["aims"] if done else {}):
        values = np.array([line["aims"][name] for line in done], np.float64)
        qa[name] = {"min": float(values.min()), "median": float(np.median(values)),
                    "p95": float(np.percentile(values, 95)), "max": float(values.max())}
    return {"scenes": request.scenes, "done": len(done), "failed": len(lines) - len(done), "ticks": request.ticks,
            "seed": request.seed, "met": sum(1 for line in done if line["met"]), "qa": qa}


def _write_text(path: Path, text: str) -> None:
    from engine.ecs.atomic import atomic_path

    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)


def generate(request: GenerateRequest, quiet: bool, report_line=None) -> dict:
    """Make the request's scenes that --out does not hold yet; the summary, with how many
    were there already (`skipped`). `report_line` gets each scene's manifest line as it
    finishes. KeyboardInterrupt (Ctrl-C) stops the workers; what is finished stays, the
    manifest and summary are written, and it is raised again."""
    jobs = plan(request)
    if request.ray is None:
        return _make(request, jobs, quiet, report_line)
    import ray

    connect_ray(request.ray, request.workers)
    try:
        return _make(request, jobs, quiet, report_line)
    finally:
        ray.shutdown()


def _make(request: GenerateRequest, jobs: list[SceneJob], quiet: bool, report_line) -> dict:
    from tqdm import tqdm

    out = request.out
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.glob(PARTIAL + "*"):     # left by a run that was killed
        shutil.rmtree(stale, ignore_errors=True)
    lines = {job.index: done_line(job, (out / job.folder / QA_REPORT).read_bytes()) for job in jobs if finished(out, job)}
    skipped = len(lines)
    todo = [job for job in jobs if job.index not in lines]
    by_index = {job.index: job for job in jobs}
    results = ray_results(todo) if request.ray is not None else pool_results(todo, request.workers)
    bar = tqdm(total=len(jobs), initial=skipped, unit="scene", disable=quiet, file=sys.stderr, dynamic_ncols=True)
    try:
        with contextlib.closing(results), open(out / MANIFEST_FILE, "a") as manifest:
            for result in results:
                job = by_index[result.index]
                if result.files is not None:
                    write_scene_folder(out, job, result.files)
                    line = done_line(job, result.files[QA_REPORT])   # what was just written: not read back
                else:
                    line = {**job.describe(), "status": "failed", "error": result.error}
                lines[job.index] = line
                manifest.write(json.dumps(line) + "\n")
                manifest.flush()
                bar.update(1)
                if report_line is not None:
                    report_line(line)
    finally:
        bar.close()
        ordered = [lines[k] for k in sorted(lines)]
        _write_text(out / MANIFEST_FILE, "".join(json.dumps(line) + "\n" for line in ordered))
        library = summary(request, ordered)
        _write_text(out / SUMMARY_FILE, json.dumps(library, indent=1) + "\n")
    return {**library, "skipped": skipped}   # the scenes this run found made

