"""A webcam or a recorded video as the skeleton sensor: each frame through MediaPipe Pose's
world landmarks (33 joints, metres, origin between the hips) into an SKF1 frame of the
MEDIAPIPE_WORLD layout, so the user's joints, the floor, the S_H detection and the D_m
match are the skeleton path's own (engine.sensors.skeleton). A landmark whose visibility
is below `min_visibility` gets confidence 0, which the skeleton path does not trust.

The tracker runs in a process of its own, ahead of the game (on its own core: beside a
thread, MediaPipe's graph took the GIL and the tick's core: a tick's p99 rose 1.4x, the
tracker fell to 20 frames/s), and `read(now)` hands over what it has tracked:
- a camera never waits: a slow frame arrives late, a tick is never late;
- a video plays at its own frame rate on the simulation's clock (frame k at k / fps s) and
  `read(now)` waits until every frame up to `now` is tracked, so a run with a video gives
  the same frames on the same ticks however fast the machine is, as a capture does.
A frame in which MediaPipe finds nobody is an empty chunk (CameraSource counts it as "no
person"), so a capture of a camera records those too.

MediaPipe and OpenCV are the `camera` extra (requirements-camera.txt): imported only when a
camera or video is opened.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import select
import time
from collections import deque
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from engine.sensors import skeleton
from engine.sensors.transports import TransportError

CONFIDENT, UNTRUSTED = 3, 0     # the SKF1 confidence byte of a landmark MediaPipe sees, and of one it does not
LITE_MODEL = Path("modules", "pose_landmark", "pose_landmark_lite.tflite")   # inside the mediapipe package


NO_CAMERA_EXTRA = ("cameras and videos need the camera extra (OpenCV and MediaPipe): "
                   "pip install --no-deps -r requirements-camera.txt")


def opencv_capture():
    """OpenCV's VideoCapture, or None without the camera extra."""
    try:
        import cv2
    except ImportError:
        return None
    return cv2.VideoCapture


class PoseTracker:
    """MediaPipe Pose on BGR frames: (landmarks (33, 3) in metres, visibility (33,)) or None
    when it finds nobody. Tracks from frame to frame (not single images), as a camera needs."""

    def __init__(self) -> None:
        import warnings

        # protobuf's deprecation notice about MediaPipe's own use of it, printed on every frame otherwise
        warnings.filterwarnings("ignore", message="SymbolDatabase.GetPrototype", category=UserWarning)
        import mediapipe as mp
        self._pose = mp.solutions.pose.Pose(static_image_mode=False, model_complexity=model_complexity())

    def track(self, bgr: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        import cv2

        found = self._pose.process(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)).pose_world_landmarks
        if found is None:
            return None
        rows = np.array([[p.x, p.y, p.z, p.visibility] for p in found.landmark], np.float64)
        return rows[:, :3], rows[:, 3]


def model_complexity() -> int:
    """MediaPipe Pose's model: 0, the lite one (1.5x faster), where the set-up has put it
    beside the wheel's; else 1, the full one the wheel ships (MediaPipe would try to
    download any other, which cannot work offline)."""
    import mediapipe

    return 0 if (Path(mediapipe.__file__).parent / LITE_MODEL).is_file() else 1


def skf1_chunk(seq: int, t: float, tracked: tuple[np.ndarray, np.ndarray] | None, min_visibility: float) -> bytes:
    """One tracked frame as an SKF1 datagram; b"" when nobody was found."""
    if tracked is None:
        return b""
    landmarks, visibility = tracked
    confidence = np.where(visibility >= min_visibility, CONFIDENT, UNTRUSTED).astype(np.uint8)
    frame = skeleton.SkeletonFrame(skeleton.MEDIAPIPE_WORLD, skeleton.NATIVE, 0, seq & 0xFFFF, int(round(t * 1e6)),
                                   np.arange(landmarks.shape[0]), landmarks, confidence)
    return skeleton.encode(frame, int16_mm=False)


class Tracked(NamedTuple):
    """One frame as the tracker process hands it over."""
    t: float              # s: the frame's time (a video's on its own clock, a camera's since it opened)
    chunk: bytes          # its SKF1 datagram (b"": nobody in it)
    seconds: float        # how long the tracker took on it
    at: float             # time.perf_counter() when it was done (CLOCK_MONOTONIC: one clock for every process)


def _described(source: int | str, video: bool) -> str:
    """How errors name a camera or a video."""
    return f"video {source}" if video else f"camera {source}"


class Stopped(NamedTuple):
    """The tracker process's last item: the video has ended, the camera was closed, or why it failed."""
    failure: str | None


def tracker_core(keep_to_itself: int) -> int | None:
    """The core the tracker process runs on, alone: the last of this process's, when
    `keep_to_itself` (data/sensors.toml [camera] tracker_cores) is 1 and the game keeps
    another (None: it shares every core; always where the system has no affinities, as macOS)."""
    if not hasattr(os, "sched_getaffinity"):
        return None
    cores = sorted(os.sched_getaffinity(0))
    return cores[-1] if keep_to_itself and len(cores) > keep_to_itself else None


