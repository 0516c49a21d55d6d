"""Where the user's motion comes from: the embedded default recording, a file, or a
sensor (`--sensor SPEC`, engine/sensors/spec.py). Files that hold samples (a BVH, an
input recording) are queued up front; a sensor capture and a live sensor are polled
every tick through a BodyStream. A capture is polled on the simulation's clock, so it
replays the same way every time; only a live sensor is polled on the wall clock.
"""

from __future__ import annotations

from pathlib import Path

from components.user import UserJoints
from engine.motion.kick_matching import KickMatcher
from engine.sensors.body import BodyStream
from engine.sensors.camera import camera_problem, video_problem
from engine.sensors.capture import is_capture
from engine.sensors.spec import SensorSpec, open_source, parse_spec
from game.config import SensorConfig, load_sensors
from game.errors import UsageError
from game.match import DEFAULT_USER_MOTION, Match
from game.user_motion import load_user_motion


def sensor_spec(text: str, config: SensorConfig) -> SensorSpec:
    """A --sensor value, with the data file's defaults; a replayed file must exist, a video
    play and a camera open."""
    spec = parse_spec(text, {"skf1-serial": config.skf1_baud, "imu-serial": config.imu_baud}, config.skf1_udp_port)
    if spec.kind in ("replay", "video") and not Path(spec.path).is_file():
        raise UsageError(f"--sensor {text}: no such file {spec.path}")
    problem = video_problem(spec.path) if spec.kind == "video" else camera_problem(spec.camera) if spec.kind == "camera" \
        else None
    if problem is not None:
        raise UsageError(f"--sensor {text}: {problem}")
    return spec


class UserInput:
    """The match's user input. `pump(tick)` once per tick before the match steps."""

    def __init__(self, match: Match, sensor: str | None = None, user_motion: str | None = None,
                 record_capture: str | None = None, hid_opener=None, enumerate_fn=None):
        self.match = match
        self.feed: BodyStream | None = None
        self.live = False
        self.description = "default recording"
        self._start_tick = match.world.tick
        if sensor is None:
            path = user_motion or DEFAULT_USER_MOTION
            if user_motion and not Path(user_motion).is_file():
                raise UsageError(f"--user-motion {user_motion}: no such file")
            load_user_motion(match.inputs, path, match.spec, 1.0 / match.world.dt)
            self.description = "default recording" if user_motion is None else f"file {user_motion}"
            return
        config = load_sensors()
        spec = sensor_spec(sensor, config)
        if spec.kind == "replay" and not is_capture(spec.path):  # a BVH or an input recording
            load_user_motion(match.inputs, spec.path, match.spec, 1.0 / match.world.dt)
            self.description = f"replay of {spec.path}"
            return
        source = open_source(spec, config.source, record_capture, hid_opener, enumerate_fn)
        foot = source.recorded_spec.foot or config.strapped_foot
        matcher = match.world.resource(KickMatcher)
        self.feed = BodyStream(source, config.body, foot, matcher.leg_length, match.spec.matching.calibration_seconds)
        self.live = spec.kind not in ("replay", "video")   # a capture and a video play on the simulation's clock
        self.description = sensor

    def pump(self, now: float | None = None) -> None:
        """Poll the sensor for the coming tick: at `now` (wall seconds) when live, else at
        the tick's own time since the run began."""
        if self.feed is None:
            return
        tick = self.match.world.tick
        at = (tick - self._start_tick) * self.match.world.dt if now is None or not self.live else now
        for t, joints in self.feed.poll(at):
            self.match.inputs.push(UserJoints, tick=tick, t=t, joints=joints)

    @property
    def status(self):
        return None if self.feed is None else self.feed.source.status

    def close(self) -> None:
        if self.feed is not None:
            self.feed.source.close()
            if self.feed.source.recorder is not None:
                self.feed.source.recorder.close()


class RealTime:
    """Paces a headless run with a live sensor: tick k is run no earlier than k * dt after
    the first. Returns the wall time (seconds since the first call) to poll at."""

    def __init__(self, dt: float, clock=None, sleep=None):
        import time

        self.dt = dt
        self.clock = clock or time.monotonic
        self.sleep = sleep or time.sleep
        self._t0: float | None = None

    def wait(self, ticks_done: int) -> float:
        if self._t0 is None:
            self._t0 = self.clock()
        due = self._t0 + ticks_done * self.dt
        now = self.clock()
        if now < due:
            self.sleep(due - now)
            now = self.clock()
        return now - self._t0
