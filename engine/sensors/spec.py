"""Sensor specs as the CLI takes them, and opening the source a spec names.

    replay:PATH                a capture (.fvcap); the game also takes a BVH or an input recording
    skf1-serial:PORT[@BAUD]    SKF1 skeleton frames over serial (PORT may be a pyserial URL)
    skf1-udp:[HOST:]PORT       SKF1 frames, one per UDP datagram
    joycon[:L|R]               a Joy-Con over HID (default: whichever is connected)
    dualshock                  a DualShock 4 or DualSense over HID, USB or Bluetooth
    imu-serial:PORT[@BAUD]     an Arduino IMU: IMF1 frames or MPU6050 'a/g:' lines
    camera[:INDEX]             a webcam through OpenCV and MediaPipe Pose (default index 0)
    video:FILE                 a recorded video, tracked the same way, on the simulation's clock
"""

from __future__ import annotations

from dataclasses import dataclass

from engine.ecs.errors import EngineError, RecordingError
from engine.sensors import dualshock, joycon
from engine.sensors.camera import CameraTransport
from engine.sensors.capture import CaptureWriter, read_capture
from engine.sensors.sources import SOURCE_CLASSES, ReplayTransport, Source, SourceSettings
from engine.sensors.transports import HidTransport, SerialTransport, UdpTransport

KINDS = ("replay", "skf1-serial", "skf1-udp", "joycon", "dualshock", "imu-serial", "camera", "video")


class SensorSpecError(EngineError):
    """A --sensor value that names no source."""


@dataclass(frozen=True)
class SensorSpec:
    text: str
    kind: str
    port: str = ""            # serial port or URL
    baud: int = 0
    host: str = ""
    udp_port: int = 0
    side: str = ""            # Joy-Con L or R ("" either)
    path: str = ""            # replay, video
    camera: int = 0           # a camera's index (OpenCV's)

    @property
    def foot(self) -> str | None:
        """The foot a single strapped device is on, where the spec says it."""
        return {"L": "left", "R": "right"}.get(self.side)


def parse_spec(text: str, default_baud: dict, default_udp_port: int) -> SensorSpec:
    kind, _, rest = text.partition(":")
    if kind not in KINDS:
        raise SensorSpecError(f"--sensor {text!r}: unknown source {kind!r} (one of {', '.join(KINDS)})")
    if kind == "replay":
        if not rest:
            raise SensorSpecError(f"--sensor {text!r}: replay needs a file, replay:PATH")
        return SensorSpec(text, kind, path=rest)
    if kind in ("skf1-serial", "imu-serial"):
        port, at, baud = rest.rpartition("@") if "@" in rest else (rest, "", "")
        if not port:
            raise SensorSpecError(f"--sensor {text!r}: {kind} needs a port, {kind}:PORT[@BAUD]")
        try:
            rate = int(baud) if at else default_baud[kind]
        except ValueError:
            rate = 0
        if rate <= 0:
            raise SensorSpecError(f"--sensor {text!r}: baud rate {baud!r} is not a positive integer")
        return SensorSpec(text, kind, port=port, baud=rate)
    if kind == "skf1-udp":
        host, _, port = rest.rpartition(":")
        try:
            number = int(port) if port else default_udp_port
        except ValueError:
            number = -1
        if not 0 <= number <= 65535:
            raise SensorSpecError(f"--sensor {text!r}: UDP port {port!r} is not 0 to 65535")
        return SensorSpec(text, kind, host=host or "0.0.0.0", udp_port=number)
    if kind == "camera":
        if rest and not rest.isdigit():
            raise SensorSpecError(f"--sensor {text!r}: expected camera[:INDEX], INDEX a whole number")
        return SensorSpec(text, kind, camera=int(rest or 0))
    if kind == "video":
        if not rest:
            raise SensorSpecError(f"--sensor {text!r}: video needs a file, video:FILE")
        return SensorSpec(text, kind, path=rest)
    if kind == "joycon":
        if rest not in ("", "L", "R"):
            raise SensorSpecError(f"--sensor {text!r}: a Joy-Con is joycon, joycon:L or joycon:R")
        return SensorSpec(text, kind, side=rest)
    if rest:
        raise SensorSpecError(f"--sensor {text!r}: dualshock takes no argument")
    return SensorSpec(text, kind)


def transport_for(spec: SensorSpec, settings: SourceSettings, hid_opener=None, enumerate_fn=None):
    if spec.kind in ("camera", "video"):
        return CameraTransport(spec.camera if spec.kind == "camera" else spec.path, spec.kind == "video",
                               settings.min_visibility, tracker_cores=settings.tracker_cores,
                               check_seconds=settings.check_seconds)
    if spec.kind in ("skf1-serial", "imu-serial"):
        return SerialTransport(spec.port, spec.baud)
    if spec.kind == "skf1-udp":
        return UdpTransport(spec.host, spec.udp_port)
    if spec.kind == "joycon":
        products = {p: s for p, s in joycon.PRODUCTS.items() if not spec.side or s == spec.side}
        return HidTransport(joycon.VENDOR, products, hid_opener, enumerate_fn)
    products = {**dualshock.DS4_PRODUCTS, **dualshock.DUALSENSE_PRODUCTS}
    return HidTransport(dualshock.VENDOR, products, hid_opener, enumerate_fn)


def open_source(spec: SensorSpec, settings: SourceSettings, record_to=None, hid_opener=None,
                enumerate_fn=None) -> Source:
    """The source a live spec names (not yet connected: its first poll opens it). A capture
    (replay:*.fvcap) comes back as the source it was recorded from, fed from the file."""
    if spec.kind == "replay":
        header, chunks = read_capture(spec.path)
        try:
            recorded = parse_spec(header["sensor"], {"skf1-serial": 1, "imu-serial": 1}, 0)
        except SensorSpecError as exc:
            raise RecordingError(f"{spec.path}: bad header (sensor: {exc})") from None
        if recorded.kind not in SOURCE_CLASSES:
            raise RecordingError(f"{spec.path}: bad header (sensor {header['sensor']!r} is not a device)")
        source = SOURCE_CLASSES[recorded.kind](spec.text, ReplayTransport(header, chunks), settings)
        source.recorded_spec = recorded
    else:
        source = SOURCE_CLASSES[spec.kind](spec.text, transport_for(spec, settings, hid_opener, enumerate_fn), settings)
        source.recorded_spec = spec
    if record_to is not None:
        source.recorder = CaptureWriter(record_to, lambda: capture_header(source))
    return source


def capture_header(source: Source) -> dict:
    t = source.transport
    return {"sensor": source.recorded_spec.text, "transport": t.kind,
            "product_id": getattr(t, "product_id", None), "bluetooth": bool(getattr(t, "bluetooth", False))}
