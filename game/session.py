"""A running simulation: the world, its bound schedule and the input queue."""

from __future__ import annotations

from engine import World
from game.config import EngineConfig, load_engine
from game.schedule import demo_schedule, input_queue


class Session:
    def __init__(self, seed: int = 0, config: EngineConfig | None = None):
        self.config = config or load_engine()
        self.world = World(seed=seed, dt=1.0 / self.config.clock.tick_hz)
        self.world.resources["demo"] = self.config.demo
        self.inputs = input_queue()
        self.schedule = demo_schedule()
        self._bound = self.schedule.bind(self.world)

    def step(self) -> None:
        """One fixed tick: this tick's inputs, then every phase."""
        self._bound.run_tick(self.inputs.drain(self.world.tick))
        self.inputs.next_tick = self.world.tick  # live input pushed now lands on the next tick

    def restore(self, path) -> None:
        self.world.restore(path)
        self.inputs.next_tick = self.world.tick

    def run(self, ticks: int, trace=None) -> None:
        for _ in range(ticks):
            self.step()
            if trace is not None:
                trace.append(self.world.state_hash())
