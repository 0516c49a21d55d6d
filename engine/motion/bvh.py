"""BVH motion files: a strict reader and an exact writer.

The reader accepts any valid BVH: any channel order per joint, any subset of the six
channels, end sites, CRLF line ends, tabs and exponents. A bad file raises BvhError
naming the file, the line and what is wrong. Values are kept exactly as written
(file units, degrees); `write_bvh` prints floats with repr, so read, write, read gives
bit-identical data.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from engine.ecs.atomic import atomic_path
from engine.ecs.errors import EngineError

CHANNEL_NAMES = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")
_CHANNEL_LOOKUP = {name.lower(): name for name in CHANNEL_NAMES}
END_SUFFIX = "_End"  # an end site is named after its parent joint: "RightToeBase_End"


class BvhError(EngineError):
    """A BVH file that cannot be read; the message names file, line and problem."""


@dataclass
class Skeleton:
    names: list[str]                 # joints and end sites, parents before children
    parents: np.ndarray              # int32, -1 for the root
    offsets: np.ndarray              # (J, 3) float64, file units
    channels: list[tuple[str, ...]]  # per joint; () for end sites
    is_end: np.ndarray               # bool per joint

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no joint {name!r}; joints are {', '.join(self.names)}") from None

    @property
    def channel_count(self) -> int:
        return sum(len(c) for c in self.channels)

    def channel_slices(self) -> list[slice]:
        """Where each joint's channels sit in a frame's values."""
        out, start = [], 0
        for ch in self.channels:
            out.append(slice(start, start + len(ch)))
            start += len(ch)
        return out


@dataclass
class Motion:
    skeleton: Skeleton
    frame_time: float
    values: np.ndarray  # (frames, channels) float64, as in the file
    source: str = "<memory>"

    @property
    def frames(self) -> int:
        return self.values.shape[0]

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time


class _Tokens:
    """Whitespace tokens of the hierarchy part, each with its line number."""

    def __init__(self, path: str, lines: list[str]):
        self.path = path
        self.items: list[tuple[str, int]] = []
        self.motion_line = None
        for number, line in enumerate(lines, 1):
            words = line.split()
            if words and words[0].upper() == "MOTION":
                self.motion_line = number
                break
            self.items.extend((w, number) for w in words)
        self.pos = 0

    def error(self, line: int | None, what: str) -> BvhError:
        return BvhError(f"{self.path}:{line if line is not None else 'end'}: {what}")

    def next(self, expecting: str) -> tuple[str, int]:
        if self.pos >= len(self.items):
            last = self.items[-1][1] if self.items else None
            raise self.error(self.motion_line or last, f"file ends where {expecting} was expected")
        item = self.items[self.pos]
        self.pos += 1
        return item

    def expect(self, word: str) -> int:
        token, line = self.next(f"'{word}'")
        if token != word:
            raise self.error(line, f"expected '{word}', found '{token}'")
        return line

    def number(self, what: str) -> float:
        token, line = self.next(what)
        return _finite(token, lambda msg: self.error(line, f"{what}: {msg}"))

    def peek(self) -> str | None:
        return self.items[self.pos][0] if self.pos < len(self.items) else None


def _finite(token: str, fail) -> float:
    try:
        value = float(token)
    except ValueError:
        raise fail(f"{token!r} is not a number") from None
    if not math.isfinite(value):
        raise fail(f"{token!r} is not finite")
    return value


def read_bvh(path: str | os.PathLike) -> Motion:
    where = os.fspath(path)
    try:
        with open(where, encoding="utf-8", errors="strict", newline=None) as f:
            text = f.read()
    except FileNotFoundError:
        raise BvhError(f"{where}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise BvhError(f"{where}: cannot read as text ({exc})") from None
    return parse_bvh(text, where)


def parse_bvh(text: str, where: str = "<string>") -> Motion:
    lines = text.splitlines()
    tokens = _Tokens(where, lines)
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[tuple[str, ...]] = []
    ends: list[bool] = []

    tokens.expect("HIERARCHY")
    tokens.expect("ROOT")
    stack = [_joint(tokens, names, parents, offsets, channels, ends, -1)]
    while stack:
        token, line = tokens.next("'}' or a JOINT or End Site")
        parent = stack[-1]
        if token == "}":
            stack.pop()
        elif token == "JOINT":
            stack.append(_joint(tokens, names, parents, offsets, channels, ends, parent))
        elif token == "End":
            tokens.expect("Site")
            tokens.expect("{")
            tokens.expect("OFFSET")
            offset = [tokens.number("End Site OFFSET") for _ in range(3)]
            tokens.expect("}")
            names.append(names[parent] + END_SUFFIX)
            parents.append(parent)
            offsets.append(offset)
            channels.append(())
            ends.append(True)
        else:
            raise tokens.error(line, f"expected '}}', JOINT or End Site, found '{token}'")
    if tokens.peek() is not None:
        token, line = tokens.items[tokens.pos]
        raise tokens.error(line, f"unbalanced braces: '{token}' after the root joint closed")
    if tokens.motion_line is None:
        raise tokens.error(None, "no MOTION section")
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise tokens.error(None, f"joint name {dup!r} appears twice")

    skeleton = Skeleton(names, np.array(parents, np.int32), np.array(offsets, np.float64).reshape(-1, 3),
                        channels, np.array(ends, np.bool_))
    frames, frame_time, values = _motion(lines, tokens.motion_line, skeleton.channel_count, where)
    return Motion(skeleton, frame_time, values, where)


def _joint(tokens: _Tokens, names, parents, offsets, channels, ends, parent: int) -> int:
    name, line = tokens.next("a joint name")
    if name in ("{", "}"):
        raise tokens.error(line, "a joint has no name")
    tokens.expect("{")
    tokens.expect("OFFSET")
    offset = [tokens.number(f"OFFSET of {name}") for _ in range(3)]
    tokens.expect("CHANNELS")
    count_token, count_line = tokens.next("a channel count")
    if not count_token.isdigit() or int(count_token) > 6:
        raise tokens.error(count_line, f"channel count of {name} must be 0 to 6, found '{count_token}'")
    listed = []
    for _ in range(int(count_token)):
        ch, ch_line = tokens.next(f"a channel name of {name}")
        canonical = _CHANNEL_LOOKUP.get(ch.lower())
        if canonical is None:
            raise tokens.error(ch_line, f"unknown channel '{ch}' of {name}")
        if canonical in listed:
            raise tokens.error(ch_line, f"channel '{ch}' of {name} is listed twice")
        listed.append(canonical)
    names.append(name)
    parents.append(parent)
    offsets.append(offset)
    channels.append(tuple(listed))
    ends.append(False)
    return len(names) - 1


def _motion(lines: list[str], motion_line: int, channel_count: int, where: str):
    def fail(line: int | None, what: str) -> BvhError:
        return BvhError(f"{where}:{line if line is not None else 'end'}: {what}")

    body = [(n, lines[n - 1]) for n in range(motion_line + 1, len(lines) + 1) if lines[n - 1].strip()]
    if len(body) < 2:
        raise fail(None, "MOTION needs 'Frames:' and 'Frame Time:' lines")
    (n1, l1), (n2, l2) = body[0], body[1]
    w1, w2 = l1.split(), l2.split()
    if len(w1) != 2 or w1[0] != "Frames:" or not w1[1].isdigit():
        raise fail(n1, f"expected 'Frames: <count>', found {l1.strip()!r}")
    if len(w2) != 3 or w2[:2] != ["Frame", "Time:"]:
        raise fail(n2, f"expected 'Frame Time: <seconds>', found {l2.strip()!r}")
    frame_time = _finite(w2[2], lambda msg: fail(n2, f"Frame Time: {msg}"))
    if frame_time <= 0:
        raise fail(n2, f"Frame Time must be positive, found {w2[2]}")
    frames = int(w1[1])
    rows = body[2:]
    if len(rows) < frames:
        raise fail(None, f"truncated motion: 'Frames: {frames}' but {len(rows)} frame lines")
    if len(rows) > frames:
        raise fail(rows[frames][0], f"more frame lines than 'Frames: {frames}'")
    values = np.empty((frames, channel_count), np.float64)
    for i, (number, line) in enumerate(rows):
        words = line.split()
        if len(words) != channel_count:
            raise fail(number, f"frame {i} has {len(words)} values, the hierarchy has {channel_count} channels")
        try:
            values[i] = [float(w) for w in words]
        except ValueError:
            bad = next(w for w in words if not _is_float(w))
            raise fail(number, f"frame {i}: {bad!r} is not a number") from None
        if not np.all(np.isfinite(values[i])):
            raise fail(number, f"frame {i} has a value that is not finite")
    return frames, frame_time, values


def _is_float(word: str) -> bool:
    try:
        float(word)
        return True
    except ValueError:
        return False


def write_bvh(motion: Motion, path: str | os.PathLike) -> None:
    """Write atomically: a temporary file renamed into place."""
    sk = motion.skeleton
    out = ["HIERARCHY"]
    children = {i: [c for c in range(len(sk.names)) if sk.parents[c] == i] for i in range(len(sk.names))}

    def emit(j: int, depth: int):
        pad = "\t" * depth
        off = " ".join(repr(float(v)) for v in sk.offsets[j])
        if sk.is_end[j]:
            out.extend([f"{pad}End Site", f"{pad}{{", f"{pad}\tOFFSET {off}", f"{pad}}}"])
            return
        out.append(f"{pad}{'ROOT' if sk.parents[j] < 0 else 'JOINT'} {sk.names[j]}")
        out.append(f"{pad}{{")
        out.append(f"{pad}\tOFFSET {off}")
        out.append(f"{pad}\tCHANNELS {len(sk.channels[j])}" + "".join(" " + c for c in sk.channels[j]))
        for c in children[j]:
            emit(c, depth + 1)
        out.append(f"{pad}}}")

    emit(0, 0)
    out.append("MOTION")
    out.append(f"Frames: {motion.frames}")
    out.append(f"Frame Time: {motion.frame_time!r}")
    out.extend(" ".join(map(repr, row)) for row in motion.values.tolist())
    with atomic_path(path) as tmp, open(tmp, "w", newline="\n") as f:
        f.write("\n".join(out) + "\n")
