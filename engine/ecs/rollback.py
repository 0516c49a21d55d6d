"""The test that rollback is deterministic (GGRS's SyncTestSession): every tick, the world goes
back `depth` ticks (World.load_state) and simulates them again from the same inputs; each
tick simulated again must give the state hash it gave the first time. A system that reads
anything outside the world (a clock, a global, dict or thread order) fails it, naming the
first tick that came out differently.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from engine.ecs.errors import EngineError
from engine.ecs.world import World, WorldState


class DesyncError(EngineError):
    """A tick simulated again from the same state and inputs gave another state."""


@dataclass(frozen=True)
class _Saved:
    tick: int            # the state before this tick ran ...
    state: WorldState
    inputs: Any          # ... and the inputs it ran with


class SyncTest:
    """Runs ticks through `run_tick(inputs)` (a bound schedule's), checking each as the
    module says. `rollbacks` counts the re-simulations, `resimulated` the ticks they ran."""

    def __init__(self, world: World, run_tick: Callable[..., None], depth: int):
        if depth < 1:
            raise ValueError("a sync test rolls back at least one tick")
        self.world, self.run_tick, self.depth = world, run_tick, depth
        self._saved: deque[_Saved] = deque(maxlen=depth)
        self._hashes: dict[int, str] = {}     # the tick's state hash the first time: after tick - 1 ran
        self.rollbacks = self.resimulated = 0

    def advance(self, inputs: Any = None, timings: dict[str, float] | None = None) -> None:
        """Run one tick with `inputs` (`timings` as run_tick takes them), then roll back and
        simulate the last `depth` ticks again."""
        w = self.world
        self._saved.append(_Saved(tick=w.tick, state=w.save_state(), inputs=inputs))
        self.run_tick(inputs, timings)
        self._hashes[w.tick] = w.state_hash()
        self._hashes.pop(w.tick - self.depth - 1, None)
        if len(self._saved) < self.depth:
            return
        w.load_state(self._saved[0].state)
        self.rollbacks += 1
        for saved in self._saved:
            self.run_tick(saved.inputs)
            self.resimulated += 1
            again, first = w.state_hash(), self._hashes[w.tick]
            if again != first:
                raise DesyncError(f"tick {w.tick}: simulated again after a rollback of {self.depth} ticks it gives "
                                  f"state {again}, the first time {first}: a system depends on something outside "
                                  "the world")
