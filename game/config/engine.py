"""data/engine.toml: the clock, the cores, the planning budget, the broadcast camera and how `generate` makes
scenes."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from components.rally import PlanBudget
from engine.ecs.row_phase import Cores
from game.config.table import DATA_DIR, read_toml

ENGINE_FILE = DATA_DIR / "engine.toml"


@dataclass(frozen=True)
class ClockConfig:
    tick_hz: float
    max_frame_seconds: float
    max_steps_per_frame: int


@dataclass(frozen=True)
class CameraConfig:
    """The broadcast camera (engine.render.renderer.FramingCamera)."""
    yaw: float
    pitch: float
    fov: float
    margin: float
    min_distance: float
    max_distance: float
    follow_seconds: float


@dataclass(frozen=True)
class GenerateConfig:
    """`footvolley generate` (game/generate.py)."""
    thumbnail_shrink: int       # a scene's thumbnail is the window's frame this many times smaller
    ray_retries: int            # how often Ray runs a scene again whose worker or node was lost
    ray_connect_seconds: float  # how long --ray ADDRESS waits for a Ray to answer


@dataclass(frozen=True)
class EngineConfig:
    clock: ClockConfig
    cores: Cores
    plan: PlanBudget
    camera: CameraConfig
    generate: GenerateConfig


def load_engine(path: str | Path = ENGINE_FILE) -> EngineConfig:
    root = read_toml(path)
    t = root.table("clock")
    clock = ClockConfig(
        tick_hz=t.number("tick_hz", 1, 10_000),
        max_frame_seconds=t.number("max_frame_seconds", 0, 10, low_open=True),
        max_steps_per_frame=t.integer("max_steps_per_frame", 1, 1000),
    )
    t.done()
    t = root.table("cores")
    cores = Cores(parallel_rows=t.integer("parallel_rows", 1, 10_000_000),
                  beside_rows=t.integer("beside_rows", 1, 10_000_000),
                  chunk_of_left=t.integer("chunk_of_left", 1, 1000),
                  least_chunk_rows=t.integer("least_chunk_rows", 1, 10_000_000),
                  handoff_seconds=t.number("handoff_seconds", 0, 0.1, low_open=True))
    t.done()
    t = root.table("plan")
    plan = PlanBudget(kicks_per_tick=t.integer("kicks_per_tick", 1, 1_000_000))
    t.done()
    t = root.table("camera")
    camera = CameraConfig(yaw=t.number("yaw", -360, 360), pitch=t.number("pitch", 1, 89), fov=t.number("fov", 10, 120),
                          margin=t.number("margin", 0, 20), min_distance=t.number("min_distance", 0.5, 100),
                          max_distance=t.number("max_distance", 0.5, 100),
                          follow_seconds=t.number("follow_seconds", 0, 10, low_open=True))
    if camera.min_distance > camera.max_distance:
        raise t.error("max_distance", f"expected at least min_distance ({camera.min_distance:g}), got {camera.max_distance:g}")
    t.done()
    t = root.table("generate")
    generate = GenerateConfig(thumbnail_shrink=t.integer("thumbnail_shrink", 1, 16), ray_retries=t.integer("ray_retries", 0, 100),
                              ray_connect_seconds=t.number("ray_connect_seconds", 0, 600, low_open=True))
    t.done()
    root.done()
    return EngineConfig(clock=clock, cores=cores, plan=plan, camera=camera, generate=generate)
