"""data/qa.toml: how `footvolley qa` measures a scene, and its aims."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from game.config.table import DATA_DIR, read_toml

QA_FILE = DATA_DIR / "qa.toml"


@dataclass(frozen=True)
class QaConfig:
    stance_height: float        # m
    stance_seconds: float
    floor: float                # m
    pop_factor: float
    clearance_margin: float     # m
    contact_seconds: float
    drift_median_aim: float     # m
    drift_p95_aim: float        # m
    contact_error_aim: float    # m


def load_qa(path: str | Path = QA_FILE) -> QaConfig:
    root = read_toml(path)
    m, a = root.table("measures"), root.table("aims")
    config = QaConfig(
        stance_height=m.number("stance_height", 0, 1, low_open=True),
        stance_seconds=m.number("stance_seconds", 0, 10, low_open=True),
        floor=m.number("floor", -1, 0),
        pop_factor=m.number("pop_factor", 1, 100),
        clearance_margin=m.number("clearance_margin", 0, 1),
        contact_seconds=m.number("contact_seconds", 0, 10),
        drift_median_aim=a.number("stance_drift_median", 0, 10),
        drift_p95_aim=a.number("stance_drift_p95", 0, 10),
        contact_error_aim=a.number("contact_error", 0, 10),
    )
    m.done()
    a.done()
    root.done()
    return config
