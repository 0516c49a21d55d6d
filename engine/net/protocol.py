"""The session's datagrams: a fixed header, then one message.

Header (little-endian, 24 bytes): b"FVN", protocol version (u8), message kind (u8), the
sender's seat (i8: -1 for a spectator or before it has one), the session id (u32: the host's,
0 before the welcome), a sequence number (u32, per link), the sender's current tick (i32),
its clock in ms (u32) and the clock it last heard from the receiver, with how long it
held it (u32, u16): the receiver's round trip.

Messages:
- HELLO, WELCOME, REFUSE, READY, START: one JSON object (the handshake, rare and small).
- INPUTS: acknowledgements (seat, every tick up to this one received) and blocks of one
  seat's input ticks (seat, first tick, then per tick its records: channel number, then
  the channel's packed record). Every INPUTS repeats what the receiver has not acknowledged.
- HASH: a confirmed tick and the state hash there (16 bytes); DESYNC: a tick whose hashes
  differ; STATE / STATE_ACK: a snapshot in chunks, and the chunks received; BYE.

Anything else, or anything that does not parse exactly, is a PacketError naming why: a
peer drops the datagram and counts it, and nothing a datagram holds stops a session.
"""

from __future__ import annotations

import enum
import json
import struct
from dataclasses import dataclass
from typing import Any

MAGIC = b"FVN"
VERSION = 1
MAX_DATAGRAM = 65_507                 # the most a UDP datagram carries over IPv4
_HEADER = struct.Struct("<3sBBbIIiIIH")
HEADER_BYTES = _HEADER.size
MAX_JSON_BYTES = 16_384


class Kind(enum.IntEnum):
    HELLO = 1
    WELCOME = 2
    REFUSE = 3
    START = 4
    INPUTS = 5
    HASH = 6
    DESYNC = 7
    STATE = 8
    STATE_ACK = 9
    BYE = 10
    READY = 11


class PacketError(ValueError):
    """A datagram that is not one of ours, or not whole: `reason` names it for the counts."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class VersionError(PacketError):
    """A datagram of another protocol version: a HELLO is answered with a REFUSE saying so, a
    REFUSE is still read (its layout never changes), anything else is dropped."""

    def __init__(self, kind: int, version: int):
        super().__init__("wrong version")
        self.kind, self.version = kind, version


@dataclass(frozen=True)
class Header:
    kind: Kind
    seat: int
    session: int
    sequence: int
    tick: int
    sent_ms: int        # the sender's clock when it sent this
    echo_ms: int        # the last sent_ms the sender heard from the receiver ...
    held_ms: int        # ... and how long ago it heard it


@dataclass(frozen=True)
class InputBlock:
    """Consecutive input ticks of one seat: ticks[k] are tick first + k's (channel, record bytes)."""
    seat: int
    first: int
    ticks: tuple[tuple[tuple[int, bytes], ...], ...]


@dataclass(frozen=True)
class Inputs:
    acks: tuple[tuple[int, int], ...]     # (seat, every tick up to this received)
    blocks: tuple[InputBlock, ...]


@dataclass(frozen=True)
class StateChunk:
    tick: int            # the state is the one before this tick runs
    index: int
    count: int
    data: bytes


class _Reader:
    def __init__(self, data: bytes, at: int):
        self.data, self.at = data, at

    def take(self, fmt: struct.Struct) -> tuple[Any, ...]:
        if self.at + fmt.size > len(self.data):
            raise PacketError("truncated")
        out = fmt.unpack_from(self.data, self.at)
        self.at += fmt.size
        return out

    def raw(self, n: int) -> bytes:
        if n < 0 or self.at + n > len(self.data):
            raise PacketError("truncated")
        out = self.data[self.at:self.at + n]
        self.at += n
        return out

    def done(self) -> None:
        if self.at != len(self.data):
            raise PacketError("trailing bytes")


_U8 = struct.Struct("<B")
_ACK = struct.Struct("<bi")
_BLOCK = struct.Struct("<biH")
_HASH = struct.Struct("<i16s")
_TICK = struct.Struct("<i")
_CHUNK = struct.Struct("<iHH")


def header_bytes(h: Header) -> bytes:
    return _HEADER.pack(MAGIC, VERSION, int(h.kind), h.seat, h.session & 0xFFFFFFFF, h.sequence & 0xFFFFFFFF,
                        h.tick, h.sent_ms & 0xFFFFFFFF, h.echo_ms & 0xFFFFFFFF, min(h.held_ms, 0xFFFF))


