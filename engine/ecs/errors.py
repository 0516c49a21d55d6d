"""The engine's error types. Each message names what is wrong and where."""


class EngineError(Exception):
    """Base of every error the engine raises on purpose."""


class StaleEntityError(EngineError, LookupError):
    """An id names an entity that was despawned (or never existed)."""


class SchemaError(EngineError):
    """A component, event or system declaration is used against its schema."""


class SnapshotError(EngineError):
    """A snapshot file cannot be read back into this world."""


class RecordingError(EngineError):
    """An input recording is malformed or does not match the input channels."""
