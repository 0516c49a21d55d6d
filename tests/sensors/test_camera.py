"""A camera or a video as the sensor: real MediaPipe Pose on a real photograph of a person
(matplotlib's sample of Grace Hopper), written into a real video by OpenCV; the tracker
process's hand-over (a camera never waits, a video waits for its frames, a crash is one
clear error) with a scripted tracker and capture, made in that process."""

import json
import multiprocessing
import os
from functools import partial
from pathlib import Path

import numpy as np
import pytest

from engine.sensors.camera import (
    CameraTransport,
    PoseTracker,
    camera_problem,
    list_cameras,
    model_complexity,
    skf1_chunk,
    video_problem,
)
from engine.sensors.transports import TransportError
from game.config import load_sensors
from tests.support import run_cli

cv2 = pytest.importorskip("cv2")   # the camera extra: the set-up installs it, so CI runs these
PERSON_FRAMES, EMPTY_FRAMES = 8, 4


def photograph():
    from matplotlib import cbook

    return cv2.imread(str(cbook.get_sample_data("grace_hopper.jpg", asfileobj=False)))


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    """A 30 fps video: the photograph, then an empty grey frame, as OpenCV writes them."""
    path = tmp_path_factory.mktemp("video") / "hopper.avi"
    image = photograph()
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (image.shape[1], image.shape[0]))
    for k in range(PERSON_FRAMES + EMPTY_FRAMES):
        out.write(image if k < PERSON_FRAMES else np.full_like(image, 40))
    out.release()
    return path


def test_mediapipe_finds_the_person_in_metres_and_says_what_it_cannot_see():
    tracked = PoseTracker().track(photograph())
    assert tracked is not None
    landmarks, visibility = tracked
    assert landmarks.shape == (33, 3) and np.isfinite(landmarks).all()
    shoulders = np.linalg.norm(landmarks[11] - landmarks[12])
    assert 0.2 < shoulders < 0.5                              # metres, a person's shoulder width
    assert visibility[[11, 12]].min() > 0.9                    # her shoulders are in the portrait ...
    assert visibility[[27, 28, 31, 32]].max() < 0.5            # ... her ankles and feet are not
    assert PoseTracker().track(np.full((480, 640, 3), 40, np.uint8)) is None


def test_the_tracker_runs_the_lite_model_the_set_up_installs_and_the_wheel_s_own_without_it(monkeypatch):
    import engine.sensors.camera

    assert model_complexity() == 0                         # the set-up put the lite model beside the full one
    monkeypatch.setattr(engine.sensors.camera, "LITE_MODEL", engine.sensors.camera.LITE_MODEL.with_name("missing.tflite"))
    assert model_complexity() == 1                         # without it, the full model the wheel ships


def test_a_video_goes_through_the_skeleton_path_and_its_capture_replays_the_same(video, tmp_path):
    capture = tmp_path / "hopper.fvcap"
    done = run_cli("record", "--sensor", f"video:{video}", "--out", capture, "--json")
    assert done.returncode == 0, done.stderr
    first = json.loads(done.stdout)
    assert first["chunks"] == PERSON_FRAMES + EMPTY_FRAMES and first["frames"] == 0
    # the portrait's hips are out of the frame: untrusted, so those frames are dropped as a Kinect's would be
    assert first["drops"] == {"no person": EMPTY_FRAMES, "SKF1: joint 23 of mediapipe-world is not tracked": PERSON_FRAMES}
    again = run_cli("record", "--sensor", f"replay:{capture}", "--out", tmp_path / "again.fvcap", "--json")
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["drops"] == first["drops"]


def test_a_video_plays_on_the_simulations_clock(video):
    runs = [run_cli("simulate", "--ticks", 120, "--sensor", f"video:{video}", "--json") for _ in range(2)]
    assert all(r.returncode == 0 for r in runs), runs[0].stderr
    reports = [json.loads(r.stdout) for r in runs]
    assert reports[0]["state_hash"] == reports[1]["state_hash"]
    sensor = reports[0]["sensor"]
    assert sensor["drops"]["no person"] == EMPTY_FRAMES and sensor["tracking_ms"] > 0 and sensor["tracking_fps"] > 0


