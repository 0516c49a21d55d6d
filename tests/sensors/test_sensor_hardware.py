"""Real devices, opt-in: `./run test --hardware` with a device attached. Without the flag
these tests are deselected (never counted as passed or skipped)."""

import time

import pytest

from engine.sensors.spec import open_source, parse_spec
from game.config import load_sensors
from game.recording import list_sensors

pytestmark = pytest.mark.hardware
LISTEN_SECONDS = 3.0


def connected_hid_specs() -> list[str]:
    return sorted({d["sensor"] for d in list_sensors()["hid"] if d["sensor"]})


@pytest.mark.parametrize("spec", connected_hid_specs() or ["(no HID pad or Joy-Con attached)"])
def test_an_attached_pad_streams_imu_samples(spec):
    if spec.startswith("("):
        pytest.fail("--hardware was given but no Joy-Con, DualShock or DualSense enumerates")
    config = load_sensors()
    source = open_source(parse_spec(spec, {}, 0), config.source)
    start = time.monotonic()
    samples = []
    while time.monotonic() - start < LISTEN_SECONDS:
        samples += source.poll(time.monotonic() - start)
    source.close()
    assert source.status.frames > 0, source.status.as_dict()
    assert all(abs(s.accel).max() < 20 for s in samples)
