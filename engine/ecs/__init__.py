"""A small data-oriented ECS for numba systems. Knows no game; imports nothing else of ours.

    World            entities (generational ids), component columns, events, rng, tick
    Component, Event, Input   declarations of typed fields (see engine.ecs.schema)
    system, Schedule systems that declare their data, run in fixed named phases
    Plugin           a feature: its resources, input channels and systems
    InputQueue       the one tick-stamped entrance for outside input; record and replay
    FixedStepClock   accumulator from frame times to fixed steps
"""

from engine.ecs.clock import FixedStepClock
from engine.ecs.entity import NULL, id_generation, id_index, ids_alive
from engine.ecs.errors import EngineError, RecordingError, SchemaError, SnapshotError, StaleEntityError
from engine.ecs.inputs import InputQueue
from engine.ecs.schedule import Plugin, Schedule, System, SystemContext, system
from engine.ecs.schema import ANY, Component, Event, Field, Input, Table
from engine.ecs.world import Query, World

__all__ = [
    "ANY", "Component", "EngineError", "Event", "Field", "FixedStepClock", "Input", "InputQueue", "NULL", "Plugin", "Query",
    "RecordingError", "Schedule", "SchemaError", "SnapshotError", "StaleEntityError", "System",
    "SystemContext", "Table", "World", "id_generation", "id_index", "ids_alive", "system",
]
