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


def _mover_points(session: Session) -> np.ndarray:
    q = session.world.query(Mover, Position)
    return session.world.column(Position, "value")[q.rows[Position]].copy()


def play(args) -> int:
    if args.screenshot and not args.headless:
        raise UsageError("--screenshot needs --headless")
    session = Session(seed=args.seed)
    pyglet, window = _open_window(args.headless)
    clock = FixedStepClock(session.config.clock.tick_hz, session.config.clock.max_frame_seconds,
                           session.config.clock.max_steps_per_frame)
    batch = pyglet.graphics.Batch()
    floor = pyglet.shapes.Line(0, 80, WIDTH, 80, thickness=2, color=(200, 190, 150), batch=batch)
    label = pyglet.text.Label("", x=10, y=HEIGHT - 24, color=(255, 255, 255, 255), batch=batch)
    dots: list = []
    state = {"before": _mover_points(session), "after": _mover_points(session)}

    def draw():
        window.clear()
        before, after = state["before"], state["after"]
        points = after if before.shape != after.shape else before + (after - before) * clock.fraction
        while len(dots) < len(points):
            dots.append(pyglet.shapes.Circle(0, 0, 8, color=(240, 200, 60), batch=batch))
        for dot, p in zip(dots, points):
            dot.visible = True
            dot.x, dot.y = WIDTH / 2 + p[0] * PIXELS_PER_METRE, 80 + p[1] * PIXELS_PER_METRE
        for dot in dots[len(points):]:
            dot.visible = False
        label.text = f"tick {session.world.tick}   movers {len(points)}   space: kick   esc: quit"
        batch.draw()

    def advance(steps: int):
        for _ in range(steps):
            state["before"] = state["after"]
            session.step()
            state["after"] = _mover_points(session)

    if args.headless:
        for _ in range(args.ticks or 1):
            advance(1)
        draw()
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

    window.on_draw = draw
    pyglet.clock.schedule(lambda dt: advance(clock.advance(dt)))
    pyglet.app.run(1 / 60)
    return 0
