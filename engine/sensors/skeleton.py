"""SKF1 skeleton frames (the sensor note's proposed wire format) and the body-tracker
joint layouts they carry: Kinect v2, Azure Kinect body tracking, MediaPipe Pose.

Binary frame, little-endian, COBS-framed with a 0x00 delimiter on serial, one per
datagram on UDP:

    0  "SKF1"          4  u8 layout        5  u8 flags (bit0 int16 mm, bit1 confidence)
    6  u8 frame (0 native, 1 runtime)      7  u8 body id     8  u16 sequence
    10 u16 joints N    12 u64 capture time in microseconds
    20 N x u8 joint ids (layout 0x80 only)
    .. N x (3 x int16 mm | 3 x f32 m) [+ u8 confidence]
    -2 u16 CRC-16/CCITT-FALSE over everything before it

Text twin: $SKF1,<layout>,<seq>,<t_us>,<body>,<N>,x,y,z,c,...*HH\\r\\n, positions in mm,
HH the XOR of the bytes between '$' and '*'. Custom-subset (0x80) joint ids are Kinect v2
JointType values.

`to_user_joints` turns a frame into the runtime's five user joints (engine.online_hits
JOINTS: root, left hip, right hip, left foot, right foot), in metres with Y up.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from engine.sensors.framing import FrameError, crc16_ccitt, nmea_checksum

MAGIC = b"SKF1"
HEADER = struct.Struct("<4sBBBBHHQ")
KINECT_V2, AZURE_KINECT, MEDIAPIPE_WORLD, MEDIAPIPE_IMAGE, CUSTOM = 1, 2, 3, 4, 0x80
FLAG_INT16_MM, FLAG_CONFIDENCE = 1, 2
NATIVE, RUNTIME = 0, 1
_ROW_TYPES = {(mm, c): np.dtype([("p", "<i2" if mm else "<f4", (3,))] + ([("c", "u1")] if c else []))
              for mm in (True, False) for c in (True, False)}  # one joint's bytes


@dataclass(frozen=True)
class Layout:
    name: str
    joints: int
    root: tuple[int, ...]          # joint ids averaged into the root
    left_hip: int
    right_hip: int
    left_foot: int
    right_foot: int
    axes: tuple[float, float, float]  # native axis signs into the runtime's (x, y up, z)
    metres_per_unit: float          # of float32 frames (int16 frames are always mm)


LAYOUTS = {
    # Kinect v2 CameraSpacePoint: metres, Y up, right-handed.
    KINECT_V2: Layout("kinect-v2", 25, (0,), 12, 16, 15, 19, (1.0, 1.0, 1.0), 1.0),
    # Azure Kinect depth camera: millimetres, +Y down, +Z forward -> turned about X.
    AZURE_KINECT: Layout("azure-kinect", 32, (0,), 18, 22, 21, 25, (1.0, -1.0, -1.0), 0.001),
    # MediaPipe world landmarks: metres, origin at the hips, image axes (+Y down).
    MEDIAPIPE_WORLD: Layout("mediapipe-world", 33, (23, 24), 23, 24, 31, 32, (1.0, -1.0, -1.0), 1.0),
    # MediaPipe image landmarks: fractions of the image; scale is undone by leg length.
    MEDIAPIPE_IMAGE: Layout("mediapipe-image", 33, (23, 24), 23, 24, 31, 32, (1.0, -1.0, -1.0), 1.0),
}


@dataclass(frozen=True)
class SkeletonFrame:
    layout: int
    frame: int                     # NATIVE or RUNTIME
    body: int
    seq: int
    t_us: int
    ids: np.ndarray                # (N,) joint ids of the layout's enum
    positions: np.ndarray          # (N, 3) metres (image fractions for MediaPipe image), source axes
    confidence: np.ndarray | None  # (N,) uint8


def encode(frame: SkeletonFrame, int16_mm: bool = True) -> bytes:
    n = frame.ids.shape[0]
    flags = (FLAG_INT16_MM if int16_mm else 0) | (FLAG_CONFIDENCE if frame.confidence is not None else 0)
    out = bytearray(HEADER.pack(MAGIC, frame.layout, flags, frame.frame, frame.body, frame.seq & 0xFFFF, n,
                                frame.t_us))
    if frame.layout == CUSTOM:
        out += frame.ids.astype(np.uint8).tobytes()
    pos = np.asarray(frame.positions, np.float64)
    if int16_mm:
        cols = [np.clip(np.round(pos * 1000.0), -32768, 32767).astype("<i2").view(np.uint8).reshape(n, 6)]
    else:
        cols = [(pos / _float_unit(frame.layout)).astype("<f4").view(np.uint8).reshape(n, 12)]
    if frame.confidence is not None:
        cols.append(frame.confidence.astype(np.uint8).reshape(n, 1))
    out += np.hstack(cols).tobytes()
    out += struct.pack("<H", crc16_ccitt(bytes(out)))
    return bytes(out)


def decode(payload: bytes) -> SkeletonFrame:
    """One binary frame (COBS already removed). Raises FrameError naming what is wrong."""
    if len(payload) < HEADER.size + 2:
        raise FrameError(f"SKF1: frame of {len(payload)} bytes is shorter than a header")
    if crc16_ccitt(payload[:-2]) != struct.unpack_from("<H", payload, len(payload) - 2)[0]:
        raise FrameError("SKF1: CRC mismatch")
    magic, layout, flags, frame, body, seq, n, t_us = HEADER.unpack_from(payload)
    if magic != MAGIC:
        raise FrameError(f"SKF1: bad magic {magic!r}")
    if layout not in LAYOUTS and layout != CUSTOM:
        raise FrameError(f"SKF1: unknown layout {layout}")
    if frame not in (NATIVE, RUNTIME):
        raise FrameError(f"SKF1: unknown coordinate frame {frame}")
    pos = HEADER.size
    if layout == CUSTOM:
        if pos + n > len(payload) - 2:
            raise FrameError(f"SKF1: {n} custom joint ids declared, {max(len(payload) - 2 - pos, 0)} bytes left")
        ids = np.frombuffer(payload, np.uint8, n, pos).astype(np.int64)
        pos += n
        if np.any(ids >= LAYOUTS[KINECT_V2].joints):
            raise FrameError("SKF1: custom joint id outside Kinect v2's 25")
    else:
        if n != LAYOUTS[layout].joints:
            raise FrameError(f"SKF1: layout {layout} has {LAYOUTS[layout].joints} joints, frame says {n}")
        ids = np.arange(n)
    dtype = _ROW_TYPES[(bool(flags & FLAG_INT16_MM), bool(flags & FLAG_CONFIDENCE))]
    if len(payload) - 2 - pos != n * dtype.itemsize:
        raise FrameError(f"SKF1: {len(payload) - 2 - pos} bytes of joints, expected {n * dtype.itemsize}")
    rows = np.frombuffer(payload, dtype, n, pos)
    if flags & FLAG_INT16_MM:
        xyz = rows["p"] * 0.001
    else:
        with np.errstate(invalid="ignore", over="ignore"):  # NaN or huge floats from the wire: refused just below
            xyz = rows["p"] * _float_unit(layout)
        if not np.isfinite(xyz).all():
            raise FrameError("SKF1: position is not finite")
    conf = rows["c"].copy() if flags & FLAG_CONFIDENCE else None
    return SkeletonFrame(layout, frame, body, seq, t_us, ids, xyz.reshape(n, 3), conf)


def encode_text(frame: SkeletonFrame) -> bytes:
    mm = np.round(np.asarray(frame.positions) * 1000.0).astype(np.int64)
    conf = frame.confidence if frame.confidence is not None else np.full(mm.shape[0], 3, np.uint8)
    values = ",".join(f"{x},{y},{z},{int(c)}" for (x, y, z), c in zip(mm, conf))
    body = f"SKF1,{frame.layout},{frame.seq & 0xFFFF},{frame.t_us},{frame.body},{mm.shape[0]},{values}".encode()
    return b"$" + body + b"*%02X\r\n" % nmea_checksum(body)


def decode_text(line: bytes) -> SkeletonFrame:
    """One text line (with or without its line end). Native frame, Kinect ids for 0x80."""
    line = line.strip()
    if not line.startswith(b"$") or len(line) < 4 or line[-3:-2] != b"*":
        raise FrameError("SKF1 text: not a $...*HH sentence")
    body = line[1:-3]
    try:
        check = int(line[-2:], 16)
    except ValueError:
        raise FrameError("SKF1 text: checksum is not hex") from None
    if nmea_checksum(body) != check:
        raise FrameError("SKF1 text: checksum mismatch")
    fields = body.split(b",")
    if fields[0] != b"SKF1" or len(fields) < 6:
        raise FrameError("SKF1 text: bad sentence head")
    try:
        layout, seq, t_us, bodyid, n = (int(f) for f in fields[1:6])
        values = np.array([int(f) for f in fields[6:]], np.float64)
    except (ValueError, OverflowError):
        raise FrameError("SKF1 text: a field is not an integer of a sensible size") from None
    if not (0 <= seq <= 0xFFFF and 0 <= t_us < 1 << 64 and 0 <= bodyid <= 255):  # the binary header's ranges
        raise FrameError("SKF1 text: sequence, time or body out of range")
    if layout not in LAYOUTS:
        raise FrameError(f"SKF1 text: unknown layout {layout}")
    if n != LAYOUTS[layout].joints or values.shape[0] != 4 * n:
        raise FrameError(f"SKF1 text: expected {LAYOUTS[layout].joints} joints of 4 values")
    rows = values.reshape(n, 4)
    if np.any(np.abs(rows[:, :3]) > 32767) or np.any((rows[:, 3] < 0) | (rows[:, 3] > 255)):
        raise FrameError("SKF1 text: value out of range")
    return SkeletonFrame(layout, NATIVE, bodyid, seq, t_us, np.arange(n), rows[:, :3] / 1000.0,
                         rows[:, 3].astype(np.uint8))


# Per layout: the rows wanted (left hip, right hip, left foot, right foot, then the root's)
# and the native axis signs, so a frame's conversion is a few array operations.
_WANTED = {code: np.array((lay.left_hip, lay.right_hip, lay.left_foot, lay.right_foot) + lay.root)
           for code, lay in LAYOUTS.items()}
_AXES = {code: np.array(lay.axes) for code, lay in LAYOUTS.items()}


def to_user_joints(frame: SkeletonFrame, min_confidence: int = 0) -> np.ndarray:
    """(5, 3) root, left hip, right hip, left foot, right foot in metres, the runtime's axes
    (Y up, right-handed). The floor is not known from one frame: heights are the source's
    until the feed levels them. Raises FrameError if a needed joint is missing or untrusted."""
    code = KINECT_V2 if frame.layout == CUSTOM else frame.layout
    wanted = _WANTED[code]
    rows = wanted
    if frame.layout == CUSTOM:
        row_of = np.full(LAYOUTS[code].joints, -1)
        row_of[frame.ids] = np.arange(frame.ids.shape[0])
        rows = row_of[wanted]
        if rows[:4].min() < 0:
            raise FrameError(f"SKF1: joint {int(wanted[np.argmin(rows[:4])])} of {LAYOUTS[code].name} is missing")
        if rows[4:].min() < 0:
            rows = rows[:4]  # no spine base in the subset: the root is the hips' midpoint
    if frame.confidence is not None and min_confidence > 0:
        conf = frame.confidence[rows]
        if conf.min() < min_confidence:
            raise FrameError(f"SKF1: joint {int(wanted[np.argmin(conf)])} of {LAYOUTS[code].name} is not tracked")
    out = np.empty((5, 3))
    out[1:] = frame.positions[rows[:4]]
    roots = rows.shape[0] - 4
    if roots == 1:
        out[0] = frame.positions[rows[4]]
    else:
        out[0] = frame.positions[rows[4:]].sum(axis=0) / roots if roots else (out[1] + out[2]) / 2
    if frame.frame == NATIVE:
        out *= _AXES[code]
    return out


def _float_unit(layout: int) -> float:
    return LAYOUTS[layout].metres_per_unit if layout in LAYOUTS else 1.0
