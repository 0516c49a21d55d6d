import pytest

from game.config import DATA_DIR, DataError, load_engine
from tests.support import motions_variant

GOOD = """
[clock]
tick_hz = 120
max_frame_seconds = 0.25
max_steps_per_frame = 8

[cores]
parallel_rows = 48
beside_rows = 300
chunk_of_left = 4
least_chunk_rows = 64
handoff_seconds = 0.0002

[plan]
kicks_per_tick = 6

[camera]
yaw = 0.0
pitch = 16.0
fov = 45.0
margin = 1.0
min_distance = 4.5
max_distance = 5.8
follow_seconds = 0.35

[generate]
thumbnail_shrink = 4
ray_retries = 3
ray_connect_seconds = 5.0
"""


def write(tmp_path, text):
    p = tmp_path / "engine.toml"
    p.write_text(text)
    return p


def test_shipped_engine_file_loads(tmp_path):
    config = load_engine()
    assert config.clock.tick_hz == 120 and config.camera.min_distance <= config.camera.max_distance
    assert load_engine(write(tmp_path, GOOD)).camera.max_distance == 5.8
    assert load_engine(write(tmp_path, GOOD)).generate.thumbnail_shrink == 4
    assert load_engine(write(tmp_path, GOOD)).cores.parallel_rows == 48
    assert load_engine(write(tmp_path, GOOD)).plan.kicks_per_tick == 6


@pytest.mark.parametrize("change, message", [
    (("tick_hz = 120", "tick_hz = 0"), "clock.tick_hz: expected a number in [1"),
    (("max_steps_per_frame = 8", "max_steps_per_frame = 2.5"), "clock.max_steps_per_frame: expected an integer"),
    (("max_frame_seconds = 0.25", "max_frame_seconds = 0"), "clock.max_frame_seconds: expected a number in (0"),
    (("tick_hz = 120", "tick_hz = \"fast\""), "clock.tick_hz: expected a number"),
    (("tick_hz = 120\n", ""), "clock.tick_hz: missing"),
    (("max_steps_per_frame = 8", "max_steps_per_frame = 8\nwobble = 2"), "clock.wobble: unknown key"),
    (("[clock]", "[clock"), "not valid TOML"),
    (("min_distance = 4.5", "min_distance = 8.0"), "camera.max_distance: expected at least min_distance (8)"),
    (("pitch = 16.0", "pitch = 95.0"), "camera.pitch: expected a number in [1"),
    (("parallel_rows = 48", "parallel_rows = 0"), "cores.parallel_rows: expected an integer in [1"),
    (("kicks_per_tick = 6", "kicks_per_tick = -1"), "plan.kicks_per_tick: expected an integer in [1"),
    (("follow_seconds = 0.35\n", ""), "camera.follow_seconds: missing"),
    (("thumbnail_shrink = 4", "thumbnail_shrink = 0"), "generate.thumbnail_shrink: expected an integer in [1"),
    (("ray_retries = 3", "ray_retries = -1"), "generate.ray_retries: expected an integer in [0"),
    (("ray_connect_seconds = 5.0", "ray_connect_seconds = 0"), "generate.ray_connect_seconds: expected a number in (0"),
])
def test_bad_values_name_file_and_key(tmp_path, change, message):
    path = write(tmp_path, GOOD.replace(*change))
    with pytest.raises(DataError) as info:
        load_engine(path)
    assert str(path) in str(info.value)
    assert message in str(info.value)


MOTIONS = DATA_DIR / "motions" / "footvolley.toml"




@pytest.mark.parametrize("old, new, message", [
    ("speed_smoothing_frames = 3", "speed_smoothing_frames = 4", "analysis.speed_smoothing_frames: expected an odd"),
    ('file = "../mocap/10_01.bvh"', 'file = "../mocap/10_99.bvh"', "clips[0].file: no such file"),
    ('file = "../mocap/10_01.bvh"', 'file = "../mocap/' + "}" * 400 + '.bvh"', "clips[0].file: no such file"),
    ("frames = [1, 801]", "frames = [801, 1]", "clips[0].frames: expected [first, last]"),
    ('from = "10_02"', 'from = "10_77"', "derived[0].from: no clip named '10_77'"),
    ("frames = [290, 420]", "frames = [290, 9000]", "derived[0].frames: expected a range inside 10_02's"),
    ("max_speed = 8.0", "max_speed = 80.0", "classes: max_speed must rise"),
    ("window_frames = 12", "window_frames = 48", "min_link_frames (24) must be at least transitions.window_frames (48)"),
    ("velocity_weight = 0.1", "velocity_weight = -1", "transitions.velocity_weight: expected a number in [0"),
    ('feature_bones = ["Hips"', 'feature_bones = [3, "Hips"', "skeleton.feature_bones: expected a list of names"),
    ("speed = 0.5", "speed = 1.5", "derived[0].speed: expected a number in (0.05, 1.0]"),
])
def test_bad_motion_files_name_file_and_key(tmp_path, old, new, message):
    from game.config import load_motions

    path = motions_variant(tmp_path, old, new)
    with pytest.raises(DataError) as info:
        load_motions(path)
    assert str(path) in str(info.value) and message in str(info.value)


def test_shipped_motion_file_loads():
    from game.config import load_motions

    spec = load_motions()
    assert [c for c in spec.classes][0][0] == "toss" and len(spec.directions) == 8


SENSORS = DATA_DIR / "sensors.toml"


def test_shipped_sensor_file_loads():
    from game.config import load_sensors

    config = load_sensors()
    assert config.source.joycon_acc_range_g == 16 and config.strapped_foot in ("left", "right")
    assert config.body.estimator.min_swing_seconds < config.body.estimator.max_swing_seconds


@pytest.mark.parametrize("old, new, message", [
    ("acc_range_g = 16", "acc_range_g = 12", "joycon.acc_range_g: expected one of 2, 4, 8, 16"),
    ("forward_axis = [1.0, 0.0, 0.0]", "forward_axis = [0.0, 0.0, 0.0]", "imu.forward_axis: expected a non-zero axis"),
    ('strapped_foot = "right"', 'strapped_foot = "middle"', 'imu.strapped_foot: expected "left" or "right"'),
    ("min_swing_seconds = 0.15", "min_swing_seconds = 2.0", "estimator.min_swing_seconds: expected less than"),
    ("skf1_port = 39600", "skf1_port = 70000", "udp.skf1_port: expected an integer in [0, 65535]"),
    ("tracker_cores = 1", "tracker_cores = 2", "camera.tracker_cores: expected an integer in [0, 1]"),
    ("check_seconds = 0.25", "check_seconds = 0", "camera.check_seconds: expected a number in (0, 10]"),
    ("stall_seconds = 0.5", "stall_seconds = 0.5\nstal_seconds = 1", "connection.stal_seconds: unknown key"),
])
def test_bad_sensor_files_name_file_and_key(tmp_path, old, new, message):
    from game.config import load_sensors

    text = SENSORS.read_text()
    assert old in text, old
    path = tmp_path / "sensors.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(DataError) as info:
        load_sensors(path)
    assert str(path) in str(info.value) and message in str(info.value)
