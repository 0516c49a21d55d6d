"""Real rendering through pyglet's headless EGL: pixel probes at projected positions."""

import numpy as np
import pytest

from components.players import DrawnPose
from tests.support import run_cli

pytestmark = pytest.mark.gl
TICKS = 240


def read_png(path) -> np.ndarray:
    import pyglet.image

    image = pyglet.image.load(str(path))
    raw = image.get_image_data().get_data("RGB", image.width * 3)
    return np.frombuffer(raw, np.uint8).reshape(image.height, image.width, 3)  # row 0 = bottom


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    from game.match import DEFAULT_USER_MOTION, Match
    from game.play import HEIGHT, WIDTH, default_camera, snapshot_of
    from game.user_motion import load_user_motion

    shot = tmp_path_factory.mktemp("render") / "shot.png"
    r = run_cli("play", "--headless", "--ticks", TICKS, "--seed", 4, "--camera", "orbit", "--screenshot", shot)
    assert r.returncode == 0, r.stderr
    pixels = read_png(shot).astype(int)
    assert pixels.shape == (HEIGHT, WIDTH, 3)
    match = Match(seed=4)  # the same run in this process gives the positions to probe
    load_user_motion(match.inputs, DEFAULT_USER_MOTION, match.spec, 1.0 / match.world.dt)
    match.run(TICKS)
    return pixels, match, snapshot_of(match), default_camera(match)


def patch(pixels, camera, point, radius=2):
    from game.play import HEIGHT, WIDTH

    x, y = np.round(camera.project(point, WIDTH, HEIGHT)[0]).astype(int)
    return pixels[y - radius:y + radius + 1, x - radius:x + radius + 1].reshape(-1, 3)


def test_the_ball_and_every_player_are_drawn_where_the_simulation_puts_them(rendered):
    from game.play import BALL_COLOUR

    pixels, match, state, camera = rendered
    ball = patch(pixels, camera, state["ball"])
    assert (np.abs(ball - np.array(BALL_COLOUR)).sum(axis=1) < 90).any()        # white, lit
    pelvis = match.db.joint_names.index("Hips")
    for joints, team in zip(state["joints"], state["teams"]):
        colour = np.array(match.teams.teams[team].colour)
        body = patch(pixels, camera, joints[pelvis], 3)
        dominant = int(np.argmax(colour))                                         # shading keeps the hue
        assert (body.argmax(axis=1) == dominant).any() and (body[:, dominant] > 60).any()


def test_the_court_net_and_background(rendered):
    from game.play import HEIGHT, SKY

    pixels, match, state, camera = rendered
    court = match.sport.court
    free = np.array([match.sport.physics.net_x - court.length / 2 + 0.6, 0.0, court.width / 2 - 0.6])
    surface = patch(pixels, camera, free).mean(axis=0)
    assert np.abs(surface - np.array(court.surface)).max() < 40                    # the sand, lit from above
    post = patch(pixels, camera, [match.sport.physics.net_x, 1.0, court.width / 2 + 0.3], 1)
    assert post.max() < 90                                                         # a dark net post
    sky = pixels[HEIGHT - 140, 640]
    assert np.abs(sky - np.array(SKY) * 255).max() < 8


def test_headless_frames_every_k_into_a_folder_it_makes(tmp_path):
    folder = tmp_path / "shots" / "rally"                       # neither exists yet
    out = run_cli("play", "--headless", "--ticks", 30, "--frames", folder, "--every", 10)
    assert out.returncode == 0, out.stderr
    assert sorted(p.name for p in folder.iterdir()) == ["frame_000010.png", "frame_000020.png", "frame_000030.png"]
    blocked = tmp_path / "a_file"
    blocked.write_text("")
    out = run_cli("play", "--headless", "--ticks", 1, "--frames", blocked / "sub")
    assert out.returncode == 2 and f"--frames {blocked / 'sub'}: cannot make the folder" in out.stderr


def test_play_without_display_names_the_flag():
    import os

    env_backup = {k: os.environ.pop(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "PYGLET_HEADLESS") if k in os.environ}
    try:
        r = run_cli("play", "--ticks", 1)
    finally:
        os.environ.update(env_backup)
    assert r.returncode == 2
    assert "--headless" in r.stderr


