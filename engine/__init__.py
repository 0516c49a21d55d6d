"""A small data-oriented ECS for numba systems. Knows nothing of any sport.

    World            entities (generational ids), component columns, events, rng, tick
    Component, Event declarations of typed fields (see engine.schema)
    system, Schedule systems that declare their data, run in fixed named phases
    InputQueue       the one tick-stamped entrance for outside input; record and replay
    FixedStepClock   accumulator from frame times to fixed steps
"""

from .clock import FixedStepClock
from .entity import NULL, id_generation, id_index, ids_alive
from .errors import EngineError, RecordingError, SchemaError, SnapshotError, StaleEntityError
from .inputs import InputQueue
from .schedule import Schedule, System, SystemContext, system
from .schema import Component, Event, Field
from .world import Query, World

__all__ = [
    "Component", "EngineError", "Event", "Field", "FixedStepClock", "InputQueue", "NULL", "Query",
    "RecordingError", "Schedule", "SchemaError", "SnapshotError", "StaleEntityError", "System",
    "SystemContext", "World", "id_generation", "id_index", "ids_alive", "system",
]
