"""Every data file is read and validated here, and nowhere else.

A bad file raises one DataError naming the file, the key and what was expected. Each
loader checks every key it knows and refuses keys it does not, so a typo in a data file
is an error rather than a silently ignored setting.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from game.errors import DataError

DATA_DIR = Path(__file__).resolve().parent.parent / "data"


class Table:
    """A TOML table being validated: typed getters that name file and key on failure."""

    def __init__(self, values: dict, path: Path, prefix: str = ""):
        self.values = values
        self.path = path
        self.prefix = prefix
        self._seen: set[str] = set()

    def _where(self, key: str) -> str:
        return f"{self.path}: {self.prefix}{key}"

    def _get(self, key: str):
        self._seen.add(key)
        if key not in self.values:
            raise DataError(f"{self._where(key)}: missing")
        return self.values[key]

    def number(self, key: str, low: float = -math.inf, high: float = math.inf, *, integer=False,
               low_open=False) -> float:
        value = self._get(key)
        kind = "an integer" if integer else "a number"
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
            raise DataError(f"{self._where(key)}: expected {kind}, got {value!r}")
        if not math.isfinite(value) or value < low or value > high or (low_open and value == low):
            lo = "(" if low_open else "["
            raise DataError(f"{self._where(key)}: expected {kind} in {lo}{low}, {high}], got {value!r}")
        return int(value) if integer else float(value)

    def table(self, key: str) -> "Table":
        value = self._get(key)
        if not isinstance(value, dict):
            raise DataError(f"{self._where(key)}: expected a table, got {value!r}")
        return Table(value, self.path, f"{self.prefix}{key}.")

    def done(self) -> None:
        unknown = sorted(set(self.values) - self._seen)
        if unknown:
            raise DataError(f"{self._where(unknown[0])}: unknown key (known: {', '.join(sorted(self._seen))})")


def read_toml(path: str | Path) -> Table:
    path = Path(path)
    try:
        with open(path, "rb") as f:
            return Table(tomllib.load(f), path)
    except FileNotFoundError:
        raise DataError(f"{path}: no such file") from None
    except OSError as exc:
        raise DataError(f"{path}: cannot read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise DataError(f"{path}: not valid TOML ({exc})") from None


@dataclass(frozen=True)
class ClockConfig:
    tick_hz: float
    max_frame_seconds: float
    max_steps_per_frame: int


@dataclass(frozen=True)
class DemoConfig:
    spawn_every_ticks: int
    lifetime_ticks: int
    launch_speed: float
    gravity: float
    restitution: float


@dataclass(frozen=True)
class EngineConfig:
    clock: ClockConfig
    demo: DemoConfig


def load_engine(path: str | Path = DATA_DIR / "engine.toml") -> EngineConfig:
    root = read_toml(path)
    t = root.table("clock")
    clock = ClockConfig(
        tick_hz=t.number("tick_hz", 1, 10_000),
        max_frame_seconds=t.number("max_frame_seconds", 0, 10, low_open=True),
        max_steps_per_frame=t.number("max_steps_per_frame", 1, 1000, integer=True),
    )
    t.done()
    t = root.table("demo")
    demo = DemoConfig(
        spawn_every_ticks=t.number("spawn_every_ticks", 1, 1_000_000, integer=True),
        lifetime_ticks=t.number("lifetime_ticks", 1, 1_000_000_000, integer=True),
        launch_speed=t.number("launch_speed", 0, 100),
        gravity=t.number("gravity", 0, 100),
        restitution=t.number("restitution", 0, 1),
    )
    t.done()
    root.done()
    return EngineConfig(clock, demo)
