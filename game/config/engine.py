"""data/engine.toml: the clock."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from game.config.table import DATA_DIR, read_toml

ENGINE_FILE = DATA_DIR / "engine.toml"


@dataclass(frozen=True)
class ClockConfig:
    tick_hz: float
    max_frame_seconds: float
    max_steps_per_frame: int


@dataclass(frozen=True)
class EngineConfig:
    clock: ClockConfig


def load_engine(path: str | Path = ENGINE_FILE) -> EngineConfig:
    root = read_toml(path)
    t = root.table("clock")
    clock = ClockConfig(
        tick_hz=t.number("tick_hz", 1, 10_000),
        max_frame_seconds=t.number("max_frame_seconds", 0, 10, low_open=True),
        max_steps_per_frame=t.integer("max_steps_per_frame", 1, 1000),
    )
    t.done()
    root.done()
    return EngineConfig(clock)
