"""Sensor transports and sources against real pyserial ports (a pty pair with a fake
firmware thread, loop://, socket://), real UDP sockets on 127.0.0.1, scripted HID devices
with hidapi's methods, and the real `hid` / `hidraw` modules with no device present."""

import socket
import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.sensors import dualshock, joycon, skeleton
from engine.sensors.framing import cobs_encode
from engine.sensors.imu import encode_imf1, format_mpu6050_line
from engine.sensors.sources import ImuSerialSource, SequenceGaps, SkeletonSample, SkeletonSource
from engine.sensors.spec import SensorSpecError, open_source, parse_spec
from engine.sensors.transports import HidTransport, SerialTransport, TransportError, UdpTransport
from game.config import load_sensors
from tests.support.devices import DS4_CAL, JOYCON_CAL, FakeClock, FakeDualShock, FakeJoyCon, Firmware, hid_info

SETTINGS = load_sensors().source
GUARD_SECONDS = 10.0  # a broken transport fails the test instead of hanging it


def kinect_frame(seq: int) -> skeleton.SkeletonFrame:
    n = skeleton.LAYOUTS[skeleton.KINECT_V2].joints
    pos = np.zeros((n, 3))
    pos[:, 1] = 1.0
    pos[0] = [0.0, 0.9 + seq * 0.001, 2.5]
    pos[19] = [-0.1, 0.05, 2.5 - seq * 0.01]
    return skeleton.SkeletonFrame(skeleton.KINECT_V2, skeleton.NATIVE, 0, seq, 1_000_000 + seq * 33_333,
                                  np.arange(n), pos, np.full(n, 2, np.uint8))


def poll_until(source, count: int, start: float = 0.0, step: float = 0.001) -> list:
    """Poll (the source's clock advancing by `step` per poll) until `count` samples came."""
    out, now, guard = [], start, time.monotonic() + GUARD_SECONDS
    while len(out) < count and time.monotonic() < guard:
        out += source.poll(now)
        now += step
    return out


def split(data: bytes, rng) -> list[bytes]:
    cuts = sorted(rng.choice(np.arange(1, len(data)), size=min(40, len(data) - 1), replace=False))
    return [data[a:b] for a, b in zip([0] + cuts, cuts + [len(data)])]


def test_pty_firmware_skf1_with_garbage_splits_and_crc_errors(pty_pair):
    master, port = pty_pair
    rng = np.random.default_rng(7)
    wire, good, corrupted = bytearray(b"Kinect bridge v1.2 ready\r\n" + rng.integers(0, 256, 300).astype(np.uint8).tobytes()), [], []
    for seq in range(40):
        payload = bytearray(skeleton.encode(kinect_frame(seq)))
        if seq % 7 == 3:
            payload[40] ^= 0x10              # a bit flip: the CRC must catch it
            corrupted.append(seq)
        else:
            good.append(seq)
        wire += b"\x00" + cobs_encode(bytes(payload)) + b"\x00"
        if seq == 20:
            wire += rng.integers(1, 256, 50).astype(np.uint8).tobytes()   # noise without a delimiter
    source = SkeletonSource("skf1-serial:pty", SerialTransport(port, 115200), SETTINGS)
    assert source.poll(0.0) == [] and source.status.connected
    Firmware(master, split(bytes(wire), rng)).start()
    samples = poll_until(source, len(good), 0.001)
    assert len(samples) == len(good)
    assert all(isinstance(s, SkeletonSample) and not s.levelled for s in samples)
    assert [round((s.t - 1.0) / 0.033333) for s in samples] == good
    assert np.allclose([s.joints[4, 2] for s in samples], [2.5 - q * 0.01 for q in good], atol=1e-3)
    assert source.status.drops["SKF1: CRC mismatch"] >= len(corrupted)
    assert source.status.frames == len(good)


