"""The session's datagrams: what encodes decodes back; anything else is one named reason."""

import pytest

from engine.net import protocol as wire
from engine.net.protocol import Header, InputBlock, Inputs, Kind, PacketError, StateChunk, VersionError
from game.errors import UsageError
from game.net import net_lines, parse_net

SIZES = (4, 2)   # two channels' record sizes
HEADER = Header(Kind.INPUTS, 1, 77, 9, 120, 1000, 990, 3)


def test_inputs_round_trip_with_acknowledgements_and_records():
    body = Inputs(acks=((0, 118), (1, 5)),
                  blocks=(InputBlock(1, 119, ((), ((0, b"abcd"), (1, b"xy")))), InputBlock(0, 7, (((1, b"zz"),),))))
    h, reader = wire.decode_header(wire.encode_inputs(HEADER, body))
    assert h == HEADER
    assert wire.decode_inputs(reader, SIZES, seats=2) == body


@pytest.mark.parametrize("mangle, reason", [
    (lambda d: d[:10], "truncated"),
    (lambda d: b"XYZ" + d[3:], "not ours"),
    (lambda d: d[:4] + bytes([99]) + d[5:], "unknown message"),
    (lambda d: d[:-1], "truncated"),
    (lambda d: d + b"\0", "trailing bytes"),
    (lambda d: d[:wire.HEADER_BYTES] + bytes([1, 5]) + d[wire.HEADER_BYTES + 2:], "unknown seat"),
])
def test_a_mangled_datagram_is_one_named_reason(mangle, reason):
    data = wire.encode_inputs(HEADER, Inputs(((0, 3),), (InputBlock(0, 1, (((0, b"abcd"),),)),)))
    with pytest.raises(PacketError) as err:
        _, reader = wire.decode_header(mangle(data))
        wire.decode_inputs(reader, SIZES, seats=2)
    assert err.value.reason == reason


def test_an_unknown_channel_and_another_version_are_refused():
    data = wire.encode_inputs(HEADER, Inputs((), (InputBlock(0, 1, (((5, b"abcd"),),)),)))
    _, reader = wire.decode_header(data)
    with pytest.raises(PacketError, match="unknown channel"):
        wire.decode_inputs(reader, SIZES, seats=2)
    hello = wire.encode_json(Header(Kind.HELLO, -1, 0, 1, 0, 0, 0, 0), {"version": 2})
    with pytest.raises(VersionError) as err:
        wire.decode_header(hello[:3] + bytes([2]) + hello[4:])
    assert (err.value.kind, err.value.version, err.value.reason) == (Kind.HELLO, 2, "wrong version")
    refusal = wire.encode_json(Header(Kind.REFUSE, 0, 0, 1, 0, 0, 0, 0), {"reason": "sport differs"})
    assert wire.json_after_header(refusal[:3] + bytes([7]) + refusal[4:]) == {"reason": "sport differs"}


def test_hashes_state_chunks_and_json_round_trip():
    h, reader = wire.decode_header(wire.encode_hash(HEADER, 240, bytes(range(16))))
    assert wire.decode_hash(reader) == (240, bytes(range(16)))
    chunk = StateChunk(tick=70, index=2, count=3, data=b"state")
    _, reader = wire.decode_header(wire.encode_chunk(HEADER, chunk))
    assert wire.decode_chunk(reader) == chunk
    _, reader = wire.decode_header(wire.encode_chunk_ack(HEADER, 70, [0, 2]))
    assert wire.decode_chunk_ack(reader) == (70, [0, 2])
    _, reader = wire.decode_header(wire.header_bytes(HEADER) + b"[1, 2]")
    with pytest.raises(PacketError, match="bad json"):
        wire.decode_json(reader)


def test_net_specs_and_the_hud_line():
    assert parse_net("host", 39700).port == 39700 and parse_net("host:4000", 1).port == 4000
    joined = parse_net("join:example.org:4000", 1)
    assert (joined.role.value, joined.host, joined.port) == ("join", "example.org", 4000)
    for bad in ("join:4000", "watch:host:0", "host:x", "peer:a:1"):
        with pytest.raises(UsageError, match="expected host"):
            parse_net(bad, 1)
    report = {"role": "host", "rollbacks_per_second": 2.5, "waits": 7, "peers": [
        {"name": "Marta", "here": True, "connected": True, "rtt_ms": None},
        {"name": "Bia", "here": False, "connected": True, "rtt_ms": 104.2},
        {"name": "Rafa", "here": False, "connected": False, "rtt_ms": None}]}
    assert net_lines(report) == ["Net host: Marta (you), Bia (104 ms), Rafa (gone: tactics)   "
                                 "rollbacks 2.5/s, waited 7 ticks"]