def decode_header(data: bytes) -> tuple[Header, _Reader]:
    if len(data) < HEADER_BYTES:
        raise PacketError("truncated" if data.startswith(MAGIC[:len(data)]) else "not ours")
    magic, version, kind, seat, session, sequence, tick, sent, echo, held = _HEADER.unpack_from(data)
    if magic != MAGIC:
        raise PacketError("not ours")
    if version != VERSION:
        raise VersionError(kind, version)
    try:
        kind = Kind(kind)
    except ValueError:
        raise PacketError("unknown message") from None
    return Header(kind, seat, session, sequence, tick, sent, echo, held), _Reader(data, HEADER_BYTES)


def json_after_header(data: bytes) -> dict[str, Any]:
    """The JSON body of a REFUSE of any version (its header is always HEADER_BYTES long)."""
    return decode_json(_Reader(data, HEADER_BYTES))


def encode_json(h: Header, body: dict[str, Any]) -> bytes:
    return header_bytes(h) + json.dumps(body, sort_keys=True).encode()


def decode_json(reader: _Reader) -> dict[str, Any]:
    raw = reader.raw(len(reader.data) - reader.at)
    if len(raw) > MAX_JSON_BYTES:
        raise PacketError("oversized")
    try:
        body = json.loads(raw)
    except (ValueError, RecursionError):
        raise PacketError("bad json") from None
    if not isinstance(body, dict):
        raise PacketError("bad json")
    return body


def encode_inputs(h: Header, inputs: Inputs) -> bytes:
    out = [header_bytes(h), _U8.pack(len(inputs.acks))]
    out += [_ACK.pack(seat, tick) for seat, tick in inputs.acks]
    out.append(_U8.pack(len(inputs.blocks)))
    for block in inputs.blocks:
        out.append(_BLOCK.pack(block.seat, block.first, len(block.ticks)))
        for records in block.ticks:
            out.append(_U8.pack(len(records)))
            for channel, payload in records:
                out.append(_U8.pack(channel) + payload)
    return b"".join(out)


def decode_inputs(reader: _Reader, record_sizes: tuple[int, ...], seats: int) -> Inputs:
    """The INPUTS body; `record_sizes` is each channel's packed record size, `seats` how many
    seats the session has (a seat outside them is a PacketError)."""
    acks = []
    for _ in range(reader.take(_U8)[0]):
        seat, tick = reader.take(_ACK)
        if not 0 <= seat < seats:
            raise PacketError("unknown seat")
        acks.append((seat, tick))
    blocks = []
    for _ in range(reader.take(_U8)[0]):
        seat, first, count = reader.take(_BLOCK)
        if not 0 <= seat < seats or first < 0:
            raise PacketError("unknown seat" if first >= 0 else "bad tick")
        ticks = []
        for _ in range(count):
            records = []
            for _ in range(reader.take(_U8)[0]):
                channel = reader.take(_U8)[0]
                if channel >= len(record_sizes):
                    raise PacketError("unknown channel")
                records.append((channel, reader.raw(record_sizes[channel])))
            ticks.append(tuple(records))
        blocks.append(InputBlock(seat, first, tuple(ticks)))
    reader.done()
    return Inputs(tuple(acks), tuple(blocks))


def encode_hash(h: Header, tick: int, digest: bytes) -> bytes:
    return header_bytes(h) + _HASH.pack(tick, digest)


def decode_hash(reader: _Reader) -> tuple[int, bytes]:
    tick, digest = reader.take(_HASH)
    reader.done()
    return tick, digest


def encode_tick(h: Header, tick: int) -> bytes:
    return header_bytes(h) + _TICK.pack(tick)


def decode_tick(reader: _Reader) -> int:
    (tick,) = reader.take(_TICK)
    reader.done()
    return int(tick)


def encode_chunk(h: Header, chunk: StateChunk) -> bytes:
    return header_bytes(h) + _CHUNK.pack(chunk.tick, chunk.index, chunk.count) + chunk.data


def decode_chunk(reader: _Reader) -> StateChunk:
    tick, index, count = reader.take(_CHUNK)
    if not 0 <= index < count:
        raise PacketError("bad chunk")
    return StateChunk(tick, index, count, reader.raw(len(reader.data) - reader.at))


def encode_chunk_ack(h: Header, tick: int, received: list[int]) -> bytes:
    return header_bytes(h) + _TICK.pack(tick) + struct.pack(f"<H{len(received)}H", len(received), *received)


def decode_chunk_ack(reader: _Reader) -> tuple[int, list[int]]:
    (tick,) = reader.take(_TICK)
    (n,) = reader.take(struct.Struct("<H"))
    received = list(reader.take(struct.Struct(f"<{n}H")))
    reader.done()
    return tick, received
