"""A webcam or a recorded video as the skeleton sensor: each frame through MediaPipe Pose's
world landmarks (33 joints, metres, origin between the hips) into an SKF1 frame of the
MEDIAPIPE_WORLD layout, so the user's joints, the floor, the S_H detection and the D_m
match are the skeleton path's own (engine.sensors.skeleton). A landmark whose visibility
is below `min_visibility` gets confidence 0, which the skeleton path does not trust.

The tracker runs on a worker thread, ahead of the game, and `read(now)` hands over what it
has tracked:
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
import queue
import threading
import time
from collections import deque
from pathlib import Path

import numpy as np

from engine.sensors import skeleton
from engine.sensors.transports import TransportError

CONFIDENT, UNTRUSTED = 3, 0     # the SKF1 confidence byte of a landmark MediaPipe sees, and of one it does not
LITE_MODEL = Path("modules", "pose_landmark", "pose_landmark_lite.tflite")   # inside the mediapipe package
_END = None                     # the worker's last item: the video has ended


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


class CameraTransport:
    """Frames from OpenCV (a camera index, or a video file with `video=True`), tracked on a
    worker thread into SKF1 chunks; `read(now)` as the module says. `tracker` makes the
    tracker (on the worker thread: MediaPipe's graph stays on the thread that runs it) and
    `capture` the frame source (cv2.VideoCapture by default); tests give their own."""

    kind = "camera"

    def __init__(self, source: int | str, video: bool, min_visibility: float, tracker=None, capture=None):
        self.source, self.video, self.min_visibility = source, video, min_visibility
        self._make_tracker = tracker or PoseTracker
        self._make_capture = capture
        self._queue: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._held: list[tuple[float, bytes]] = []   # tracked, not yet due
        self._ended = False
        self._failure: str | None = None
        self.tracking_seconds = 0.0                  # the last frame's time in the tracker
        self._tracked_at: deque[float] = deque(maxlen=32)   # when the last frames were tracked (wall clock)

    def _what(self) -> str:
        return f"video {self.source}" if self.video else f"camera {self.source}"

    def open(self) -> None:
        make = self._make_capture or opencv_capture()
        if make is None:
            raise TransportError(NO_CAMERA_EXTRA)
        capture = make(self.source)
        if not capture.isOpened():
            capture.release()
            raise TransportError(f"cannot open {self._what()}")
        if not self.video and hasattr(capture, "set"):
            capture.set(38, 1)   # cv2.CAP_PROP_BUFFERSIZE: a slow tracker gets the newest frame, not a queue of old ones
        fps = float(capture.get(5)) if self.video else 0.0   # 5: cv2.CAP_PROP_FPS
        if self.video and not (math.isfinite(fps) and fps > 0):
            capture.release()
            raise TransportError(f"{self._what()}: no frame rate")
        self._queue, self._held, self._ended, self._failure = queue.Queue(), [], False, None
        self._stop.clear()
        self._thread = threading.Thread(target=self._work, args=(capture, fps), name="footvolley-tracker", daemon=True)
        self._thread.start()

    def _work(self, capture, fps: float) -> None:
        """The worker: read, track and queue every frame until the video ends or close()."""
        try:
            tracker = self._make_tracker()
            start, seq = time.monotonic(), 0
            while not self._stop.is_set():
                ok, frame = capture.read()
                if not ok:
                    if not self.video:
                        self._failure = f"{self._what()}: no frame (unplugged?)"
                    break
                t = seq / fps if self.video else time.monotonic() - start
                t0 = time.perf_counter()
                tracked = tracker.track(frame)
                self.tracking_seconds = time.perf_counter() - t0
                self._tracked_at.append(time.perf_counter())
                self._queue.put((t, skf1_chunk(seq, t, tracked, self.min_visibility)))
                seq += 1
        except Exception as exc:  # noqa: BLE001 - whatever the tracker raises, the game goes on without it
            self._failure = f"{self._what()}: the tracker failed ({type(exc).__name__}: {exc})"
        finally:
            capture.release()
            self._queue.put(_END)

    def read(self, now: float) -> list[bytes]:
        out = []
        while True:
            if self._held:
                if self.video and self._held[0][0] > now:
                    break
                out.append(self._held.pop(0)[1])
                continue
            if self._ended:
                break
            try:   # a video waits for the frames up to `now`; a camera takes what is there
                item = self._queue.get(block=self.video)
            except queue.Empty:
                break
            if item is _END:
                self._ended = True
                continue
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
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None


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
