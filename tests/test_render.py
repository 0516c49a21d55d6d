"""Real rendering through pyglet's headless EGL: pixel probes at projected positions."""

import numpy as np
import pytest

from conftest import run_cli

pytestmark = pytest.mark.gl


def read_png(path) -> np.ndarray:
    import pyglet.image

    image = pyglet.image.load(str(path))
    raw = image.get_image_data().get_data("RGB", image.width * 3)
    return np.frombuffer(raw, np.uint8).reshape(image.height, image.width, 3)  # row 0 = bottom


def test_headless_screenshot_shows_the_ball_and_players_where_the_simulation_puts_them(tmp_path):
    from game.match import DEFAULT_USER_MOTION, Match
    from game.play import BALL_COLOUR, HEIGHT, TEAM_COLOURS, WIDTH, snapshot_of, to_screen
    from game.user_motion import load_user_motion

    shot = tmp_path / "shot.png"
    r = run_cli("play", "--headless", "--ticks", 240, "--seed", 4, "--screenshot", shot)
    assert r.returncode == 0, r.stderr
    pixels = read_png(shot).astype(int)
    assert pixels.shape == (HEIGHT, WIDTH, 3)

    match = Match(seed=4)  # the same run in this process gives the positions to probe
    load_user_motion(match.inputs, DEFAULT_USER_MOTION, match.spec, 1.0 / match.world.dt)
    match.run(240)
    state = snapshot_of(match)

    def near(point, colour, radius=2):
        x, y = np.round(to_screen(point)[0]).astype(int)
        patch = pixels[y - radius:y + radius + 1, x - radius:x + radius + 1].reshape(-1, 3)
        return np.abs(patch - np.array(colour)).sum(axis=1).min() < 60

    assert near(state["ball"], BALL_COLOUR)
    head = match.db.joint_names.index("Head")
    for joints, team in zip(state["joints"], state["teams"]):
        assert near(joints[head], TEAM_COLOURS[team])  # every player's head is drawn in its team colour
    background = pixels[HEIGHT - 100, 20]  # left of the court, below the HUD lines
    assert background.max() < 40  # and the rest is the dark background


def test_play_without_display_names_the_flag():
    import os

    env_backup = {k: os.environ.pop(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "PYGLET_HEADLESS") if k in os.environ}
    try:
        r = run_cli("play", "--ticks", 1)
    finally:
        os.environ.update(env_backup)
    assert r.returncode == 2
    assert "--headless" in r.stderr
