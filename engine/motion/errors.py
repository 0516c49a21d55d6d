"""The motion layer's error type."""

from engine.ecs.errors import EngineError


class MotionError(EngineError):
    """A motion edit or the motion database cannot be made from the clips given."""