def test_pty_poisoned_frames_among_good_ones_are_dropped_by_reason(pty_pair):
    """Over a real pyserial port: CRC-valid frames that lie about their joint count, among
    good ones. The stream goes on; each drop is counted under its reason; the frames that
    never came as good ones are counted lost from the sequence numbers."""
    import struct

    from engine.sensors.framing import crc16_ccitt

    master, port = pty_pair
    rng = np.random.default_rng(11)
    custom = skeleton.SkeletonFrame(skeleton.CUSTOM, skeleton.NATIVE, 0, 0, 10, np.arange(4), np.zeros((4, 3)), None)
    liar = bytearray(skeleton.encode(custom)[:-2])
    struct.pack_into("<H", liar, 10, 200)                  # 200 joints declared in a frame that carries 4
    liar = bytes(liar) + struct.pack("<H", crc16_ccitt(bytes(liar)))
    wire, good = bytearray(), []
    for seq in range(30):
        if seq % 10 == 5:
            wire += b"\x00" + cobs_encode(liar) + b"\x00"
        else:
            wire += b"\x00" + cobs_encode(skeleton.encode(kinect_frame(seq))) + b"\x00"
            good.append(seq)
    source = SkeletonSource("skf1-serial:pty", SerialTransport(port, 115200), SETTINGS)
    assert source.poll(0.0) == [] and source.status.connected
    Firmware(master, split(bytes(wire), rng)).start()
    samples = poll_until(source, len(good), 0.001)
    assert [round((s.t - 1.0) / 0.033333) for s in samples] == good
    reasons = {r: n for r, n in source.status.drops.items() if "custom joint ids declared" in r}
    assert sum(reasons.values()) == 3 and source.status.connected
    assert source.status.lost == 3                          # seq 5, 15 and 25 never came as frames


def test_pty_text_twin_with_banner_lines(pty_pair):
    master, port = pty_pair
    lines = [b"# SKF1 text bridge\r\n"] + [skeleton.encode_text(kinect_frame(q)) for q in range(12)]
    lines[5] = lines[5].replace(b",", b";", 1)          # checksum no longer matches
    source = SkeletonSource("skf1-serial:pty", SerialTransport(port, 115200), SETTINGS)
    source.poll(0.0)
    Firmware(master, lines).start()
    samples = poll_until(source, 11, 0.001)
    assert len(samples) == 11
    assert source.status.drops["SKF1 text: checksum mismatch"] == 1


def test_loop_url_imu_serial_binary_and_text():
    source = ImuSerialSource("imu-serial:loop", SerialTransport("loop://", 115200), SETTINGS)
    source.poll(0.0)
    raw = np.array([[2048, 0, 0, 0, 0, 1640]] * 4)
    frames = [encode_imf1(1, q, q * 20_000, 2048, 164, raw) for q in range(5)]
    source.transport.write(b"\x00" + b"".join(cobs_encode(f) + b"\x00" for f in frames))  # after the echoed wake-up byte
    got = poll_until(source, 5, 0.001)
    assert len(got) == 5 and np.allclose(got[0].gyro[:, 2], 10.0)
    text = ImuSerialSource("imu-serial:loop", SerialTransport("loop://", 115200), SETTINGS)
    text.poll(0.0)
    text.transport.write(b"Initializing I2C devices...\r\nTesting device connections...\r\n"
                         + b"".join(format_mpu6050_line([2048, 0, 0, 0, 0, 16]) for _ in range(3)))
    lines = poll_until(text, 3, 0.001)
    assert len(lines) == 3 and np.allclose(lines[0].accel, [[1.0, 0.0, 0.0]])
    assert np.allclose(np.diff([s.t[0] for s in lines]), 1 / SETTINGS.mpu_rate_hz)  # lines carry no time
    assert lines[0].gyro[0, 2] == pytest.approx(16 / 16.4)


def test_udp_datagrams_on_localhost():
    source = SkeletonSource("skf1-udp", UdpTransport("127.0.0.1", 0), SETTINGS)
    source.poll(0.0)
    address = source.transport.address
    out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for q in range(10):
        out.sendto(skeleton.encode(kinect_frame(q)), address)
    out.sendto(b"\x00garbage datagram", address)
    got = poll_until(source, 10, 0.001)
    assert len(got) == 10
    guard = time.monotonic() + GUARD_SECONDS
    while source.status.dropped == 0 and time.monotonic() < guard:
        assert source.poll(0.5) == []
    assert source.status.drops == {"SKF1: frame of 17 bytes is shorter than a header": 1}
    out.close()


class Bridge(threading.Thread):
    """A TCP body-tracker bridge reached as socket://: serves `frames` per connection once
    told to (pyserial's socket open flushes what arrived before it returned), hangs up after
    the first connection, and accepts again."""

    def __init__(self, frames: int):
        super().__init__(daemon=True)
        self.server = socket.socket()
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(2)
        self.frames = frames
        self.go = [threading.Event(), threading.Event()]
        self.accepted = [threading.Event(), threading.Event()]
        self.hung_up = threading.Event()

    def run(self):
        for connection in range(2):
            c, _ = self.server.accept()
            self.accepted[connection].set()
            self.go[connection].wait(GUARD_SECONDS)
            base = connection * 100
            c.sendall(b"".join(cobs_encode(skeleton.encode(kinect_frame(base + q))) + b"\x00"
                               for q in range(self.frames)))
            if connection == 0:
                c.close()
                self.hung_up.set()
            else:
                self.keep = c