def track_frames(source: int | str, video: bool, fps: float, min_visibility: float, core: int | None,
                 make_tracker, make_capture, out, sent, stop) -> None:
    """The tracker process: read, track and send every frame (Tracked) down the pipe `out`
    until the video ends or `stop` is set, then Stopped, counting in `sent` (a shared
    integer) what it has sent. On its own core (`core`),
    MediaPipe's graph threads neither share the GIL with the tick nor take its core. A full
    pipe holds it back: a video is tracked ahead of the game by at most a pipe's worth."""
    if core is not None:
        os.sched_setaffinity(0, {core})   # before the graph starts its threads: they keep to it too
    what = _described(source, video)
    capture, failure = None, None
    try:
        capture = (make_capture or opencv_capture())(source)
        if not video and hasattr(capture, "set"):
            capture.set(38, 1)   # cv2.CAP_PROP_BUFFERSIZE: a slow tracker gets the newest frame, not a queue of old ones
        tracker = (make_tracker or PoseTracker)()
        start, seq = time.monotonic(), 0
        while not stop.is_set():
            ok, frame = capture.read()
            if not ok:
                if not video:
                    failure = f"{what}: no frame (unplugged?)"
                break
            t = seq / fps if video else time.monotonic() - start
            t0 = time.perf_counter()
            tracked = tracker.track(frame)
            done = time.perf_counter()
            out.send(Tracked(t, skf1_chunk(seq, t, tracked, min_visibility), done - t0, done))
            sent.value += 1
            seq += 1
    except Exception as exc:  # noqa: BLE001 - whatever the tracker raises, the game goes on without it
        failure = f"{what}: the tracker failed ({type(exc).__name__}: {exc})"
    finally:
        if capture is not None:
            capture.release()
        out.send(Stopped(failure))
        sent.value += 1
        out.close()


class _Running(NamedTuple):
    """An open camera's tracker process and what the game holds of it."""
    process: multiprocessing.process.BaseProcess
    pipe: Connection     # the tracker's items come down it ...
    ready: Any           # ... and this select.poll says when one is there (a system call) ...
    sent: Any            # ... as this shared integer, the items it has sent, does (a memory read)
    stop: Any            # a multiprocessing Event: set, the tracker ends


