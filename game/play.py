"""`footvolley play`: the match in a window (or offscreen with --headless).

The loop is the fixed-step pattern: each frame measures its duration (the only wall
clock in the program), the clock turns it into whole ticks, and the frame is drawn
between the last two states by the clock's fraction. The view is a fixed three-quarter
projection of the court; skeletons are drawn bone by bone in team colours.
"""

from __future__ import annotations

import os

import numpy as np

from components.body import Position
from components.players import DrawnPose, Player
from engine import FixedStepClock
from game.errors import UsageError
from game.match import Match
from game.user_input import UserInput

WIDTH, HEIGHT = 1280, 720
PIXELS_PER_METRE = 52.0
TEAM_COLOURS = ((230, 90, 70), (70, 140, 240), (240, 200, 60), (120, 220, 120))
BALL_COLOUR = (250, 250, 250)


def to_screen(points: np.ndarray) -> np.ndarray:
    """World (x, y, z) to pixels: x across, height up, depth z drawn up and to the right."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    sx = WIDTH / 2 + (p[:, 0] + 0.35 * p[:, 2]) * PIXELS_PER_METRE
    sy = 200 + (p[:, 1] + 0.3 * p[:, 2]) * PIXELS_PER_METRE
    return np.column_stack([sx, sy])


def snapshot_of(match: Match) -> dict:
    """What is drawn: every player's joints and the ball, by entity."""
    w = match.world
    q = w.query(Player, DrawnPose)
    joints = len(match.db.joint_names)
    ball_row = w.store(Position).row(match.ball & 0xFFFFFFFF)
    return {"players": q.entities.copy(), "teams": w.column(Player, "team")[q.rows[Player]].copy(),
            "joints": w.column(DrawnPose, "joints")[q.rows[DrawnPose], :joints].copy(),
            "ball": w.column(Position, "value")[ball_row].copy()}


def blend(before: dict, after: dict, fraction: float) -> dict:
    if not np.array_equal(before["players"], after["players"]):
        return after
    return {**after, "joints": before["joints"] + (after["joints"] - before["joints"]) * fraction,
            "ball": before["ball"] + (after["ball"] - before["ball"]) * fraction}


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


class Scene:
    """The shapes of one frame, made once and moved every frame."""

    def __init__(self, pyglet, match: Match, user: UserInput):
        self.pyglet = pyglet
        self.match = match
        self.user = user
        self.batch = pyglet.graphics.Batch()
        self.parents = match.db.skeleton_parents
        sport = match.sport
        xs = [p.spot[0] for p in sport.players]
        half = max(abs(x) for x in xs) + 3.0
        corners = np.array([[-half, 0, -4], [half, 0, -4], [half, 0, 4], [-half, 0, 4]], float)
        c = to_screen(corners)
        self.static = [pyglet.shapes.Line(*c[i], *c[(i + 1) % 4], thickness=2, color=(200, 190, 150),
                                          batch=self.batch) for i in range(4)]
        net_h = sport.physics.net_height
        if net_h > 0:
            nx = sport.physics.net_x
            n = to_screen(np.array([[nx, 0, -4], [nx, net_h, -4], [nx, net_h, 4], [nx, 0, 4]], float))
            self.static += [pyglet.shapes.Line(*n[i], *n[i + 1], thickness=2, color=(230, 230, 230),
                                               batch=self.batch) for i in range(3)]
        self.shadow = pyglet.shapes.Ellipse(0, 0, 9, 4, color=(40, 40, 40), batch=self.batch)
        self.ball = pyglet.shapes.Circle(0, 0, max(4.0, sport.physics.radius * PIXELS_PER_METRE), color=BALL_COLOUR,
                                         batch=self.batch)
        self.bones: list = []
        self.label = pyglet.text.Label("", x=10, y=HEIGHT - 24, color=(255, 255, 255, 255), batch=self.batch)
        self.sensor_label = pyglet.text.Label("", x=10, y=HEIGHT - 44, color=(200, 220, 255, 255), batch=self.batch)

    def update(self, state: dict) -> None:
        joints = state["joints"]
        n_players, n_joints = joints.shape[0], joints.shape[1]
        bones = [(p, j, int(self.parents[j])) for p in range(n_players) for j in range(n_joints) if self.parents[j] >= 0]
        while len(self.bones) < len(bones):
            self.bones.append(self.pyglet.shapes.Line(0, 0, 0, 0, thickness=3, batch=self.batch))
        screen = to_screen(joints.reshape(-1, 3)).reshape(n_players, n_joints, 2)
        for line, (p, j, parent) in zip(self.bones, bones):
            line.x, line.y = screen[p, parent]
            line.x2, line.y2 = screen[p, j]
            line.color = TEAM_COLOURS[int(state["teams"][p]) % len(TEAM_COLOURS)]
        bx, by = to_screen(state["ball"])[0]
        gx, gy = to_screen(state["ball"] * np.array([1.0, 0.0, 1.0]))[0]
        self.ball.x, self.ball.y = bx, by
        self.shadow.x, self.shadow.y = gx, gy
        m = self.match
        kick = m.user_kicks[-1] if m.user_kicks else None
        text = f"tick {m.world.tick}   passes {len(m.passes)}"
        if kick:
            text += f"   last user kick: {kick['foot']} {kick['v_max']:.1f} m/s -> {kick['clip']}, D_m {kick['D_m']:.2f}"
        self.label.text = text + "   esc: quit"
        self.sensor_label.text = sensor_line(self.user)

    def draw(self) -> None:
        self.batch.draw()


def sensor_line(user: UserInput) -> str:
    """The HUD's sensor status: where the user's motion comes from and how it is doing."""
    st = user.status
    if st is None:
        return f"user: {user.description}"
    state = "connected" if st.connected else "disconnected"
    if st.connected and st.stalled:
        state = "stalled"
    text = f"sensor {st.name}: {state}, {st.fps:.0f} frames/s, {st.dropped} dropped"
    return text if st.connected else f"{text} ({st.message})"


def play(args) -> int:
    import time

    if args.screenshot and not args.headless:
        raise UsageError("--screenshot needs --headless")
    match = Match(seed=args.seed, sport_file=args.sport, teams_file=args.teams)
    user = UserInput(match, args.sensor)
    pyglet, window = _open_window(args.headless)
    pyglet.gl.glClearColor(0.06, 0.08, 0.12, 1.0)  # opaque, so screenshots are not transparent
    clock = FixedStepClock(match.engine.clock.tick_hz, match.engine.clock.max_frame_seconds,
                           match.engine.clock.max_steps_per_frame)
    scene = Scene(pyglet, match, user)
    state = {"before": snapshot_of(match), "after": snapshot_of(match)}

    def draw(fraction: float):
        window.clear()
        scene.update(blend(state["before"], state["after"], fraction))
        scene.draw()

    started = time.monotonic()

    def advance(steps: int):
        for _ in range(steps):
            state["before"] = state["after"]
            user.pump(time.monotonic() - started)
            match.step()
            state["after"] = snapshot_of(match)

    if args.headless:
        advance(args.ticks or 1)
        draw(1.0)  # the state after the last tick
        if args.screenshot:
            pyglet.image.get_buffer_manager().get_color_buffer().save(args.screenshot)
        window.close()
        user.close()
        return 0

    @window.event
    def on_key_press(symbol, modifiers):
        if symbol == pyglet.window.key.ESCAPE:
            window.close()

    window.on_draw = lambda: draw(clock.fraction)
    pyglet.clock.schedule(lambda dt: advance(clock.advance(dt)))
    try:
        pyglet.app.run(1 / 60)
    finally:
        user.close()
    return 0
