"""Fixed-timestep accumulator: turns irregular frame times into whole simulation steps.

The game loop measures each frame's duration (the only place wall-clock time exists)
and asks how many fixed steps to run. Time is kept in integer nanoseconds so no
rounding drift builds up. A long frame (a stall, a debugger) is clamped, and the steps
per frame are capped so a slow machine drops time instead of spiralling. `fraction`
is how far the renderer is between the last two simulated states.
"""

from __future__ import annotations


class FixedStepClock:
    def __init__(self, hz: float = 120.0, max_frame: float = 0.25, max_steps: int = 8):
        if hz <= 0 or max_frame <= 0 or max_steps < 1:
            raise ValueError("tick rate and frame clamp must be positive, max_steps at least 1")
        self.step_ns = round(1e9 / hz)
        self.max_frame_ns = round(max_frame * 1e9)
        self.max_steps = int(max_steps)
        self.accumulated_ns = 0
        self.dropped_ns = 0  # time thrown away by the clamp and the cap, for the HUD

    def advance(self, frame_seconds: float) -> int:
        """Add one frame's duration; return the number of fixed steps to run now."""
        frame_ns = max(0, round(frame_seconds * 1e9))
        if frame_ns > self.max_frame_ns:
            self.dropped_ns += frame_ns - self.max_frame_ns
            frame_ns = self.max_frame_ns
        self.accumulated_ns += frame_ns
        due = self.accumulated_ns // self.step_ns
        self.accumulated_ns -= due * self.step_ns
        steps = min(due, self.max_steps)
        self.dropped_ns += (due - steps) * self.step_ns
        return int(steps)

    @property
    def fraction(self) -> float:
        """Interpolation weight in [0, 1) between the previous and the current state."""
        return self.accumulated_ns / self.step_ns
