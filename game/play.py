"""`footvolley play`: the match in a 3D window (or offscreen with --headless).

The loop is the fixed-step pattern: each frame measures its duration (the only wall
clock in the program), the clock turns it into whole ticks, and the frame is drawn
between the last two states by the clock's fraction. The scene (engine/render/renderer.py)
is the court, the net, the players' limbs as shaded capsules in team colours, the ball with its
shadow and trail and, on request, the planned flight, seen by the broadcast camera (it
follows the play tick by tick, so a headless run frames what a window would) or the orbit
camera; the HUD is pyglet text in words over it, with a live plot of the user's hit bone
(the paper's Fig. 2: height with its threshold and F_H, speed with F_S, the S_B and S_H bars).

Everything the user does reaches the simulation through the input queue (typed kicks,
the controlled player) or stays outside it (camera, pause, overlays, restart).
"""

from __future__ import annotations

import functools
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from components.ball import Ball
from components.body import Position
from components.passes import PendingPass
from components.players import DrawnPose, Player
from components.rally import Rally
from components.user import Control, KeyKick, UserStream
from engine.ball.ballistics import sample_path
from engine.ecs import FixedStepClock, Input
from engine.motion.hit_analysis import find_hits
from engine.motion.kinematics import point_speed
from engine.motion.online_hits import FEET
from engine.motion.placement import wrap_degrees
from engine.render import renderer as r3d
from game.clips import library_arg
from game.credits import CREDITS
from game.errors import UsageError
from game.match import Match
from game.user_input import UserInput

WIDTH, HEIGHT = 1280, 720
BALL_COLOUR = (250, 250, 250)
SKY = (0.06, 0.08, 0.12)
PLOT_FRAMES = 240          # the live plot's window: 2 s of the user's stream at 120 Hz
PLOT_BOX = (WIDTH - 430, 20, 410, 190)   # x, y, width, height in pixels
USER_COLOUR, TAKEN_COLOUR = (255, 230, 160, 255), (120, 255, 140, 255)   # your kick's line; lit when it is taken
TAKEN_CUE_TICKS = 180      # how long it stays lit (1.5 s)
NO_END = 1 << 62           # a window's session runs until it is closed
HELP = """keys
  space / P    pause
  R            restart the match
  T            show the planned flight
  O            overlays: HUD and plot
  D            debug: clip ids, D_m, ticks
  Tab          drive the next player
  J / L        kick with the left / right foot
  1 2 3        kick class: toss, pass, attack
  [ ]          aim the kick -45 / +45 degrees
  V            broadcast camera / orbit camera
  arrows       orbit the camera; + - zoom; drag and scroll too
  H            this help
  C            credits
  Esc / Q      quit"""


def rgba(colour, alpha: float = 1.0) -> np.ndarray:
    return np.array([colour[0] / 255, colour[1] / 255, colour[2] / 255, alpha])


def snapshot_of(match: Match) -> dict:
    """What is drawn: every player's joints, team and the ball, by entity."""
    w = match.world
    q = w.query(Player, DrawnPose)
    joints = len(match.db.joint_names)
    return {"players": q.entities.copy(), "teams": w.column(Player.team)[q.rows[Player]].copy(),
            "joints": w.column(DrawnPose.joints)[q.rows[DrawnPose], :joints].copy(),
            "ball": np.array(w.get(match.ball, Position.value), np.float64)}


def blend(before: dict, after: dict, fraction: float) -> dict:
    if not np.array_equal(before["players"], after["players"]):
        return after
    return {**after, "joints": before["joints"] + (after["joints"] - before["joints"]) * fraction,
            "ball": before["ball"] + (after["ball"] - before["ball"]) * fraction}


def default_camera(match: Match) -> r3d.OrbitCamera:
    """The orbit camera: the whole court from above a corner."""
    court = match.sport.court
    return r3d.OrbitCamera((match.sport.physics.net_x, 0.6, 0.0), max(court.length, court.width) + 5.0,
                           yaw=28.0, pitch=30.0)


def broadcast_camera(match: Match) -> r3d.FramingCamera:
    """The broadcast camera, data/engine.toml's [camera], framing the play at once."""
    c = match.engine.camera
    camera = r3d.FramingCamera(yaw=c.yaw, pitch=c.pitch, fov=c.fov, margin=c.margin, min_distance=c.min_distance,
                               max_distance=c.max_distance, half_life=c.follow_seconds)
    camera.frame(framed_points(match), 0.0, WIDTH / HEIGHT, snap=True)
    return camera


