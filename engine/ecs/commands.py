"""The command buffer: structural changes requested during a phase, applied after it.

Systems never change the set of entities or components while a phase runs, so the
arrays they were handed stay valid. `spawn` reserves the new id at once (a pending
pass can name a receiver spawned in the same phase); the components arrive at the
next sync point, in the order the commands were recorded.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from engine.ecs.entity import describe
from engine.ecs.errors import StaleEntityError
from engine.ecs.schema import Component

if TYPE_CHECKING:
    from engine.ecs.world import World

_SPAWN, _DESPAWN, _INSERT, _REMOVE = range(4)


class CommandBuffer:
    def __init__(self, world: World):
        self._world = world
        self._ops: list[tuple[int, Any, Any]] = []

    def __len__(self) -> int:
        return len(self._ops)

    def spawn(self, components: dict[type[Component], dict[str, Any]] | None = None) -> int:
        """Reserve an entity id now; its components are added at the sync point."""
        entity = self._world.entities.allocate()
        self._ops.append((_SPAWN, entity, components or {}))
        return entity

    def spawn_batch(self, n: int, components: dict[type[Component], dict[str, np.ndarray]]) -> np.ndarray:
        """Reserve n ids; each component's field arrays have n rows (or broadcast)."""
        ids = self._world.entities.allocate_many(n)
        self._ops.append((_SPAWN, ids, components))
        return ids

    def despawn(self, entity: int | np.ndarray) -> None:
        for e in np.atleast_1d(np.asarray(entity, np.int64)):
            self._check(int(e))
            self._ops.append((_DESPAWN, int(e), None))

    def insert(self, entity: int, component: type[Component], **values: Any) -> None:
        self._check(entity)
        self._ops.append((_INSERT, int(entity), (component, values)))

    def remove(self, entity: int, component: type[Component]) -> None:
        self._check(entity)
        self._ops.append((_REMOVE, int(entity), component))

    def _check(self, entity: int) -> None:
        if not self._world.entities.is_alive(entity):
            raise StaleEntityError(describe(entity, self._world.entities))

    def apply(self) -> int:
        """Carry out every recorded command in order; returns how many ran."""
        ops, self._ops = self._ops, []
        world = self._world
        for op, target, arg in ops:
            if op == _SPAWN:
                if isinstance(target, np.ndarray):
                    world._spawn_rows(target, arg)
                else:
                    for component, values in arg.items():
                        world.insert(target, component, **values)
            elif op == _DESPAWN:
                world.despawn(target)
            elif op == _INSERT:
                world.insert(target, arg[0], **arg[1])
            else:
                world.remove(target, arg)
        return len(ops)
