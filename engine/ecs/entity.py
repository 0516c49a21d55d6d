"""Generational entity ids.

An id is one int64: the low 32 bits are the slot index, the high 32 bits the slot's
generation. Despawning bumps the slot's generation, so every id that named the old
occupant is detectably stale and can never alias the entity that reuses the slot.
"""

from __future__ import annotations

import numpy as np

from engine.ecs.errors import StaleEntityError
from engine.ecs.jit import kernel

NULL = np.int64(-1)  # "no entity" in id-valued fields
INDEX_BITS = 32  # an id is generation << INDEX_BITS | slot index
INDEX_MASK = (1 << INDEX_BITS) - 1
_INDEX_MASK = np.int64(INDEX_MASK)
_MAX_GENERATION = 0x7FFFFFFF  # a slot whose generation would pass this is retired, never reused


@kernel
def make_id(index: int, generation: int) -> np.int64:
    return (np.int64(generation) << INDEX_BITS) | np.int64(index)


@kernel
def id_index(entity: int) -> np.int64:
    return entity & _INDEX_MASK


@kernel
def id_generation(entity: int) -> int:
    return entity >> INDEX_BITS


@kernel
def ids_alive(ids: np.ndarray, generations: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """Per id: does it name a living entity? For kernels that follow id-valued fields."""
    out = np.zeros(ids.shape[0], np.bool_)
    for i in range(ids.shape[0]):
        e = ids[i]
        if e < 0:
            continue
        index = e & _INDEX_MASK
        if index < generations.shape[0] and alive[index] and generations[index] == (e >> INDEX_BITS):
            out[i] = True
    return out


class EntityAllocator:
    """Hands out ids; recycles slots first-in first-out so reuse is as late as possible."""

    def __init__(self, capacity: int = 64):
        self.generations = np.zeros(capacity, np.int64)
        self.alive = np.zeros(capacity, np.bool_)
        self._free = np.zeros(capacity, np.int64)  # ring of free slot indices
        self._free_head = 0
        self._free_count = 0
        self.slots_used = 0  # slots ever handed out; the rest are untouched

    def allocate(self) -> int:
        if self._free_count:
            index = int(self._free[self._free_head])
            self._free_head = (self._free_head + 1) % self._free.shape[0]
            self._free_count -= 1
        else:
            if self.slots_used == self.generations.shape[0]:
                self._grow()
            index = self.slots_used
            self.slots_used += 1
        self.alive[index] = True
        return int(make_id(index, self.generations[index]))

    def allocate_many(self, n: int) -> np.ndarray:
        """n ids at once: free slots first (oldest first), then fresh ones."""
        reused = min(n, self._free_count)
        ring = self._free.shape[0]
        slots = np.empty(n, np.int64)
        slots[:reused] = self._free[(self._free_head + np.arange(reused)) % ring]
        self._free_head = (self._free_head + reused) % ring
        self._free_count -= reused
        fresh = n - reused
        while self.slots_used + fresh > self.generations.shape[0]:
            self._grow()
        slots[reused:] = np.arange(self.slots_used, self.slots_used + fresh)
        self.slots_used += fresh
        self.alive[slots] = True
        return (self.generations[slots] << INDEX_BITS) | slots

    def release(self, entity: int) -> None:
        index = self.index_of(entity)
        self.alive[index] = False
        self.generations[index] += 1
        if self.generations[index] > _MAX_GENERATION:
            return  # retired: an old id could alias it after wrapping
        ring = self._free.shape[0]
        self._free[(self._free_head + self._free_count) % ring] = index
        self._free_count += 1

    def is_alive(self, entity: int) -> bool:
        entity = int(entity)
        if entity < 0:
            return False
        index = entity & INDEX_MASK
        return index < self.slots_used and bool(self.alive[index]) and int(self.generations[index]) == entity >> INDEX_BITS

    def index_of(self, entity: int) -> int:
        """The slot of a living entity; a stale or null id raises StaleEntityError."""
        if not self.is_alive(entity):
            raise StaleEntityError(describe(entity, self))
        return int(entity) & INDEX_MASK

    def _grow(self) -> None:
        n = self.generations.shape[0]
        self.generations = np.concatenate([self.generations, np.zeros(n, np.int64)])
        self.alive = np.concatenate([self.alive, np.zeros(n, np.bool_)])
        # Slots are only added when the free ring is empty, so it needs no unrolling.
        self._free, self._free_head = np.zeros(2 * n, np.int64), 0

    # -- state for hashing and snapshots -------------------------------------------
    def state_arrays(self) -> dict[str, np.ndarray]:
        ring = self._free.shape[0]
        order = (self._free_head + np.arange(self._free_count)) % ring
        used = self.slots_used
        return {
            "generations": self.generations[:used].copy(),
            "alive": self.alive[:used].copy(),
            "free": self._free[order].copy(),
        }

    def save(self) -> EntityAllocator:
        """A copy, for a rollback (World.save_state)."""
        out = EntityAllocator.__new__(EntityAllocator)
        out.generations, out.alive, out._free = self.generations.copy(), self.alive.copy(), self._free.copy()
        out._free_head, out._free_count, out.slots_used = self._free_head, self._free_count, self.slots_used
        return out

    def restore(self, saved: EntityAllocator) -> None:
        """Back to what `save` gave (which stays as it is, to be restored again)."""
        for name in ("generations", "alive", "_free"):
            mine, theirs = getattr(self, name), getattr(saved, name)
            if mine.shape == theirs.shape:
                np.copyto(mine, theirs)
            else:
                setattr(self, name, theirs.copy())
        self._free_head, self._free_count, self.slots_used = saved._free_head, saved._free_count, saved.slots_used

    @classmethod
    def from_state(cls, arrays: dict[str, np.ndarray]) -> EntityAllocator:
        used = arrays["generations"].shape[0]
        alloc = cls(max(64, 1 << max(used, 1).bit_length()))
        alloc.generations[:used] = arrays["generations"]
        alloc.alive[:used] = arrays["alive"]
        free = arrays["free"]
        alloc._free[: free.shape[0]] = free
        alloc._free_count = free.shape[0]
        alloc.slots_used = used
        return alloc


def describe(entity: int, alloc: EntityAllocator | None = None) -> str:
    entity = int(entity)
    if entity < 0:
        return "null entity id"
    index, gen = entity & INDEX_MASK, entity >> INDEX_BITS
    text = f"entity {index}v{gen}"
    if alloc is not None and index < alloc.slots_used:
        now = int(alloc.generations[index])
        if now != gen:
            text += f" is stale: slot {index} is at generation {now}"
        elif not alloc.alive[index]:
            text += " was despawned"
    else:
        text += " was never spawned"
    return text