def framed_points(match: Match) -> np.ndarray:
    """What the broadcast camera frames: the ball and the roots and heads of the players of
    the pass at hand: its passer until the ball leaves, then its receiver (before the first
    pass, the first server)."""
    w, db = match.world, match.db
    last = match.passes[-1] if match.passes else None
    if last is None:
        numbers: tuple[int, ...] = (match.sport.rally.order[0],)
    else:
        numbers = (last["passer"], last["receiver"]) if w.tick <= last["launch_tick"] else (last["receiver"],)
    joints = [db.joint_names.index("Hips"), db.joint_names.index("Head")]
    players = [w.get(match.players[n], DrawnPose.joints)[joints] for n in numbers]
    return np.concatenate([w.get(match.ball, Position.value)[None]] + players)


TRAIL_TICKS = 36   # the ball's last 0.3 s, drawn as a line: its height reads against its shadow


@dataclass(frozen=True)
class CourtGeometry:
    """The static scene, by how it is drawn: `ground` flat and opaque (painted in order, under
    everything), `solids` opaque and depth-tested (posts, the net's tape), `net` see-through."""
    ground: np.ndarray
    solids: np.ndarray
    net: np.ndarray


def court_geometry(match: Match) -> CourtGeometry:
    """The surround, the court and its lines, the posts and the net."""
    sport = match.sport
    c, nx = sport.court, sport.physics.net_x
    half_l, half_w = c.length / 2, c.width / 2
    x0, x1, z0, z1 = nx - half_l, nx + half_l, -half_w, half_w

    def rect(xa, xb, za, zb, y=0.0):
        return np.array([[[xa, y, za], [xb, y, za], [xb, y, zb], [xa, y, zb]]])

    # the surround is a frame round the court, not a sheet under it: each pixel is filled once
    margin = 6.0
    surround = np.concatenate([rect(x0 - margin, x1 + margin, z0 - margin, z0), rect(x0 - margin, x1 + margin, z1, z1 + margin),
                               rect(x0 - margin, x0, z0, z1), rect(x1, x1 + margin, z0, z1)])
    line = 0.05
    edges = [rect(x0, x1, z0, z0 + line), rect(x0, x1, z1 - line, z1), rect(x0, x0 + line, z0, z1),
             rect(x1 - line, x1, z0, z1)]
    h = sport.physics.net_height
    if h > 0:  # the centre line under the net
        edges.append(rect(nx - line / 2, nx + line / 2, z0, z1))
    ground = np.concatenate([r3d.quads(surround, rgba(c.surface) * [0.8, 0.8, 0.8, 1.0]),
                             r3d.quads(rect(x0, x1, z0, z1), rgba(c.surface)),
                             r3d.quads(np.concatenate(edges), rgba(c.lines))])
    empty = np.zeros((0, r3d.STRIDE), np.float32)
    if h <= 0:
        return CourtGeometry(ground=ground, solids=empty, net=empty)
    posts = np.array([[nx, 0.0, z0 - 0.3], [nx, 0.0, z1 + 0.3]])
    mesh = np.array([[[nx, h - 0.9 if h > 1.2 else 0.05, z0 - 0.3], [nx, h, z0 - 0.3],
                      [nx, h, z1 + 0.3], [nx, h - 0.9 if h > 1.2 else 0.05, z1 + 0.3]]])
    solids = np.concatenate([r3d.boxes(posts, posts + [0.0, h + 0.05, 0.0], 0.08, rgba((60, 60, 60))),
                             r3d.boxes(mesh[0, 1:2], mesh[0, 2:3], 0.06, rgba((245, 245, 245)))])
    return CourtGeometry(ground=ground, solids=solids, net=r3d.quads(mesh, rgba((230, 230, 230), 0.35)))


def body_capsules(state: dict, parents: np.ndarray, colours: list, head: int) -> np.ndarray:
    """Limbs as capsules along every bone (thicker for longer bones), a sphere for each head,
    in team colours: capsule rows for Renderer.draw_capsules."""
    joints = state["joints"]
    child = np.flatnonzero(parents >= 0)
    a = joints[:, parents[child]].reshape(-1, 3)
    b = joints[:, child].reshape(-1, 3)
    radius = np.clip(0.225 * np.linalg.norm(b - a, axis=1), 0.0125, 0.055)
    team_colour = np.array([rgba(colours[int(t) % len(colours)]) for t in state["teams"]])
    heads = joints[:, head] + [0.0, 0.06, 0.0]
    return np.concatenate([r3d.capsules(a, b, radius, np.repeat(team_colour, child.shape[0], axis=0)),
                           r3d.capsules(heads, heads, 0.11, rgba((235, 200, 170)))])


