"""A stand-in camera for the benchmarks: matplotlib's photograph of a person, one frame each
1/fps s, OpenCV's VideoCapture interface. A module of its own because the tracker's process
makes the camera there, and a spawned process imports its target's module (a light import)."""

import time


class PacedPhotograph:
    """read() gives the photograph when its frame is due, as a camera's blocking read does."""

    def __init__(self, fps: float, source):
        import cv2
        from matplotlib import cbook

        self.fps, self._due = fps, time.perf_counter()
        self._frame = cv2.imread(str(cbook.get_sample_data("grace_hopper.jpg", asfileobj=False)))

    def isOpened(self):  # noqa: N802 - OpenCV's name
        return True

    def get(self, prop):
        return self.fps

    def read(self):
        self._due = max(self._due + 1.0 / self.fps, time.perf_counter())   # a late reader gets the newest frame, not a backlog
        time.sleep(max(0.0, self._due - time.perf_counter()))
        return True, self._frame

    def release(self):
        pass