def poll_until_connected(source, now: float, step: float = 0.001) -> float:
    guard = time.monotonic() + GUARD_SECONDS
    while not source.status.connected and time.monotonic() < guard:
        assert source.poll(now) == []
        now += step
    return now


def test_a_lost_device_is_reported_and_reconnects_by_itself():
    bridge = Bridge(5)
    bridge.start()
    port = bridge.server.getsockname()[1]
    source = SkeletonSource("skf1-serial:socket", SerialTransport(f"socket://127.0.0.1:{port}", 115200), SETTINGS)
    now = poll_until_connected(source, 0.0)
    bridge.go[0].set()
    assert len(poll_until(source, 5, now)) == 5, source.status.as_dict()
    assert bridge.hung_up.wait(GUARD_SECONDS)
    now, guard = 1.0, time.monotonic() + GUARD_SECONDS
    while source.status.connected and time.monotonic() < guard:
        assert source.poll(now) == []
        now += 0.001
    assert source.status.message.startswith("lost"), source.status.as_dict()
    assert source.poll(now + SETTINGS.reconnect_seconds / 2) == []      # waits before retrying
    now = poll_until_connected(source, now + SETTINGS.reconnect_seconds)
    bridge.go[1].set()
    again = poll_until(source, 5, now)
    assert len(again) == 5 and source.status.connected and source.status.reconnects == 1, source.status.as_dict()


def test_record_goes_on_through_a_lost_device(tmp_path):
    """`record` over a bridge that hangs up: the source reconnects by itself, as in a match,
    and the capture holds the frames of both connections."""
    from engine.sensors.capture import read_capture
    from game.recording import record

    bridge = Bridge(5)
    bridge.start()
    port = bridge.server.getsockname()[1]
    fake = {"now": 0.0}
    guard = time.monotonic() + GUARD_SECONDS

    def sleep(seconds):  # the recorder's clock runs fast; the bridge gets real moments to send
        time.sleep(0.0005)
        fake["now"] += 0.01 if time.monotonic() < guard else 1e6  # past the guard: record stops
        # The recorder sleeps only after a poll, so a connection the bridge has accepted by
        # then is one pyserial's open has finished with (its open flushes what came before).
        for connection in range(2):
            if bridge.accepted[connection].is_set():
                bridge.go[connection].set()

    out = tmp_path / "through.fvcap"
    summary = record(f"skf1-serial:socket://127.0.0.1:{port}", str(out), 1e5, 10, clock=lambda: fake["now"],
                     sleep=sleep)
    assert summary["frames"] == 10 and summary["reconnects"] == 1 and summary["connected"], summary
    _, chunks = read_capture(out)
    assert sum(c.data.count(b"\x00") for c in chunks) >= 10   # every frame of both connections was kept


def test_a_stall_shows_and_clears():
    source = ImuSerialSource("imu-serial:loop", SerialTransport("loop://", 115200), SETTINGS)
    source.poll(0.0)
    source.poll(SETTINGS.stall_seconds + 0.01)
    assert source.status.stalled and source.status.connected
    source.transport.write(b"\x00" + cobs_encode(encode_imf1(1, 0, 0, 2048, 164, np.zeros((1, 6)))) + b"\x00")
    poll_until(source, 1, SETTINGS.stall_seconds + 0.02)
    assert not source.status.stalled


@given(st.binary(max_size=2000))
@settings(max_examples=200, deadline=None)
def test_garbage_never_raises_from_a_decoder(data):
    for cls in (SkeletonSource, ImuSerialSource):
        source = cls("fuzz", SerialTransport("loop://", 115200), SETTINGS)
        source.decode(data)
        source.decode(data[::-1] + b"\x00\n")


# -- HID -----------------------------------------------------------------------------
def joycon_source(device, side="R", enumerate_fn=None):
    pid = 0x2007 if side == "R" else 0x2006
    return open_source(parse_spec(f"joycon:{side}", {}, 0), SETTINGS, hid_opener=lambda info: device,
                       enumerate_fn=enumerate_fn or (lambda: [hid_info(joycon.VENDOR, pid, True)]))


def poll_count(source, done, step=1 / 120, limit=1000) -> int:
    """Polls (a tick apart) until done(); how many it took."""
    for k in range(limit):
        source.poll(k * step)
        if done():
            return k + 1
    raise AssertionError("never done")