@dataclass(frozen=True)
class SceneGeometry:
    """What the 3D view draws of a state, in the passes that fill each pixel as few times as
    they can (the software renderer's cost is mostly filling): the ground and the ball's
    shadow painted in order without a depth test, then the opaque solids and the players'
    capsules depth-tested without blending, then the see-through net."""
    court: CourtGeometry
    shadow: np.ndarray
    solids: np.ndarray      # the court's and the ball
    capsules: np.ndarray

    def draw(self, renderer: r3d.Renderer, view: np.ndarray) -> None:
        renderer.draw(self.court.ground, view, depth=False, blend=False)
        renderer.draw(self.shadow, view, depth=False)
        renderer.draw(self.solids, view, blend=False)
        renderer.draw_capsules(self.capsules, view)
        renderer.draw(self.court.net, view)


def scene_geometry(match: Match, state: dict, court: CourtGeometry) -> SceneGeometry:
    """The court (`court_geometry`, built once), the ball and the players of `state` (snapshot_of)."""
    colours = [t.colour for t in match.teams.teams]
    head = match.db.joint_names.index("Head")
    shadow, ball = ball_geometry(match, state["ball"])
    return SceneGeometry(court=court, shadow=shadow, solids=np.concatenate([court.solids, ball]),
                         capsules=body_capsules(state, match.db.skeleton_parents, colours, head))