def test_keys_drive_the_game_through_its_input_queue():
    import argparse

    import pyglet

    from components.user import UserStream
    from game.play import Game, _open_window

    pyglet_mod, window = _open_window(True)
    key = pyglet.window.key
    args = argparse.Namespace(seed=0, sport=None, teams=None, sensor=None, camera="broadcast", clips=None)
    try:
        game = Game(pyglet_mod, args)
        game.advance(5)
        assert game.match.world.tick == 0                           # nothing runs before the first frame
        game.draw(1.0)
        game.advance(5)
        assert game.match.world.tick == 5
        game.key(key.SPACE)
        game.advance(5)
        assert game.match.world.tick == 5 and game.paused           # paused: no ticks
        game.key(key.P)
        game.key(key._3)
        game.key(key.BRACKETRIGHT)
        game.key(key.L)                                             # right foot, attack, +45 degrees
        game.advance(1)
        kick = game.match.user_kicks[-1]
        assert kick["foot"] == "right" and kick["direction"] == 45.0 and kick["start_tick"] == -1
        game.key(key.TAB)
        game.advance(1)
        w = game.match.world
        assert [e for e in game.match.players if w.has(e, UserStream)] == [game.match.players[1]]
        assert game.camera is game.broadcast                         # the broadcast camera first ...
        yaw = game.orbit_camera.yaw
        game.key(key.LEFT)                                          # ... the orbit camera on an orbit key ...
        assert game.camera is game.orbit_camera and game.camera.yaw == pytest.approx((yaw - 10) % 360)
        game.key(key.V)
        assert game.camera is game.broadcast                         # ... and back with V
        for k in (key.T, key.H):
            game.key(k)
        game.draw(0.5)                                              # the flight, the help panel
        assert game.show_flight and game.panel == "help"
        game.key(key.R)
        assert game.match.world.tick == 0 and game.match.user_kicks == [] and not game.shown
        assert game.key(key.ESCAPE) is False
    finally:
        window.close()


def test_the_hud_speaks_in_words_and_keeps_clip_ids_for_the_debug_overlay():
    """A typed attack aimed +90 degrees: before its touch it waits, after it the HUD says
    where it went, by name; clip ids, D_m and ticks appear only with debug on."""
    from components.user import KeyKick
    from game.match import Match
    from game.play import HudState, hud_lines

    match = Match(seed=1)
    attack = match.db.class_names.index("attack")
    hud = HudState(controlled=match.user_player, kick_class=attack, kick_direction=90.0, paused=False, debug=False)
    assert hud_lines(match, hud)[2] == "Kick in front of the sensor, or press J / L"
    match.inputs.push(KeyKick, tick=0, foot=0, direction=90.0, kick_class=attack)
    match.step()                                              # the serve takes the kick at once
    (served,) = match.passes
    words, debug = hud_lines(match, hud), hud_lines(match, HudState(**{**hud.__dict__, "debug": True}))
    assert words[2] == f"Your left-foot attack -> {match.names[served['receiver']]}"
    assert "tick" not in words[0] and f"tick {match.world.tick}" in debug[0]
    clips = set(match.db.clip_names)
    assert not any(c in line for line in words for c in clips)
    assert served["clip"] in debug[2] and "aim +90 deg" in debug[2]
    match.inputs.push(KeyKick, tick=1, foot=1, direction=0.0, kick_class=attack)
    match.step()
    assert hud_lines(match, hud)[2].startswith("Your right-foot attack (") and "waits for your next touch" in \
        hud_lines(match, hud)[2]
    other = HudState(**{**hud.__dict__, "controlled": served["receiver"]})   # another peer's view of the same match
    assert hud_lines(match, other)[2] == "Kick in front of the sensor, or press J / L"
    assert hud_lines(match, HudState(**{**hud.__dict__, "watching": True}))[1:] == ["You watch.   H: help", ""]