def test_joycon_set_up_reads_calibration_then_enables_imu_and_full_mode():
    clock = FakeClock()
    user = joycon.Calibration(JOYCON_CAL.acc_origin, JOYCON_CAL.acc_coeff / 2, JOYCON_CAL.gyro_offset,
                              JOYCON_CAL.gyro_coeff)
    device = FakeJoyCon(clock, user_calibration=user)
    source = joycon_source(device)
    polls = poll_count(source, lambda: source.ready)
    assert polls == 6                                                   # a reply per poll
    assert source.status.connected
    assert device.commands == [0x10, 0x10, 0x10, 0x40, 0x41, 0x03]      # factory, user magic, user; never 0x11/0x12
    assert np.allclose(source.calibration.acc_coeff, user.acc_coeff)     # the user calibration wins
    sens = device.written[4][11:15]
    assert sens == bytes([0x03, 0x03, 0x01, 0x01])                      # +-2000 deg/s, +-16 g


def test_joycon_streams_three_samples_per_report_on_its_cadence():
    clock = FakeClock()
    device = FakeJoyCon(clock)
    raw = np.tile([0, 0, 4096, 0, 0, 0], (30, 1)).astype(float)
    raw[:, :3] = raw[:, :3] * (JOYCON_CAL.acc_coeff - JOYCON_CAL.acc_origin) / 16384 + 0
    device.play(raw, 0.0)
    source = joycon_source(device)
    got, now = [], 0.0
    while len(got) < 10 and now < 1.0:
        clock.now = now
        got += source.poll(now)
        now += 1 / 120
    t = np.concatenate([s.t for s in got])
    assert len(got) == 10 and np.allclose(np.diff(t), 0.005)
    assert source.status.fps == pytest.approx(1 / 0.015, rel=0.3)


def test_unplugged_joycon_shows_disconnected_and_returns():
    clock = FakeClock()
    device = FakeJoyCon(clock)
    device.play(np.zeros((600, 6)), 0.0)
    present = [True]
    source = joycon_source(device, enumerate_fn=lambda: [hid_info(joycon.VENDOR, 0x2007, True)] if present[0] else [])
    clock.now = 0.1
    got = []
    while not got:
        got = source.poll(clock.now)
    device.unplugged, present[0] = True, False
    assert source.poll(0.2) == [] and not source.status.connected
    assert "lost" in source.status.message
    assert source.poll(0.2 + SETTINGS.reconnect_seconds) == []
    assert "no HID device" in source.status.message
    device.unplugged, present[0] = False, True
    device.mode = None
    clock.now = 0.3 + 2 * SETTINGS.reconnect_seconds
    got = []
    for _ in range(10):                                 # the set-up again, then samples
        got += source.poll(clock.now)
    assert got and source.ready and source.status.reconnects == 1


def test_dualshock_bluetooth_switches_to_full_reports_and_drops_bad_crc():
    clock = FakeClock()
    layout = dualshock.LAYOUTS[("ds4", True)]
    device = FakeDualShock(clock, layout, DS4_CAL)
    for k in range(8):
        report = bytearray(dualshock.encode_report(layout, k * 750, [0, 0, 0], [0x20D3, 0, 0]))
        if k == 4:
            report[16] ^= 0x04
        device.stream.append((k * 0.004, bytes(report)))
    source = open_source(parse_spec("dualshock", {}, 0), SETTINGS, hid_opener=lambda info: device,
                         enumerate_fn=lambda: [hid_info(dualshock.VENDOR, 0x09CC, True)])
    clock.now = 1.0
    got = source.poll(1.0)
    assert device.full and source.layout is layout
    assert len(got) == 7 and source.status.drops["ds4: Bluetooth CRC mismatch"] == 1
    t = np.concatenate([s.t for s in got])
    assert np.allclose(np.diff(t)[:3], 750 * 16 / 3 * 1e-6)              # the pad's own clock


def test_the_real_hid_modules_with_no_device():
    import hid
    import hidraw

    assert hid.enumerate() == [] and hidraw.enumerate() == []
    for module in (hid, hidraw):
        with pytest.raises(OSError):
            module.device().open(joycon.VENDOR, 0x2006)
    transport = HidTransport(joycon.VENDOR, joycon.PRODUCTS)
    with pytest.raises(TransportError, match="057e:2006"):
        transport.open()
    source = open_source(parse_spec("dualshock", {}, 0), SETTINGS)
    assert source.poll(0.0) == [] and not source.status.connected
    assert "no HID device" in source.status.message


