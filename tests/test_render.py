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


def test_headless_screenshot_shows_movers_where_the_simulation_puts_them(tmp_path):
    from game.play import HEIGHT, WIDTH, mover_points, to_screen
    from game.session import Session

    shot = tmp_path / "shot.png"
    r = run_cli("play", "--headless", "--ticks", 100, "--seed", 4, "--screenshot", shot)
    assert r.returncode == 0, r.stderr
    pixels = read_png(shot)
    assert pixels.shape == (HEIGHT, WIDTH, 3)

    session = Session(seed=4)
    session.run(100)
    _, points = mover_points(session)
    screen = to_screen(points)
    visible = [(x, y) for x, y in screen if 10 < x < WIDTH - 10 and 10 < y < HEIGHT - 40]
    assert len(visible) >= 2
    for x, y in visible:
        r_, g, b = pixels[int(round(y)), int(round(x))]
        assert r_ > 200 and g > 160 and b < 120, (x, y, (r_, g, b))  # the mover's yellow
    # Background far from any mover and from the floor line stays dark.
    far = [(40, 400), (1240, 650)]
    for x, y in far:
        if min(np.hypot(sx - x, sy - y) for sx, sy in screen) > 20:
            assert pixels[y, x].max() < 40


def test_play_without_display_names_the_flag():
    import os

    env_backup = {k: os.environ.pop(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "PYGLET_HEADLESS") if k in os.environ}
    try:
        r = run_cli("play", "--ticks", 1)
    finally:
        os.environ.update(env_backup)
    assert r.returncode == 2
    assert "--headless" in r.stderr