def test_the_broadcast_camera_shows_the_player_about_to_touch_the_ball_tall_enough_to_read():
    """Mid-rally, headless: the receiver of the pass in the air is at least 150 px tall at
    1280x720 (the orbit camera showed players about 60 px tall), and drawn where it is."""
    import argparse

    from game.play import HEIGHT, WIDTH, Game, _open_window

    pyglet_mod, window = _open_window(True)
    try:
        game = Game(pyglet_mod, argparse.Namespace(seed=4, sport=None, teams=None, sensor=None, camera="broadcast", clips=None))
        game.draw(1.0)
        w = game.match.world
        while not (game.match.passes and w.tick > game.match.passes[-1]["launch_tick"] + 30):
            game.advance(1)
        game.draw(1.0)
        buffer = pyglet_mod.image.get_buffer_manager().get_color_buffer().get_image_data()
        pixels = np.frombuffer(buffer.get_data("RGB", WIDTH * 3), np.uint8).reshape(HEIGHT, WIDTH, 3).astype(int)
        last, names = game.match.passes[-1], game.match.db.joint_names
        for number in (last["receiver"],):
            joints = w.get(game.match.players[number], DrawnPose.joints)[:len(names)]
            ys = game.camera.project(joints, WIDTH, HEIGHT)[:, 1]
            assert ys.max() - ys.min() >= 150, (number, ys.max() - ys.min())
            team = game.match.sport.players[number].team
            colour = np.array(game.match.teams.teams[team].colour)
            body = patch(pixels, game.camera, joints[names.index("Spine1")], 3)
            assert (body.argmax(axis=1) == int(np.argmax(colour))).any()      # the body is drawn there
    finally:
        window.close()


def test_the_live_plot_names_its_axes_units_and_threshold():
    from game.play import PlotCurves, plot_labels

    curves = PlotCurves(foot="right", height=np.linspace(0.0, 0.6, 240), speed=np.linspace(0.0, 14.0, 240))
    labels = {text: (x, y) for text, x, y in plot_labels(curves, 0.2)}
    assert {"1.0 m", "threshold 0.20 m", "14 m/s", "0 m/s", "-2 s", "now"} == set(labels)
    assert labels["14 m/s"][1] < labels["threshold 0.20 m"][1] < labels["1.0 m"][1]   # the threshold over the speed
    assert labels["0 m/s"][1] < labels["14 m/s"][1]


def test_a_capsule_is_every_point_within_its_radius_of_its_bone_and_shaded_from_above():
    from engine.render import renderer as r3d
    from game.play import HEIGHT, WIDTH, _open_window

    pyglet, window = _open_window(True)
    try:
        renderer = r3d.Renderer()
        gl = pyglet.gl
        gl.glClearColor(0.0, 0.0, 0.0, 1.0)
        gl.glClear(gl.GL_COLOR_BUFFER_BIT | gl.GL_DEPTH_BUFFER_BIT)
        view = r3d.orthographic(WIDTH, HEIGHT)          # pixels, seen along -z
        view[2, 2] = -1.0 / 500.0                        # room for the capsules' depth
        a = np.array([[340.0, 360.0, 0.0], [1100.0, 200.0, 0.0]])
        b = np.array([[940.0, 360.0, 0.0], [1100.0, 200.0, 0.0]])   # the second: a == b, a sphere
        radius = np.array([80.0, 60.0])
        renderer.draw_capsules(r3d.capsules(a, b, radius, np.array([1.0, 1.0, 1.0, 1.0])), view)
        gl.glFinish()
        data = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data().get_data("RGBA", WIDTH * 4)
    finally:
        window.close()
    grey = np.frombuffer(data, np.uint8).reshape(HEIGHT, WIDTH, 4)[..., :3].mean(axis=2)   # row 0 = bottom
    y, x = np.mgrid[0:HEIGHT, 0:WIDTH] + 0.5
    pixels = np.stack([x, y], axis=-1)
    outside = np.full((HEIGHT, WIDTH), np.inf)
    for k in range(2):                                   # each pixel's distance from the capsule's surface
        p, q = a[k, :2], b[k, :2]
        along = np.clip(((pixels - p) @ (q - p)) / max(float((q - p) @ (q - p)), 1e-9), 0.0, 1.0)
        gap = np.linalg.norm(pixels - (p + along[..., None] * (q - p)), axis=-1) - radius[k]
        outside = np.minimum(outside, gap)
    lit = grey > 20
    # the tessellation (10 segments round, 3 rings a cap) cuts at most r (1 - cos 18 deg cos 15 deg)
    # = 0.082 r inside the true surface: 6.5 px of a radius of 80
    assert lit[outside < -7].all() and not lit[outside > 1.5].any()
    assert lit[outside < 0].mean() > 0.9                  # and most of it is covered (the rest: the facets)
    top, bottom = grey[360 + 70, 640], grey[360 - 70, 640]
    assert top > bottom + 40                               # lit from above
    # its front is drawn, not its inside: facing the viewer (+z) it is shaded 0.45 + 0.55 (light . z)
    light = np.array([0.35, 0.85, 0.4]) / np.linalg.norm([0.35, 0.85, 0.4])
    assert grey[360, 640] == pytest.approx(255 * (0.45 + 0.55 * light[2]), abs=6)
