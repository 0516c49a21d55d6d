"""Sensor sources: a transport, its device's set-up, and a decoder, behind one
non-blocking `poll(now)` that returns samples and never raises for device trouble.

Bad frames are dropped and counted by reason; a device that fails is closed, shown as
disconnected, and reopened every `reconnect_seconds`; no data for `stall_seconds` shows
as a stall. `now` is the caller's clock (seconds): the wall clock when live, the
recorded time when a capture is replayed, so a replay decodes exactly as it was heard.
"""

from __future__ import annotations

import logging
import struct
from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from engine.sensors import dualshock, joycon, skeleton
from engine.sensors.capture import DATA, FEATURE, CaptureWriter, Chunk
from engine.sensors.framing import FrameError, Splitter, cobs_decode
from engine.sensors.imu import ImuSamples, decode_imf1, from_raw, parse_mpu6050_line
from engine.sensors.transports import TransportError

log = logging.getLogger("footvolley.sensors")
MAX_METRES = 20.0  # a joint farther than this from a tracker's origin is garbage


@dataclass(frozen=True)
class SkeletonSample:
    t: float                   # seconds, the source's clock
    joints: np.ndarray         # (5, 3) engine.online_hits.JOINTS, metres, Y up
    levelled: bool             # already in the runtime's frame (floor at y = 0)


@dataclass(frozen=True)
class SourceSettings:
    reconnect_seconds: float
    stall_seconds: float
    min_confidence: int        # skeleton joints below this are untrusted
    max_frame_bytes: int
    imu_rate_hz: float         # IMF1 sample spacing
    mpu_lsb_per_g: float       # the MPU6050 text sketch's ranges
    mpu_lsb_per_dps: float
    mpu_rate_hz: float         # ... and its line rate (the lines carry no time)
    joycon_acc_range_g: int
    joycon_gyro_range_dps: int
    setup_timeout_ms: int      # a set-up reply later than this: the subcommand is sent again ...
    setup_attempts: int        # ... this many times, then the device counts as lost
    min_visibility: float      # a camera's landmark MediaPipe sees less surely than this is untrusted
    tracker_cores: int         # cores a camera's tracker process keeps to itself (0: it shares the game's)
    check_seconds: float       # a camera asks its pipe at least this often (a dead tracker noticed)


