import pytest

from game.config import DataError, load_engine

GOOD = """
[clock]
tick_hz = 120
max_frame_seconds = 0.25
max_steps_per_frame = 8
[demo]
spawn_every_ticks = 30
lifetime_ticks = 600
launch_speed = 6.0
gravity = 9.8
restitution = 0.7
"""


def write(tmp_path, text):
    p = tmp_path / "engine.toml"
    p.write_text(text)
    return p


def test_shipped_engine_file_loads():
    config = load_engine()
    assert config.clock.tick_hz == 120


@pytest.mark.parametrize("change, message", [
    (("tick_hz = 120", "tick_hz = 0"), "clock.tick_hz: expected a number in [1"),
    (("max_steps_per_frame = 8", "max_steps_per_frame = 2.5"), "clock.max_steps_per_frame: expected an integer"),
    (("restitution = 0.7", "restitution = 1.5"), "demo.restitution: expected a number in [0"),
    (("gravity = 9.8", "gravity = \"down\""), "demo.gravity: expected a number"),
    (("gravity = 9.8\n", ""), "demo.gravity: missing"),
    (("restitution = 0.7", "restitution = 0.7\nbounciness = 2"), "demo.bounciness: unknown key"),
    (("[demo]", "[demo"), "not valid TOML"),
])
def test_bad_values_name_file_and_key(tmp_path, change, message):
    path = write(tmp_path, GOOD.replace(*change))
    with pytest.raises(DataError) as info:
        load_engine(path)
    assert str(path) in str(info.value)
    assert message in str(info.value)
