"""data/net.toml: network sessions (engine/net/session.py)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from engine.net.session import SessionConfig
from game.config.table import DATA_DIR, read_toml

NET_FILE = DATA_DIR / "net.toml"


@dataclass(frozen=True)
class NetConfig:
    port: int                 # the host's when --net host names none
    session: SessionConfig


def load_net(path: str | Path = NET_FILE) -> NetConfig:
    root = read_toml(path)
    t = root.table("session")
    port = t.integer("port", 1, 65535)
    session = SessionConfig(
        input_delay=t.integer("input_delay_ticks", 0, 30),
        max_prediction=t.integer("max_prediction_ticks", 1, 60),
        ring_ticks=t.integer("ring_ticks", 8, 1000),
        hash_every=t.integer("hash_every_ticks", 1, 100_000),
        sync_slack=t.number("sync_slack_ticks", 0, 60, low_open=True),
        keepalive_seconds=t.number("keepalive_seconds", 0, 10, low_open=True),
        disconnect_seconds=t.number("disconnect_seconds", 0, 600, low_open=True),
        handshake_seconds=t.number("handshake_seconds", 0, 600, low_open=True),
        max_packet_ticks=t.integer("max_packet_ticks", 1, 255),
        max_datagrams=t.integer("max_datagrams_per_poll", 1, 100_000),
        rejoin_lead_ticks=t.integer("rejoin_lead_ticks", 0, 10_000),
        chunk_bytes=t.integer("chunk_bytes", 256, 60_000),
        resend_seconds=t.number("resend_seconds", 0, 10, low_open=True),
    )
    if session.ring_ticks < session.max_prediction + session.input_delay + 1:
        raise t.error("ring_ticks", f"expected at least max_prediction_ticks + input_delay_ticks + 1 "
                                    f"({session.max_prediction + session.input_delay + 1}), got {session.ring_ticks}")
    t.done()
    root.done()
    return NetConfig(port=port, session=session)