class CameraTransport:
    """Frames from OpenCV (a camera index, or a video file with `video=True`), tracked in a
    process of their own into SKF1 chunks; `read(now)` as the module says. `tracker` makes
    the tracker and `capture` the frame source (cv2.VideoCapture by default), both in that
    process, so both must pickle (tests give their own). With `tracker_cores` 1 the
    tracker has the last core to itself and the game's thread keeps off it while the
    camera is open. A camera's `read` asks the pipe only when the tracker's count of what
    it has sent has moved, or `check_seconds` after it last asked (by `now`): a tracker that
    died without a word is noticed that late at most."""

    kind = "camera"

    def __init__(self, source: int | str, video: bool, min_visibility: float, *, tracker_cores: int,
                 check_seconds: float, tracker=None, capture=None):
        self.source, self.video, self.min_visibility = source, video, min_visibility
        self.tracker_cores, self.check_seconds = tracker_cores, check_seconds
        self._make_tracker, self._make_capture = tracker, capture
        self._running: _Running | None = None
        self._game_cores: set[int] | None = None    # the game thread's cores before the tracker took one
        self._held: list[Tracked] = []              # tracked, not yet due
        self._received = 0                          # the tracker's items taken from the pipe
        self._asked_at = -math.inf                  # `now` when the pipe was last asked
        self._ended = False
        self._failure: str | None = None
        self.tracking_seconds = 0.0                  # the last frame's time in the tracker
        self._tracked_at: deque[float] = deque(maxlen=32)   # when the last frames were tracked (wall clock)

    def _what(self) -> str:
        return _described(self.source, self.video)

    def open(self) -> None:
        make = self._make_capture or opencv_capture()
        if make is None:
            raise TransportError(NO_CAMERA_EXTRA)
        capture = make(self.source)   # opened here to say at once what is wrong; the tracker opens its own
        try:
            if not capture.isOpened():
                raise TransportError(f"cannot open {self._what()}")
            fps = float(capture.get(5)) if self.video else 0.0   # 5: cv2.CAP_PROP_FPS
            if self.video and not (math.isfinite(fps) and fps > 0):
                raise TransportError(f"{self._what()}: no frame rate")
        finally:
            capture.release()
        spawn = multiprocessing.get_context("spawn")   # (a fork would copy the game's threads and GL context)
        pipe, sending = spawn.Pipe(duplex=False)
        stop, sent = spawn.Event(), spawn.RawValue("Q", 0)   # (only the tracker writes it: no lock)
        self._held, self._ended, self._failure = [], False, None
        self._received, self._asked_at = 0, -math.inf
        core = tracker_core(self.tracker_cores)
        process = spawn.Process(target=track_frames, name="footvolley-tracker", daemon=True,
                                args=(self.source, self.video, fps, self.min_visibility, core, self._make_tracker,
                                      self._make_capture, sending, sent, stop))
        process.start()
        sending.close()   # the tracker's end only: the pipe then ends when its process does
        ready = select.poll()
        ready.register(pipe.fileno(), select.POLLIN)
        self._running = _Running(process=process, pipe=pipe, ready=ready, sent=sent, stop=stop)
        if core is not None:
            self._game_cores = os.sched_getaffinity(0)
            os.sched_setaffinity(0, self._game_cores - {core})

    def _next(self, wait: bool, now: float):
        """The tracker's next item; None when there is none now (`wait`: until there is one).
        A tracker process that died without a word (a crash inside MediaPipe) is Stopped."""
        run = self._running
        if run is None:
            return Stopped(f"{self._what()}: not open")
        self._asked_at = now
        if not run.ready.poll(-1 if wait else 0):   # (Connection.poll makes a selector each time: 5 us)
            return None
        try:
            item = run.pipe.recv()
            self._received += 1
            return item
        except EOFError:
            run.process.join()
            return Stopped(f"{self._what()}: the tracker stopped (exit code {run.process.exitcode})")

    def read(self, now: float) -> list[bytes]:
        run = self._running
        if (run is not None and not self._held and not self._ended and not self.video
                and run.sent.value == self._received and 0.0 <= now - self._asked_at < self.check_seconds):
            return []   # nothing new, by a memory read: asking the pipe is a system call (2 us, 5% of a tick)
        out = []
        while True:
            if self._held:
                if self.video and self._held[0].t > now:
                    break
                out.append(self._held.pop(0).chunk)
                continue
            if self._ended:
                break
            item = self._next(self.video, now)   # a video waits for the frames up to `now`; a camera takes what is there
            if item is None:
                break
            if isinstance(item, Stopped):
                self._ended, self._failure = True, item.failure
                continue
            self.tracking_seconds = item.seconds
            self._tracked_at.append(item.at)
            self._held.append(item)
        if self._ended and self._failure is not None and not out:   # the frames before it are handed over first
            failure, self._failure = self._failure, None
            raise TransportError(failure)
        return out

    @property
    def tracking_fps(self) -> float:
        """Frames the tracker has been getting through per second (wall clock), lately."""
        done = list(self._tracked_at)
        return (len(done) - 1) / (done[-1] - done[0]) if len(done) > 1 and done[-1] > done[0] else 0.0

    @property
    def finished(self) -> bool:
        """A video whose every frame has been read."""
        return self._ended and not self._held

    def write(self, data: bytes) -> None:
        """Nothing is sent to a camera."""

    def close(self) -> None:
        """Stop the tracker process. What it still sends is read and let go while it ends
        (a process blocked on a full pipe cannot see `stop`); what was read before is kept."""
        run, self._running = self._running, None
        if run is not None:
            run.stop.set()
            try:
                while True:
                    run.pipe.recv()
            except EOFError:
                pass
            run.process.join()
            run.pipe.close()
        if self._game_cores is not None:
            os.sched_setaffinity(0, self._game_cores)
            self._game_cores = None


def video_problem(path: str, capture=None) -> str | None:
    """Why `path` cannot be played as a video (None: it can): checked before a run starts, so
    a bad file is an error rather than a device that never connects."""
    capture = capture or opencv_capture()
    if capture is None:
        return NO_CAMERA_EXTRA
    video = capture(path)
    try:
        if not video.isOpened() or not video.read()[0]:
            return "not a video OpenCV can read"
        fps = float(video.get(5))   # cv2.CAP_PROP_FPS
        return None if math.isfinite(fps) and fps > 0 else "the video has no frame rate"
    finally:
        video.release()


def camera_problem(index: int, capture=None, devices: Path = Path("/dev")) -> str | None:
    """Why camera `index` cannot be opened (None: it can): checked before a run starts, as a
    video is, so a missing camera is an error rather than a device that never connects. On
    Linux a camera is /dev/videoN: an index with none is refused without asking OpenCV
    (which would print its own warnings)."""
    capture = capture or opencv_capture()
    if capture is None:
        return NO_CAMERA_EXTRA
    if devices.is_dir() and not (devices / f"video{index}").exists():
        return f"no camera {index} (no {devices / f'video{index}'}; `footvolley sensors` lists the cameras)"
    camera = capture(index)
    try:
        return None if camera.isOpened() else f"cannot open camera {index}"
    finally:
        camera.release()


def list_cameras(indices=None, capture=None) -> list[dict]:
    """The cameras OpenCV can open (`--sensor camera:INDEX`), with their frame size: of
    `indices`, by default the /dev/videoN there are; empty without the camera extra."""
    capture = capture or opencv_capture()
    if capture is None:
        return []
    if indices is None:   # probing an index with no device makes OpenCV print warnings
        indices = sorted(int(p.name[5:]) for p in Path("/dev").glob("video*") if p.name[5:].isdigit())
    found = []
    for index in indices:
        cam = capture(index)
        if cam.isOpened():
            found.append({"index": index, "width": int(cam.get(3)), "height": int(cam.get(4)),   # CAP_PROP_FRAME_*
                          "sensor": f"camera:{index}"})
        cam.release()
    return found