def ball_geometry(match: Match, ball: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(its shadow on the ground, fainter the higher it is; the ball)."""
    r = match.sport.physics.radius
    ground = ball * [1.0, 0.0, 1.0] + [0.0, 0.003, 0.0]
    shade = min(0.6, 0.6 / (1.0 + 0.5 * max(ball[1] - r, 0.0)))
    return r3d.discs(ground, r * 1.1, np.array([0.0, 0.0, 0.0, shade])), r3d.spheres(ball, r, rgba(BALL_COLOUR))


def planned_flight(match: Match) -> np.ndarray:
    """The flight of every pass waiting or in the air, as line segments."""
    w = match.world
    q = w.query(PendingPass)
    rows = q.rows[PendingPass]
    out = []
    for k in range(rows.shape[0]):
        p0, v0 = w.column(PendingPass.p0)[rows[k]], w.column(PendingPass.v0)[rows[k]]
        ticks = int(w.column(PendingPass.arrival_tick)[rows[k]] - w.column(PendingPass.launch_tick)[rows[k]])
        path, _ = sample_path(p0, v0, match.sport.physics, w.dt, max(ticks, 1))
        out.append(r3d.polyline(path, np.array([1.0, 0.85, 0.2, 0.9])))
    return np.concatenate(out) if out else np.zeros((0, r3d.STRIDE), np.float32)


@dataclass
class PlotCurves:
    """The user's hit bone over the last PLOT_FRAMES of its stream, with the analysis marks."""
    foot: str
    height: np.ndarray
    speed: np.ndarray
    F_H: list = field(default_factory=list)
    F_S: list = field(default_factory=list)
    S_B: list = field(default_factory=list)
    S_H: list = field(default_factory=list)


def user_curves(match: Match) -> PlotCurves | None:
    w = match.world
    q = w.query(UserStream)
    if not len(q):
        return None
    row = q.rows[UserStream][0]
    count = int(w.column(UserStream.count)[row])
    if count < 3:
        return None
    frames = w.column(UserStream.frames)[row, max(0, count - PLOT_FRAMES):count]
    fps = 1.0 / w.dt
    best = None
    for foot, joint in FEET:  # the livelier foot is the one kicking
        pos = np.ascontiguousarray(frames[:, joint])
        speed = point_speed(pos, fps)
        if best is None or speed.max() > best[2].max():
            best = (foot, pos[:, 1].copy(), speed)
    assert best is not None  # FEET names two feet
    foot, height, speed = best
    f_h, f_s, hits = find_hits(height, speed, match.spec.hit)
    return PlotCurves(foot, height, speed, f_h.tolist(), f_s.tolist(), [h.S_B for h in hits], [h.S_H for h in hits])


def plot_geometry(curves: PlotCurves, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """Two graphs in PLOT_BOX (pixels): height (top) and speed (bottom); the S_B and S_H
    bars under them. Returns (triangles, line segments)."""
    x0, y0, width, height = PLOT_BOX
    n = curves.height.shape[0]
    xs = x0 + np.arange(n) * width / (PLOT_FRAMES - 1)
    axes = plot_axes(curves, threshold)
    hy, sy = axes.height_y(curves.height), axes.speed_y(curves.speed)

    def box(xa, xb, ya, yb):
        return np.array([[[xa, ya, 0], [xb, ya, 0], [xb, yb, 0], [xa, yb, 0]]])

    tris = [r3d.quads(box(x0 - 6, x0 + width + 6, y0 - 6, y0 + height + 6), np.array([0.0, 0.0, 0.0, 0.55]))]
    tris += [r3d.quads(box(xs[lo], xs[hi], y0, y0 + 4), np.array([0.5, 0.8, 1.0, 0.9])) for lo, hi in curves.S_H]
    tris += [r3d.quads(box(xs[lo], xs[hi], y0 + 5, y0 + 9), np.array([1.0, 0.5, 0.3, 0.9])) for lo, hi in curves.S_B]
    z = np.zeros(n)
    white = np.array([1.0, 1.0, 1.0, 1.0])
    ty = axes.height_y(threshold)
    lines = [r3d.polyline(np.column_stack([xs, hy, z]), np.array([0.4, 1.0, 0.5, 1.0])),
             r3d.polyline(np.column_stack([xs, sy, z]), np.array([1.0, 0.8, 0.3, 1.0])),
             r3d.polyline(np.array([[x0, ty, 0], [x0 + width, ty, 0]]), np.array([0.4, 1.0, 0.5, 0.4]))]
    lines += [r3d.polyline(np.array([[xs[f], hy[f] - 8, 0], [xs[f], hy[f] + 8, 0]]), white) for f in curves.F_H]
    lines += [r3d.polyline(np.array([[xs[f], sy[f] - 8, 0], [xs[f], sy[f] + 8, 0]]), white) for f in curves.F_S]
    return np.concatenate(tris), np.concatenate(lines)


@dataclass(frozen=True)
class PlotAxes:
    """Where the plot puts a value, in pixels of PLOT_BOX: a height (m) in its top half, from
    0 to h_top, a speed (m/s) in its bottom half, from 0 to s_top."""
    h_top: float
    s_top: float

    def height_y(self, h):
        return PLOT_BOX[1] + PLOT_BOX[3] / 2 + 6 + np.clip(np.divide(h, self.h_top), 0, 1) * PLOT_HALF

    def speed_y(self, v):
        return PLOT_BOX[1] + 14 + np.clip(np.divide(v, self.s_top), 0, 1) * PLOT_HALF


PLOT_HALF = PLOT_BOX[3] / 2 - 12   # pixels each graph rises


def plot_axes(curves: PlotCurves, threshold: float) -> PlotAxes:
    """The plot's axes for these curves: tall enough for them and the height threshold."""
    return PlotAxes(h_top=max(1.0, float(curves.height.max()), threshold * 1.5), s_top=max(10.0, float(curves.speed.max())))


def plot_labels(curves: PlotCurves, threshold: float) -> list[tuple[str, float, float]]:
    """The plot's axes in words, (text, x, y) in pixels: the height's top and the speed's
    top and zero with their units, the height threshold, and the time axis (the last
    PLOT_FRAMES of the stream)."""
    x0, y0, width, _ = PLOT_BOX
    axes = plot_axes(curves, threshold)
    seconds = PLOT_FRAMES / 120.0
    return [(f"{axes.h_top:.1f} m", x0 - 4, float(axes.height_y(axes.h_top))),   # (its zero is the speed's top)
            (f"threshold {threshold:.2f} m", x0 + width - 4, float(axes.height_y(threshold))),
            (f"{axes.s_top:.0f} m/s", x0 - 4, float(axes.speed_y(axes.s_top))), ("0 m/s", x0 - 4, float(axes.speed_y(0.0))),
            (f"-{seconds:.0f} s", x0, y0 - 4), ("now", x0 + width, y0 - 4)]


def sensor_line(user: UserInput) -> str:
    """The HUD's sensor status: where the user's motion comes from and how it is doing."""
    st = user.status
    if st is None:
        return f"user: {user.description}"
    state = "connected" if st.connected else "disconnected"
    if st.connected and st.stalled:
        state = "stalled"
    text = f"sensor {st.name}: {state}, {st.fps:.0f} frames/s, {st.dropped} dropped, {st.clipped} clipped"
    if st.tracking_ms is not None:
        text += f", tracking {st.tracking_ms:.0f} ms a frame, {st.tracking_fps or 0.0:.0f} frames/s"
    return text if st.connected else f"{text} ({st.message})"


@dataclass(frozen=True)
class HudState:
    """What the HUD shows besides the match: the window's own settings."""
    controlled: int          # the player the user drives
    kick_class: int          # the typed kick's class and aim
    kick_direction: float
    paused: bool
    debug: bool              # clip ids, D_m and ticks too
    watching: bool = False   # a network session's spectator: nobody to drive


def hud_lines(m: Match, hud: HudState) -> list[str]:
    """The HUD in words: the score and the rally; whose ball it is; the player you drive and
    the typed kick; your last kick and where it went. Clip ids, D_m and ticks only with
    `debug` (the D key)."""
    w, names = m.world, m.names
    passes = int(w.get(m.match, Rally.passes))
    (a, b), rallies = m.score()
    teams = m.teams.teams
    sides = sorted({p.team for p in m.sport.players})
    score = f"{teams[0].name} {a} : {b} {teams[1].name}" if len(sides) > 1 else teams[sides[0]].name
    head = f"{m.sport.name.replace('_', ' ')}: {score}   rally {rallies + 1}, pass {passes}" + \
        ("   PAUSED" if hud.paused else "") + (f"   tick {w.tick}" if hud.debug else "")
    last = m.passes[-1] if m.passes else None
    if last is None:
        ball = "waiting for the serve"
    elif bool(w.get(m.ball, Ball.in_flight)) or last["contact_error"] is None:
        ball = f"{names[last['passer']]}'s {last['class']} to {names[last['receiver']]}"
    else:
        ball = f"{names[last['receiver']]} has the ball"
    klass = m.db.class_names[hud.kick_class]
    you = f"You play {names[hud.controlled]}.   Keys: {klass} aimed {hud.kick_direction:+.0f} deg " \
          f"(J / L kick, [ ] aim, 1 2 3 class)   H: help"
    if hud.watching:
        return [head + "   " + ball, "You watch.   H: help", ""]
    yours = [p for p in m.passes if p["aim"] is not None and p["passer"] == hud.controlled]   # not another peer's
    mine = [k for k in m.user_kicks if k["player"] == hud.controlled]
    kick = mine[-1] if mine else None
    if yours and (kick is None or kick["detected_tick"] <= yours[-1]["planned_tick"]):
        p = yours[-1]
        said = f"Your {p['foot']}-foot {p['class']} -> {names[p['receiver']]}"
        if hud.debug:
            said += f"   [{p['clip']}, variant {p['direction']:+.0f} deg, aim {p['aim']:+.0f} deg" + \
                ("" if p["D_m"] is None else f", D_m {p['D_m']:.2f}") + "]"
    elif kick is not None:
        klass = m.db.class_names[int(m.db.hits.kick_class[kick["hit"]])]
        said = f"Your {kick['foot']}-foot {klass} ({kick['v_max']:.1f} m/s) waits for your next touch"
        if hud.debug:
            said += f"   [{kick['clip']}, D_m {kick['D_m']:.2f}]"
    else:
        said = "Kick in front of the sensor, or press J / L"
    return [head + "   " + ball, you, said]


def _open_window(headless: bool):
    if headless:
        os.environ["PYGLET_HEADLESS"] = "1"
    elif not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) and not os.environ.get("PYGLET_HEADLESS"):
        raise UsageError("no display to open a window on: run with --headless (and --screenshot OUT.png)")
    import pyglet

    if headless:
        pyglet.options["headless"] = True
    # pyglet's base Config declares its platform hook abstract; the call gives the platform's own
    config = pyglet.gl.Config(major_version=3, minor_version=3, red_size=8, green_size=8,  # type: ignore[abstract]
                              blue_size=8, alpha_size=8, depth_size=24, double_buffer=not headless)
    return pyglet, pyglet.window.Window(WIDTH, HEIGHT, caption="footvolley", config=config, vsync=False)


class Game:
    """The match, its user input, the view and the HUD; what the keys do."""

    user: UserInput

    def __init__(self, pyglet, args, matches: int = 1):
        self.pyglet, self.args, self.matches = pyglet, args, matches
        self.renderer = r3d.Renderer()
        self.batch = pyglet.graphics.Batch()
        label = lambda y, colour=(255, 255, 255, 255): pyglet.text.Label(  # noqa: E731
            "", x=12, y=HEIGHT - y, color=colour, batch=self.batch, font_size=12)
        self.lines = [label(24), label(46), label(68, (200, 220, 255, 255)), label(90, USER_COLOUR),
                      label(112, (200, 220, 255, 255))]   # the last: a network session's peers
        self.plot_label = pyglet.text.Label("", x=PLOT_BOX[0], y=PLOT_BOX[1] + PLOT_BOX[3] + 10, font_size=10,
                                            batch=self.batch)
        self.axis_labels = [pyglet.text.Label("", font_size=8, anchor_x="right", anchor_y="center", batch=self.batch,
                                              color=(220, 220, 220, 255)) for _ in range(6)]
        self.overlay = pyglet.text.Label("", x=WIDTH // 2, y=HEIGHT - 130, width=760, multiline=True,
                                         anchor_x="center", anchor_y="top", font_size=12,
                                         color=(255, 255, 255, 255))
        self.paused = self.show_flight = self.debug = False
        self.follow = args.camera == "broadcast"   # the broadcast camera, else the orbit one (V switches)
        self.show_overlays = True
        self.panel = ""            # "help", "credits" or ""
        self.kick_class, self.kick_direction = 1, 0.0
        self.restart()

    def restart(self) -> None:
        args = self.args
        if hasattr(self, "user"):  # a restart: the last match's input goes first
            self.user.close()
        self.session = None
        if getattr(args, "net", None):   # a shared match: the session runs its ticks
            from game.net import open_session

            self.session, self.match = open_session(args, lambda seed, seats: Match(
                seed=seed, sport_file=args.sport, teams_file=args.teams, clips=library_arg(args.clips), seats=seats))
        else:
            self.match = Match(seed=args.seed, sport_file=args.sport, teams_file=args.teams, matches=self.matches,
                               clips=library_arg(args.clips))
        self.user = UserInput(self.match, args.sensor)
        self.orbit_camera = getattr(self, "orbit_camera", None) or default_camera(self.match)
        self.broadcast = broadcast_camera(self.match)
        self.trail: list[np.ndarray] = []
        self.court = court_geometry(self.match)
        self.watching = self.session is not None and self.session.local_seat < 0   # a spectator: nobody to drive
        self.controlled = self.match.seats[self.session.local_seat] if self.session is not None and \
            not self.watching else self.match.user_player
        self.clock = FixedStepClock(self.match.engine.clock.tick_hz, self.match.engine.clock.max_frame_seconds,
                                    self.match.engine.clock.max_steps_per_frame)
        self.before = self.after = snapshot_of(self.match)
        self.started = time.monotonic()
        self.shown = False
        self.user_passes_seen, self.taken_tick = 0, -TAKEN_CUE_TICKS

    # -- simulation -----------------------------------------------------------------
    def advance(self, steps: int) -> None:
        """Run `steps` ticks, unless paused or before the first frame is shown (the first
        tick may compile kernels: the player sees the court meanwhile)."""
        for _ in range(0 if self.paused or not self.shown else steps):
            self.before = self.after
            self.user.pump(time.monotonic() - self.started)
            if self.session is None:
                self.match.step()
            else:
                self.session.advance(NO_END)
            self.after = snapshot_of(self.match)
            self.trail = (self.trail + [self.after["ball"]])[-TRAIL_TICKS:]
            self.broadcast.frame(framed_points(self.match), self.match.world.dt, WIDTH / HEIGHT)

    def close(self) -> None:
        """The sensor closed and, in a session, the others told this peer leaves."""
        self.user.close()
        if self.session is not None:
            self.session.leave()

    def push(self, channel: type[Input], **values) -> None:
        if self.watching:
            return   # a spectator's keys drive nobody
        self.match.inputs.push(channel, tick=self.match.world.tick, **values)

    # -- drawing --------------------------------------------------------------------
    def draw(self, fraction: float, timings: dict | None = None) -> None:
        """Draw the frame `fraction` of the way from the last tick to this one; `timings`, if
        given, gathers the seconds spent per part (geometry, gl_draw, plot, hud)."""
        spent = timings if timings is not None else {}
        clock = [time.perf_counter()]

        def lap(part: str) -> None:
            now = time.perf_counter()
            spent[part] = spent.get(part, 0.0) + now - clock[0]
            clock[0] = now

        self.shown = True
        gl = self.pyglet.gl
        gl.glClearColor(*SKY, 1.0)  # opaque, so screenshots are not transparent
        gl.glClear(gl.GL_COLOR_BUFFER_BIT | gl.GL_DEPTH_BUFFER_BIT)
        state = blend(self.before, self.after, fraction)
        view = self.camera.matrix(WIDTH / HEIGHT)
        scene = scene_geometry(self.match, state, self.court)
        trail = r3d.polyline(np.array(self.trail), np.array([1.0, 1.0, 1.0, 0.55])) if len(self.trail) > 1 else None
        lap("geometry")
        scene.draw(self.renderer, view)
        if trail is not None:
            self.renderer.draw(trail, view, lines=True, lit=False)
        if self.show_flight:
            self.renderer.draw(planned_flight(self.match), view, lines=True, lit=False)
        lap("gl_draw")
        if self.show_overlays:
            curves = user_curves(self.match)
            if curves is not None:
                tris, lines = plot_geometry(curves, self.match.spec.hit.height_threshold)
                pixels = r3d.orthographic(WIDTH, HEIGHT)
                self.renderer.draw(tris, pixels, lit=False, depth=False)
                self.renderer.draw(lines, pixels, lines=True, lit=False, depth=False)
            lap("plot")
            self.update_hud(curves)
            self.batch.draw()
            lap("hud")
        if self.panel:
            self.overlay.text = HELP if self.panel == "help" else CREDITS
            self.overlay.draw()

    def update_hud(self, curves: PlotCurves | None) -> None:
        m = self.match
        mine = sum(1 for p in m.passes if p["aim"] is not None and p["passer"] == self.controlled)
        if mine > self.user_passes_seen:   # a kick of the user's was just taken: the cue lights up
            self.user_passes_seen, self.taken_tick = mine, m.world.tick
        taken = m.world.tick - self.taken_tick < TAKEN_CUE_TICKS
        lines = hud_lines(m, HudState(controlled=self.controlled, kick_class=self.kick_class,
                                      kick_direction=self.kick_direction, paused=self.paused, debug=self.debug,
                                      watching=self.watching))
        if self.session is not None:
            from game.net import net_lines

            lines = lines + net_lines(self.session.report())
        for label, text in zip(self.lines, lines[:2] + [sensor_line(self.user)] + lines[2:]):
            label.text = text
        self.lines[3].color = TAKEN_COLOUR if taken else USER_COLOUR
        self.plot_label.text = f"your {curves.foot} foot: height with F_H, speed with F_S; S_B, S_H" if curves else ""
        axes = plot_labels(curves, m.spec.hit.height_threshold) if curves else []
        for k, label in enumerate(self.axis_labels):
            label.text, label.x, label.y = axes[k] if k < len(axes) else ("", 0, 0)

    # -- keys -----------------------------------------------------------------------
    def key(self, symbol: int) -> bool:
        """Act on a key; False means quit."""
        k = self.pyglet.window.key
        if symbol in (k.ESCAPE, k.Q):
            return False
        if self.session is not None and symbol in (k.SPACE, k.P, k.R):
            return True   # the others' match neither pauses nor restarts for one peer
        actions = {
            k.SPACE: lambda: setattr(self, "paused", not self.paused), k.P: lambda: setattr(self, "paused", not self.paused),
            k.R: self.restart, k.T: lambda: setattr(self, "show_flight", not self.show_flight),
            k.O: lambda: setattr(self, "show_overlays", not self.show_overlays),
            k.D: lambda: setattr(self, "debug", not self.debug),
            k.V: lambda: setattr(self, "follow", not self.follow),
            k.H: lambda: setattr(self, "panel", "" if self.panel == "help" else "help"),
            k.C: lambda: setattr(self, "panel", "" if self.panel == "credits" else "credits"),
            k.TAB: self.next_player, k.J: lambda: self.kick(0), k.L: lambda: self.kick(1),
            k._1: lambda: setattr(self, "kick_class", 0), k._2: lambda: setattr(self, "kick_class", 1),
            k._3: lambda: setattr(self, "kick_class", 2),
            k.BRACKETLEFT: lambda: self.turn_kick(-45.0), k.BRACKETRIGHT: lambda: self.turn_kick(45.0),
            k.LEFT: lambda: self.orbit(-10, 0), k.RIGHT: lambda: self.orbit(10, 0),
            k.UP: lambda: self.orbit(0, 5), k.DOWN: lambda: self.orbit(0, -5),
            k.PLUS: lambda: self.zoom(0.9), k.EQUAL: lambda: self.zoom(0.9),
            k.MINUS: lambda: self.zoom(1.1),
        }
        if symbol in actions:
            actions[symbol]()
        return True

    @property
    def camera(self) -> r3d.OrbitCamera:
        """The camera drawn through: the broadcast one, or the orbit one (V)."""
        return self.broadcast if self.follow else self.orbit_camera

    def orbit(self, d_yaw: float, d_pitch: float) -> None:
        """Orbit the orbit camera, switching to it."""
        self.follow = False
        self.orbit_camera.orbit(d_yaw, d_pitch)

    def zoom(self, factor: float) -> None:
        self.follow = False
        self.orbit_camera.zoom(factor)

    def kick(self, foot: int) -> None:
        self.push(KeyKick, foot=foot, direction=self.kick_direction, kick_class=self.kick_class)

    def turn_kick(self, degrees: float) -> None:
        self.kick_direction = float(wrap_degrees(self.kick_direction + degrees))

    def next_player(self) -> None:
        self.controlled = (self.controlled + 1) % len(self.match.players)
        self.push(Control, player=self.controlled)


def play(args) -> int:
    if (args.screenshot or args.frames) and not args.headless:
        raise UsageError("--screenshot and --frames need --headless")
    if args.frames:
        try:
            Path(args.frames).mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(f"--frames {args.frames}: cannot make the folder ({exc.strerror})") from None
    pyglet, window = _open_window(args.headless)
    game = Game(pyglet, args)
    if args.headless:
        return _headless(pyglet, window, game, args)

    @window.event
    def on_key_press(symbol, modifiers):
        if not game.key(symbol):
            window.close()

    @window.event
    def on_mouse_drag(x, y, dx, dy, buttons, modifiers):
        game.orbit(-dx * 0.3, -dy * 0.3)

    @window.event
    def on_mouse_scroll(x, y, scroll_x, scroll_y):
        game.zoom(0.9 ** scroll_y)

    window.on_draw = lambda: game.draw(game.clock.fraction)
    pyglet.clock.schedule(lambda dt: game.advance(game.clock.advance(dt)))
    try:
        pyglet.app.run(1 / 60)
    finally:
        game.close()
    return 0


def _save(pyglet, path) -> None:
    pyglet.image.get_buffer_manager().get_color_buffer().save(str(path))


def _headless(pyglet, window, game: Game, args) -> int:
    """Step the match `--ticks` times, drawing every `--every` ticks into --frames and the
    last one into --screenshot."""
    ticks = 1 if args.ticks is None else args.ticks
    every = args.every or 1
    game.shown = True  # headless: ticks run before the frame that is saved
    try:
        for tick in range(1, ticks + 1):
            game.advance(1)
            if args.frames and tick % every == 0:
                game.draw(1.0)
                _save(pyglet, Path(args.frames) / f"frame_{tick:06d}.png")
        game.draw(1.0)  # the state after the last tick
        if args.screenshot:
            _save(pyglet, args.screenshot)
    finally:
        window.close()
        game.close()
    return 0


@functools.cache
def _still_view():
    """A headless window and its renderer, opened once per process for still frames."""
    pyglet, window = _open_window(True)
    return pyglet, window, r3d.Renderer()


def still_frame(match: Match, path: str | Path, shrink: int = 4) -> None:
    """The match as it stands, seen by the broadcast camera framed on it at once, without the
    HUD, as a PNG `shrink` times smaller than the window (each pixel the mean of shrink x
    shrink, which smooths the edges): `generate`'s thumbnail."""
    from matplotlib.image import imsave

    pyglet, window, renderer = _still_view()
    window.switch_to()
    gl = pyglet.gl
    gl.glClearColor(*SKY, 1.0)
    gl.glClear(gl.GL_COLOR_BUFFER_BIT | gl.GL_DEPTH_BUFFER_BIT)
    scene_geometry(match, snapshot_of(match), court_geometry(match)).draw(renderer, broadcast_camera(match).matrix(WIDTH / HEIGHT))
    gl.glFinish()
    data = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data().get_data("RGBA", WIDTH * 4)
    h, w = HEIGHT // shrink, WIDTH // shrink     # a ragged edge is cut off
    pixels = np.frombuffer(data, np.uint8).reshape(HEIGHT, WIDTH, 4)[::-1][:h * shrink, :w * shrink, :3]
    small = pixels.astype(np.float64).reshape(h, shrink, w, shrink, 3).mean(axis=(1, 3))
    # no Software entry: the file's bytes depend on the pixels alone
    no_software: dict = {"Software": None}
    imsave(path, np.rint(small).astype(np.uint8), format="png", metadata=no_software)