@pytest.mark.parametrize("text, message", [
    ("kinect", "unknown source"), ("skf1-serial:", "needs a port"), ("skf1-serial:/dev/x@fast", "baud"),
    ("skf1-udp:host:99999", "UDP port"), ("joycon:X", "joycon:L"), ("dualshock:1", "no argument"),
    ("replay:", "needs a file"),
])
def test_bad_sensor_specs_name_what_is_wrong(text, message):
    with pytest.raises(SensorSpecError, match=message):
        parse_spec(text, {"skf1-serial": 115200, "imu-serial": 115200}, 39600)


def test_spec_defaults():
    s = parse_spec("skf1-serial:/dev/ttyACM0", {"skf1-serial": 115200, "imu-serial": 9600}, 39600)
    assert (s.port, s.baud) == ("/dev/ttyACM0", 115200)
    assert parse_spec("imu-serial:/dev/ttyUSB0@230400", {"imu-serial": 1}, 0).baud == 230400
    u = parse_spec("skf1-udp:127.0.0.1:5005", {}, 39600)
    assert (u.host, u.udp_port) == ("127.0.0.1", 5005)
    assert parse_spec("skf1-udp:", {}, 39600).udp_port == 39600
    assert parse_spec("joycon:L", {}, 0).foot == "left"


def test_joycon_set_up_never_blocks_and_gives_up_on_a_silent_device():
    clock = FakeClock()
    device = FakeJoyCon(clock)
    device.answer = lambda data: None               # it takes subcommands and never replies
    source = joycon_source(device)
    now = 0.0
    timeout = SETTINGS.setup_timeout_ms / 1000
    for _ in range(SETTINGS.setup_attempts):
        assert source.poll(now) == [] and source.status.connected
        now += timeout * 1.01
    assert source.poll(now) == [] and not source.status.connected
    assert "no reply to subcommand 0x10" in source.status.message
    spi_reads = [w for w in device.written if w[10] == joycon.SPI_READ]
    assert len(spi_reads) == SETTINGS.setup_attempts  # sent again after each silence, then lost


def test_joycon_set_up_replies_may_come_over_several_polls():
    clock = FakeClock()
    device = FakeJoyCon(clock)
    held = []
    real_answer = device.answer
    device.answer = lambda data: (real_answer(data), held.append(device.replies.pop()))
    source = joycon_source(device)
    now, polls = 0.0, 0
    source.poll(now)
    while not source.ready and polls < 100:
        now += 1 / 240                              # a reply every other poll
        if polls % 2 and held:
            device.replies.append(held.pop(0))
        source.poll(now)
        polls += 1
    assert source.ready and device.mode == joycon.FULL_MODE and source.calibration is not None
    assert device.commands == [0x10, 0x10, 0x40, 0x41, 0x03]  # nothing sent twice: no reply was late


def test_out_of_range_and_out_of_order_skeletons_are_dropped_and_counted():
    source = SkeletonSource("skf1-udp", UdpTransport("127.0.0.1", 0), SETTINGS)
    far = kinect_frame(2)
    far.positions[19] = [0.0, 0.0, 150.0]                 # 150 m away: no tracker sees that
    for frame in (kinect_frame(1), far, kinect_frame(0), kinect_frame(3)):
        source.decode(skeleton.encode(frame, int16_mm=False))
    assert source.status.frames == 2                      # frames 1 and 3
    assert source.status.drops == {"out of range": 1, "out of order": 1}


def test_sequence_gaps_count_the_frames_lost_on_the_wire():
    gaps = SequenceGaps()
    assert [gaps.lost(s) for s in (7, 8, 11, 11, 9, 65534, 2)] == [0, 0, 2, 0, 0, 0, 3]  # 65534 -> 2 wraps past 65535, 0, 1


def test_skeleton_and_imu_sources_count_lost_frames_from_their_sequence_numbers():
    source = SkeletonSource("skf1-udp", UdpTransport("127.0.0.1", 0), SETTINGS)
    for seq in (0, 1, 4, 5, 9):                            # 2, 3, 6, 7, 8 never came
        source.decode(skeleton.encode(kinect_frame(seq), int16_mm=False))
    assert source.status.frames == 5 and source.status.lost == 5 and source.status.as_dict()["lost"] == 5
    imu = ImuSerialSource("imf1", SerialTransport("loop://", 1), SETTINGS)
    raw = np.zeros((4, 6))
    wire = b"\x00" + b"".join(cobs_encode(encode_imf1(1, q, q * 20_000, 2048, 164, raw)) + b"\x00" for q in (3, 4, 7))
    imu.decode(wire)
    assert imu.status.frames == 3 and imu.status.lost == 2