class ScriptedCapture:
    """Frames 0, 1, ... of a camera or a video (OpenCV's VideoCapture interface)."""

    def __init__(self, frames: int, fps: float = 10.0, asked_after_last=None):
        self.frames, self.fps, self.read_count, self.asked_after_last = frames, fps, 0, asked_after_last

    def isOpened(self):  # noqa: N802 - OpenCV's name
        return True

    def get(self, prop):
        return self.fps

    def read(self):
        self.read_count += 1
        if self.read_count > self.frames:
            if self.asked_after_last is not None:
                self.asked_after_last.set()
            return False, None
        return True, np.full((4, 4, 3), self.read_count, np.uint8)

    def release(self):
        pass


def scripted_capture(frames: int, fps: float, asked_after_last, source):
    return ScriptedCapture(frames, fps, asked_after_last)


class ScriptedTracker:
    """Finds a person in every frame, each only once `go` is set; notes the cores it runs on."""

    def __init__(self, go, cores=None):
        self.go = go
        if cores is not None:
            cores.put(sorted(os.sched_getaffinity(0)))

    def track(self, frame):
        self.go.wait()
        return np.zeros((33, 3)) + frame[0, 0, 0], np.ones(33)


class CrashingTracker:
    """A tracker whose process dies at its first frame (once `go` is set, if given), as a
    crash inside MediaPipe's C++ would."""

    def __init__(self, go=None):
        self.go = go

    def track(self, frame):
        if self.go is not None:
            self.go.wait()
        os._exit(3)


SPAWN = multiprocessing.get_context("spawn")   # the tracker's own kind of process
SHIPPED = dict(tracker_cores=load_sensors().source.tracker_cores, check_seconds=load_sensors().source.check_seconds)


def test_a_camera_never_makes_a_tick_wait_for_its_tracker_which_has_a_core_of_its_own():
    go, asked, cores = SPAWN.Event(), SPAWN.Event(), SPAWN.Queue()
    game = os.sched_getaffinity(0)
    camera = CameraTransport(0, False, 0.5, **SHIPPED, tracker=partial(ScriptedTracker, go, cores),
                             capture=partial(scripted_capture, 1, 10.0, asked))
    camera.open()
    try:
        tracker = set(cores.get(timeout=60))
        if len(game) > 1:   # its own core, and the game's thread keeps off it while the camera is open
            assert tracker == {max(game)} and os.sched_getaffinity(0) == game - tracker
        assert camera.read(0.0) == []                 # the tracker is still on its frame: the tick goes on
        go.set()
        assert asked.wait(60)                          # the tracker has read past the last frame ...
        camera._running.process.join(60)               # ... and ended, its frame and its end sent
        (chunk,) = camera.read(1.0)
        assert chunk and chunk[:4] == b"SKF1"
        with pytest.raises(TransportError, match="no frame"):   # a camera that stops giving frames is lost
            camera.read(2.0)
    finally:
        go.set()
        camera.close()
    assert os.sched_getaffinity(0) == game            # closed: the game has its cores back


def test_a_video_waits_for_every_frame_up_to_now_and_no_later():
    go = SPAWN.Event()
    go.set()
    video = CameraTransport("clip.avi", True, 0.5, **SHIPPED, tracker=partial(ScriptedTracker, go),
                            capture=partial(scripted_capture, 5, 10.0, None))
    video.open()
    try:
        assert len(video.read(0.25)) == 3 and not video.finished      # frames at 0, 0.1 and 0.2 s
        assert len(video.read(0.25)) == 0
        assert len(video.read(10.0)) == 2 and video.finished
    finally:
        video.close()


def test_a_tracker_that_crashes_is_one_clear_error_and_a_camera_closed_early_stops_its_tracker():
    crashing = CameraTransport("clip.avi", True, 0.5, **SHIPPED, tracker=CrashingTracker, capture=partial(scripted_capture, 5, 10.0, None))
    crashing.open()
    try:
        with pytest.raises(TransportError, match=r"video clip.avi: the tracker stopped \(exit code 3\)"):
            crashing.read(10.0)
    finally:
        crashing.close()
    go = SPAWN.Event()
    go.set()
    busy = CameraTransport("clip.avi", True, 0.5, **SHIPPED, tracker=partial(ScriptedTracker, go),
                           capture=partial(scripted_capture, 100_000, 10.0, None))
    busy.open()
    assert len(busy.read(0.05)) == 1
    process = busy._running.process
    busy.close()                                   # a full queue does not keep its process alive
    assert not process.is_alive() and process.exitcode == 0