@dataclass
class SourceStatus:
    name: str
    connected: bool = False
    stalled: bool = False
    frames: int = 0
    drops: Counter = field(default_factory=Counter)
    reconnects: int = 0
    clipped: int = 0            # IMU samples at a sensor's full scale
    lost: int = 0               # frames that never arrived: gaps in the frames' sequence numbers
    tracking_ms: float | None = None   # a camera's: how long its last frame took in the tracker ...
    tracking_fps: float | None = None  # ... and how many frames a second it gets through
    message: str = "not opened yet"
    _times: deque = field(default_factory=lambda: deque(maxlen=64))

    @property
    def dropped(self) -> int:
        return sum(self.drops.values())

    @property
    def fps(self) -> float:
        t = self._times
        return (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 and t[-1] > t[0] else 0.0

    def as_dict(self) -> dict:
        return {"name": self.name, "connected": self.connected, "stalled": self.stalled, "frames": self.frames,
                "dropped": self.dropped, "drops": dict(sorted(self.drops.items())), "fps": round(self.fps, 1),
                "reconnects": self.reconnects, "clipped": self.clipped, "lost": self.lost, "message": self.message,
                **({} if self.tracking_ms is None else {"tracking_ms": round(self.tracking_ms, 1)}),
                **({} if self.tracking_fps is None else {"tracking_fps": round(self.tracking_fps, 1)})}


class SequenceGaps:
    """Frames lost on the wire, from a 16-bit sequence number that wraps (SKF1, IMF1): a
    forward jump of k counts k - 1 lost; a repeat or a step back counts nothing (the time
    check drops those)."""

    def __init__(self) -> None:
        self._last: int | None = None

    def lost(self, seq: int) -> int:
        last, self._last = self._last, seq
        if last is None:
            return 0
        step = (seq - last) & 0xFFFF
        return step - 1 if 0 < step < 0x8000 else 0


class Source:
    """Base: connection management, recording, drop counting. Subclasses give `decode`."""

    def __init__(self, name: str, transport, settings: SourceSettings):
        self.transport, self.settings = transport, settings
        self.status = SourceStatus(name)
        self.recorder: CaptureWriter | None = None
        self._retry_at = float("-inf")
        self._last_data = 0.0  # set on every connect, before it is read
        self.recorded_spec: Any = None  # the SensorSpec it was opened from (engine.sensors.spec)
        self._now = 0.0
        self._t0: float | None = None

    # -- the one entry point -----------------------------------------------------
    def poll(self, now: float) -> list:
        self._now = now
        if self._t0 is None:
            self._t0 = now
        st = self.status
        if not st.connected:
            if now < self._retry_at:
                return []
            try:
                self.transport.open()
                self.setup()
            except (TransportError, FrameError) as exc:
                self.transport.close()
                self._retry_at = now + self.settings.reconnect_seconds
                if st.message != str(exc):
                    log.warning("%s: %s", st.name, exc)
                st.message = str(exc)
                return []
            if st.frames or st.reconnects or st.message.startswith("lost"):
                st.reconnects += 1
            st.connected, st.stalled, st.message = True, False, "connected"
            self._last_data = now
            log.info("%s: connected", st.name)
        try:
            chunks = self.transport.read(now)
            out = []
            for chunk in chunks:
                self._record(DATA, chunk)
                out.extend(self._decode_guarded(chunk))
            self.check()
        except (TransportError, FrameError) as exc:
            st.connected, st.message = False, f"lost: {exc}"
            self._retry_at = now + self.settings.reconnect_seconds
            log.warning("%s: %s", st.name, st.message)
            self.transport.close()
            return []
        st.clipped += sum(int(s.clipped.sum()) for s in out if isinstance(s, ImuSamples))
        if chunks:
            self._last_data = now
        stalled = now - self._last_data > self.settings.stall_seconds
        if stalled != st.stalled:
            st.stalled = stalled
            log.warning("%s: %s", st.name, "stalled: no data" if stalled else "data again")
        return out

    def close(self) -> None:
        self.transport.close()
        self.status.connected = False

    # -- for subclasses ------------------------------------------------------------
    def setup(self) -> None:
        """Talk to the device after opening it (handshakes, calibration reads)."""

    def decode(self, chunk: bytes) -> list:
        raise NotImplementedError

    def check(self) -> None:
        """After each poll's reads: raise TransportError if the device has gone quiet in a
        way that means it is lost (a set-up reply that never comes)."""

    def _decode_guarded(self, chunk: bytes) -> list:
        """decode, with any failure a decoder did not foresee counted as a dropped frame:
        nothing a device sends stops the game. (A FrameError raised out of decode is a lost
        device, and goes on to poll.)"""
        try:
            return self.decode(chunk)
        except (TransportError, FrameError):
            raise
        except Exception as exc:  # noqa: BLE001 - any decoder bug or unforeseen byte pattern
            self.undecodable(exc)
            return []

    def undecodable(self, exc: Exception) -> None:
        """A frame whose decoding failed in a way no decoder foresaw: dropped and counted by
        the exception's kind; the first of each kind is logged."""
        reason = f"undecodable ({type(exc).__name__})"
        if not self.status.drops[reason]:
            log.warning("%s: a frame could not be decoded (%s: %s); dropping such frames",
                        self.status.name, type(exc).__name__, exc)
        self.drop(reason)

    def drop(self, reason: str) -> None:
        self.status.drops[reason] += 1

    def accepted(self, count: int = 1) -> None:
        self.status.frames += count
        self.status._times.append(self._now)

    def _record(self, kind: int, data: bytes) -> None:
        if self.recorder is not None:
            self.recorder.write(self._now - (self._now if self._t0 is None else self._t0), kind, data)


class _Modes:
    """A serial stream that may carry a binary (COBS, 0x00-delimited) or a text (line)
    format: both are tried until one yields a good frame, then the stream is locked to it."""

    def __init__(self, max_frame: int, parse_binary, parse_text):
        self.modes = [(Splitter(b"\x00", max_frame), parse_binary), (Splitter(b"\n", max_frame), parse_text)]
        self.locked: int | None = None

    def feed(self, chunk: bytes, source: Source) -> list:
        out = []
        for k, (splitter, parse) in enumerate(self.modes):
            if self.locked is not None and k != self.locked:
                continue
            before = splitter.overflows
            for frame in splitter.feed(chunk):
                try:
                    got = parse(frame)
                except FrameError as exc:
                    if self.locked == k:
                        source.drop(str(exc))
                    continue
                except Exception as exc:  # noqa: BLE001 - one bad frame, not the stream
                    if self.locked == k:
                        source.undecodable(exc)
                    continue
                if got is None:
                    continue
                self.locked = k
                out.append(got)
            if self.locked == k and splitter.overflows > before:
                source.drop("overlong frame")
        if self.locked is None and chunk:
            source.drop("no frame yet")
        return out


class ReportClock:
    """Times for reports that carry no usable device clock: a fixed period from the first
    report, re-anchored to the host's clock only across a gap (a stall or a reconnect)."""

    RESYNC_SECONDS = 0.1

    def __init__(self, period: float):
        self.period = period
        self._next: float | None = None

    def reset(self) -> None:
        self._next = None

    def next(self, now: float) -> float:
        if self._next is None or now - self._next > self.RESYNC_SECONDS:
            self._next = now
        t = self._next
        self._next += self.period
        return t


class SkeletonSource(Source):
    """SKF1 frames over serial (binary COBS or the text twin) or UDP (one per datagram)."""

    def __init__(self, name, transport, settings):
        super().__init__(name, transport, settings)
        self._modes = _Modes(settings.max_frame_bytes, lambda f: skeleton.decode(cobs_decode(f)),
                             lambda line: skeleton.decode_text(line) if line.strip().startswith(b"$") else None)
        self._last_t: float | None = None
        self._gaps = SequenceGaps()

    def decode(self, chunk: bytes) -> list:
        return self._samples(self.frames(chunk))

    def frames(self, chunk: bytes) -> list:
        """The whole SKF1 frames a chunk completes (bad ones dropped and counted)."""
        return self._datagram(chunk) if self.transport.kind == "udp" else self._modes.feed(chunk, self)

    def _datagram(self, chunk: bytes) -> list:
        """The one SKF1 frame a chunk is (none when it is bad: dropped and counted)."""
        try:
            return [skeleton.decode(chunk)]
        except FrameError as exc:
            self.drop(str(exc))
        except Exception as exc:  # noqa: BLE001 - one bad datagram, not the stream
            self.undecodable(exc)
        return []

    def _samples(self, frames: list) -> list:
        out = []
        for f in frames:
            try:
                joints = skeleton.to_user_joints(f, self.settings.min_confidence)
            except FrameError as exc:
                self.drop(str(exc))
                continue
            t = f.t_us * 1e-6
            if not np.abs(joints).max() <= MAX_METRES:  # NaN fails this too
                self.drop("out of range")
                continue
            if self._last_t is not None and t <= self._last_t:
                self.drop("out of order")
                continue
            self._last_t = t
            self.status.lost += self._gaps.lost(f.seq)
            self.accepted()
            out.append(SkeletonSample(t, joints, f.frame == skeleton.RUNTIME))
        return out


class CameraSource(SkeletonSource):
    """A camera or a video through the pose tracker (engine.sensors.camera): one SKF1 frame a
    chunk, an empty chunk for a frame with nobody in it (counted as "no person")."""

    def decode(self, chunk: bytes) -> list:
        self.status.tracking_ms = getattr(self.transport, "tracking_seconds", 0.0) * 1e3   # a replay has none
        self.status.tracking_fps = getattr(self.transport, "tracking_fps", 0.0)
        if not chunk:
            self.drop("no person")
            return []
        return self._samples(self.frames(chunk))

    def frames(self, chunk: bytes) -> list:
        return self._datagram(chunk) if chunk else []


class ImuSerialSource(Source):
    """An Arduino IMU: IMF1 frames, or the MPU6050_raw sketch's 'a/g:' lines."""

    def __init__(self, name, transport, settings):
        super().__init__(name, transport, settings)
        s = settings
        self._modes = _Modes(s.max_frame_bytes, lambda f: decode_imf1(cobs_decode(f), s.imu_rate_hz)[1:],
                             self._text)
        self._text_clock = ReportClock(1.0 / s.mpu_rate_hz)
        self._last_t: float | None = None
        self._gaps = SequenceGaps()

    def setup(self) -> None:
        self.transport.write(b"\n")  # the DMP sketches wait for any byte before streaming

    def _text(self, line: bytes):
        """(no sequence number, one sample) of an MPU6050 'a/g:' line."""
        raw = parse_mpu6050_line(line)
        if raw is None:
            return None
        return None, from_raw([self._text_clock.next(self._now)], raw[None], self.settings.mpu_lsb_per_g,
                              self.settings.mpu_lsb_per_dps)

    def decode(self, chunk: bytes) -> list:
        out = []
        for seq, samples in self._modes.feed(chunk, self):
            if self._last_t is not None and samples.t[0] <= self._last_t:
                self.drop("out of order")
                continue
            if not (np.all(np.isfinite(samples.accel)) and np.all(np.isfinite(samples.gyro))):
                self.drop("not finite")
                continue
            self._last_t = float(samples.t[-1])
            if seq is not None:
                self.status.lost += self._gaps.lost(seq)
            self.accepted()
            out.append(samples)
        return out


class JoyConSource(Source):
    """A Joy-Con: calibration from SPI, IMU on, full mode 0x30; three samples per report,
    5 ms apart, on a report clock that follows the host's only across gaps.

    The set-up is a sequence of subcommands, each sent and its 0x21 reply awaited without
    blocking: polls go on reading, a reply moves to the next step, a silence longer than
    setup_timeout_ms resends, and setup_attempts silences lose the connection."""

    def __init__(self, name, transport, settings):
        super().__init__(name, transport, settings)
        self.calibration: joycon.Calibration | None = None
        self._counter = 0
        self._clock = ReportClock(3 * joycon.SAMPLE_SECONDS)
        self._steps: list[tuple[int, bytes]] = []
        self._spi: dict[int, bytes] = {}
        self._sent_at = 0.0
        self._attempts = 0

    @property
    def ready(self) -> bool:
        """The set-up is done: reports now are IMU samples."""
        return self.status.connected and not self._steps

    def setup(self) -> None:
        self.calibration = None
        self._spi = {}
        self._steps = [(joycon.SPI_READ, joycon.spi_read_args(joycon.FACTORY_CALIBRATION, 0x18)),
                       (joycon.SPI_READ, joycon.spi_read_args(joycon.USER_CALIBRATION_MAGIC, 2))]
        self._steps += joycon.init_sequence(self.settings.joycon_acc_range_g, self.settings.joycon_gyro_range_dps)
        self._attempts = 0
        self._send()
        self._clock.reset()

    def _send(self) -> None:
        command, args = self._steps[0]
        self.transport.write(joycon.subcommand(self._counter, command, args))
        self._counter += 1
        self._sent_at = self._now

    def check(self) -> None:
        if self._steps and self._now - self._sent_at > self.settings.setup_timeout_ms / 1000.0:
            self._attempts += 1
            if self._attempts >= self.settings.setup_attempts:
                raise TransportError(f"Joy-Con: no reply to subcommand {self._steps[0][0]:#04x}")
            self._send()

    def _reply(self, report: bytes) -> None:
        command, args = self._steps[0]
        data = joycon.reply_data(report, command)
        if data is None:
            return  # a reply to something else, or a report from before the set-up
        if command == joycon.SPI_READ:
            address, size = struct.unpack_from("<IB", args)
            if data[:5] != args[:5]:
                return  # a late reply to an earlier read
            self._spi[address] = data[5:5 + size]
            if address == joycon.USER_CALIBRATION_MAGIC and self._spi[address] == b"\xb2\xa1":
                self._steps.insert(1, (joycon.SPI_READ, joycon.spi_read_args(joycon.USER_CALIBRATION, 0x18)))
        self._steps.pop(0)
        self._attempts = 0
        if self._steps and self._steps[0][0] == joycon.ENABLE_IMU:  # the reads are done
            self.calibration = joycon.Calibration.parse(
                self._spi.get(joycon.USER_CALIBRATION, self._spi[joycon.FACTORY_CALIBRATION]))
        if self._steps:
            self._send()

    def decode(self, report: bytes) -> list:
        if self._steps:
            if report and report[0] == 0x21:
                self._reply(report)
            return []
        if not report or report[0] == 0x21:
            return []  # a late subcommand reply
        assert self.calibration is not None  # parsed from the SPI reads the set-up steps made
        try:
            _, samples = joycon.decode_full_report(report, self.calibration, self.settings.joycon_acc_range_g,
                                                   self._clock.next(self._now))
        except FrameError as exc:
            self.drop(str(exc))
            return []
        self.accepted()
        return [samples]


class DualShockSource(Source):
    """A DualShock 4 or DualSense, USB or Bluetooth: calibration from its feature report
    (which also switches a Bluetooth pad to full reports), then one sample per report."""

    def __init__(self, name, transport, settings):
        super().__init__(name, transport, settings)
        self.layout: dualshock.Layout | None = None
        self.calibration: dualshock.Calibration | None = None
        self._stamp: int | None = None
        self._t = 0.0

    def setup(self) -> None:
        pad = "dualsense" if self.transport.product_id in dualshock.DUALSENSE_PRODUCTS else "ds4"
        self.layout = dualshock.LAYOUTS[(pad, bool(self.transport.bluetooth))]
        report = self.transport.feature(self.layout.calibration_id, self.layout.calibration_size)
        self._record(FEATURE, report)
        self.calibration = dualshock.Calibration.parse(report, self.layout)
        self._stamp = None

    def decode(self, report: bytes) -> list:
        assert self.layout is not None and self.calibration is not None  # both set up on connecting
        try:
            got = dualshock.decode_report(report, self.layout, self.calibration)
        except FrameError as exc:
            self.drop(str(exc))
            return []
        if got is None:
            return []  # a short Bluetooth report, before full mode
        stamp, sample = got
        wrap = 1 << (8 * self.layout.timestamp_bytes)
        if self._stamp is not None:
            self._t += ((stamp - self._stamp) % wrap) * self.layout.timestamp_seconds
        self._stamp = stamp
        self.accepted()
        return [ImuSamples(np.array([self._t]), sample.accel, sample.gyro, sample.clipped)]


# -- replay ------------------------------------------------------------------------
class ReplayTransport:
    """A capture played back as the transport it was recorded from: data chunks come out
    when `now` (seconds since the replay began) reaches their time (a device's replies to
    the set-up among them); feature reports are answered from the capture; writes go
    nowhere."""

    def __init__(self, header: dict, chunks: list[Chunk]):
        self.kind = header["transport"]
        self.product_id = header.get("product_id")
        self.bluetooth = bool(header.get("bluetooth", False))
        self._data = [c for c in chunks if c.kind == DATA]
        self._features = {c.data[0]: c.data for c in chunks if c.kind == FEATURE and c.data}
        self._next = 0
        self._start: float | None = None

    @property
    def finished(self) -> bool:
        return self._next >= len(self._data)

    def open(self) -> None:
        pass

    def read(self, now: float) -> list[bytes]:
        if self._start is None:
            self._start = now
        out = []
        while self._next < len(self._data) and self._data[self._next].t <= now - self._start + 1e-9:
            out.append(self._data[self._next].data)
            self._next += 1
        return out

    def write(self, data: bytes) -> None:
        pass

    def feature(self, report_id: int, size: int) -> bytes:
        if report_id not in self._features:
            raise TransportError(f"the capture holds no feature report {report_id:#04x}")
        return self._features[report_id]

    def close(self) -> None:
        pass


SOURCE_CLASSES = {"skf1-serial": SkeletonSource, "skf1-udp": SkeletonSource, "imu-serial": ImuSerialSource,
                  "joycon": JoyConSource, "dualshock": DualShockSource, "camera": CameraSource, "video": CameraSource}
