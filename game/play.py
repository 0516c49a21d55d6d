"""`footvolley play`: the window. Until the players exist it shows the demo world.

The loop is the fixed-step pattern: each frame measures its duration (the only wall
clock in the program), the clock turns it into whole ticks, and the frame is drawn
between the last two states by the clock's fraction.
"""

from __future__ import annotations

import os

import numpy as np

from components.body import Position
from components.demo import Mover
from engine import FixedStepClock
from game.errors import UsageError
from game.session import Session

WIDTH, HEIGHT = 1280, 720
PIXELS_PER_METRE = 60.0


def _open_window(headless: bool):
    if headless:
        os.environ["PYGLET_HEADLESS"] = "1"
    elif not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) and not os.environ.get("PYGLET_HEADLESS"):
        raise UsageError("no display to open a window on: run with --headless (and --screenshot OUT.png)")
    import pyglet

    if headless:
        pyglet.options["headless"] = True
    config = pyglet.gl.Config(major_version=3, minor_version=3, red_size=8, green_size=8, blue_size=8,
                              alpha_size=8, depth_size=24, double_buffer=not headless)
    return pyglet, pyglet.window.Window(WIDTH, HEIGHT, caption="footvolley", config=config, vsync=False)


def mover_points(session: Session) -> tuple[np.ndarray, np.ndarray]:
    """(entity ids, positions) of the demo movers."""
    q = session.world.query(Mover, Position)
    return q.entities, session.world.column(Position, "value")[q.rows[Position]].copy()


def to_screen(points: np.ndarray) -> np.ndarray:
    return np.column_stack([WIDTH / 2 + points[:, 0] * PIXELS_PER_METRE, 80 + points[:, 1] * PIXELS_PER_METRE])


def play(args) -> int:
    if args.screenshot and not args.headless:
        raise UsageError("--screenshot needs --headless")
    session = Session(seed=args.seed)
    pyglet, window = _open_window(args.headless)
    clock = FixedStepClock(session.config.clock.tick_hz, session.config.clock.max_frame_seconds,
                           session.config.clock.max_steps_per_frame)
    pyglet.gl.glClearColor(0.06, 0.08, 0.12, 1.0)  # opaque, so screenshots are not transparent
    batch = pyglet.graphics.Batch()
    label = pyglet.text.Label("", x=10, y=HEIGHT - 24, color=(255, 255, 255, 255), batch=batch)
    dots: list = []
    state = {"before": mover_points(session), "after": mover_points(session),
             # held for the life of the window: a shape leaves its batch when it is collected
             "scenery": [pyglet.shapes.Line(0, 80, WIDTH, 80, thickness=2, color=(200, 190, 150), batch=batch)]}

    def draw(fraction: float):
        window.clear()
        (ids0, p0), (ids1, p1) = state["before"], state["after"]
        # Interpolate only when both states hold the same entities in the same rows.
        same = ids0.shape == ids1.shape and np.array_equal(ids0, ids1)
        points = to_screen(p0 + (p1 - p0) * fraction if same else p1)
        while len(dots) < len(points):
            dots.append(pyglet.shapes.Circle(0, 0, 8, color=(240, 200, 60), batch=batch))
        for dot, (x, y) in zip(dots, points):
            dot.visible = True
            dot.x, dot.y = x, y
        for dot in dots[len(points):]:
            dot.visible = False
        label.text = f"tick {session.world.tick}   movers {len(points)}   space: kick   esc: quit"
        batch.draw()

    def advance(steps: int):
        for _ in range(steps):
            state["before"] = state["after"]
            session.step()
            state["after"] = mover_points(session)

    if args.headless:
        for _ in range(args.ticks or 1):
            advance(1)
        draw(1.0)  # the state after the last tick
        if args.screenshot:
            pyglet.image.get_buffer_manager().get_color_buffer().save(args.screenshot)
        window.close()
        return 0

    @window.event
    def on_key_press(symbol, modifiers):
        if symbol == pyglet.window.key.SPACE:
            session.inputs.push("impulse", (0.0, 4.0, 0.0))
        elif symbol == pyglet.window.key.ESCAPE:
            window.close()

    window.on_draw = lambda: draw(clock.fraction)
    pyglet.clock.schedule(lambda dt: advance(clock.advance(dt)))
    pyglet.app.run(1 / 60)
    return 0