def test_a_camera_asks_its_pipe_only_when_the_tracker_has_sent_or_check_seconds_later():
    go = SPAWN.Event()
    camera = CameraTransport(0, False, 0.5, tracker_cores=0, check_seconds=1.0, tracker=partial(CrashingTracker, go),
                             capture=partial(scripted_capture, 1, 10.0, None))
    camera.open()
    try:
        assert camera.read(0.0) == []            # asked: the tracker waits on its first frame
        go.set()
        camera._running.process.join(60)         # it died without a word: nothing sent, its count unmoved ...
        assert camera.read(0.9) == []            # ... so the pipe is not asked again before check_seconds ...
        with pytest.raises(TransportError, match=r"camera 0: the tracker stopped \(exit code 3\)"):
            camera.read(1.0)                     # ... and then the death is seen
    finally:
        camera.close()


def test_a_frame_with_nobody_is_an_empty_chunk_and_unseen_landmarks_are_untrusted():
    from engine.sensors import skeleton

    assert skf1_chunk(0, 0.0, None, 0.5) == b""
    visibility = np.linspace(0.0, 1.0, 33)
    frame = skeleton.decode(skf1_chunk(7, 0.5, (np.zeros((33, 3)), visibility), 0.5))
    assert frame.seq == 7 and frame.t_us == 500_000 and frame.layout == skeleton.MEDIAPIPE_WORLD
    assert ((frame.confidence > 0) == (visibility >= 0.5)).all()


def test_bad_camera_and_video_specs_are_one_clear_error(tmp_path):
    text = tmp_path / "notes.avi"
    text.write_text("not a video")
    absent = [("camera:0", "no camera 0")] if not Path("/dev/video0").exists() else []   # the case, where it holds
    for spec, needle in ((f"video:{tmp_path / 'missing.avi'}", "no such file"), (f"video:{text}", "not a video"),
                         ("camera:front", "expected camera[:INDEX]"), ("video:", "video needs a file"),
                         ("camera:63", "no camera 63"), *absent):
        done = run_cli("simulate", "--ticks", 10, "--sensor", spec)
        assert done.returncode == 2 and needle in done.stderr and len(done.stderr.strip().splitlines()) == 1, spec
    assert video_problem(str(text)) == "not a video OpenCV can read"


class ScriptedCameras(ScriptedCapture):
    """Camera `index` (640x480) of a machine on which only camera `present` opens."""

    def __init__(self, present: int, index: int):
        super().__init__(1)
        self.present, self.index = present, index

    def isOpened(self):  # noqa: N802 - OpenCV's name
        return self.index == self.present

    def get(self, prop):
        return {3: 640.0, 4: 480.0}[prop]


def test_a_camera_is_checked_before_the_run_through_its_device_and_opencv(tmp_path):
    cameras = partial(ScriptedCameras, 1)
    (tmp_path / "video0").touch()   # a device node that OpenCV cannot open (a capture card with no signal, say)
    (tmp_path / "video1").touch()
    assert camera_problem(1, cameras, tmp_path) is None
    assert camera_problem(0, cameras, tmp_path) == "cannot open camera 0"
    assert camera_problem(2, cameras, tmp_path).startswith(f"no camera 2 (no {tmp_path / 'video2'}")


def test_the_cameras_listed_are_those_opencv_opens():
    assert list_cameras(range(4), partial(ScriptedCameras, 2)) == [{"index": 2, "width": 640, "height": 480, "sensor": "camera:2"}]
    done = run_cli("sensors", "--json")
    assert done.returncode == 0 and json.loads(done.stdout)["cameras"] == list_cameras()


def test_a_video_as_a_clip_is_tracked_and_refused_when_the_body_is_not_all_seen(video, tmp_path):
    """`clips add VIDEO` tracks it as `--sensor video:` does; the portrait shows no hips, legs
    or feet, so no frame holds the whole body and nothing joins the library."""
    library = tmp_path / "lib"
    added = run_cli("clips", "add", video, "--name", "hopper", "--clips", library)
    assert added.returncode == 2 and "saw every joint" in added.stderr, added.stderr
    assert not library.exists() or list(library.iterdir()) == []
