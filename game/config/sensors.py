"""data/sensors.toml: sensor ingest, the IMU swing estimator and the virtual body."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from engine.sensors.body import BodyParams
from engine.sensors.imu_kicks import ImuKickParams
from engine.sensors.sources import SourceSettings
from game.config.table import DATA_DIR, read_toml

SENSORS_FILE = DATA_DIR / "sensors.toml"


@dataclass(frozen=True)
class SensorConfig:
    source: SourceSettings
    body: BodyParams
    skf1_baud: int
    imu_baud: int
    skf1_udp_port: int
    strapped_foot: str


def load_sensors(path: str | Path = SENSORS_FILE) -> SensorConfig:
    root = read_toml(path)
    conn, serial, udp = root.table("connection"), root.table("serial"), root.table("udp")
    sk, imu, jc, est, body, cam = (root.table(k) for k in ("skeleton", "imu", "joycon", "estimator", "virtual_body",
                                                          "camera"))
    axis = imu.numbers("forward_axis", 3)
    if sum(a * a for a in axis) < 1e-6:
        raise imu.error("forward_axis", "expected a non-zero axis")
    acc_range = jc.integer("acc_range_g", 1, 64)
    gyro_range = jc.integer("gyro_range_dps", 1, 10_000)
    if acc_range not in (2, 4, 8, 16):
        raise jc.error("acc_range_g", f"expected one of 2, 4, 8, 16, got {acc_range}")
    if gyro_range not in (250, 500, 1000, 2000):
        raise jc.error("gyro_range_dps", f"expected one of 250, 500, 1000, 2000, got {gyro_range}")
    source = SourceSettings(
        reconnect_seconds=conn.number("reconnect_seconds", 0, 60, low_open=True),
        stall_seconds=conn.number("stall_seconds", 0, 60, low_open=True),
        max_frame_bytes=conn.integer("max_frame_bytes", 64, 1 << 20),
        min_confidence=sk.integer("min_confidence", 0, 255),
        imu_rate_hz=imu.number("imf1_rate_hz", 1, 10_000),
        mpu_lsb_per_g=imu.number("mpu_lsb_per_g", 0, 1e6, low_open=True),
        mpu_lsb_per_dps=imu.number("mpu_lsb_per_dps", 0, 1e6, low_open=True),
        mpu_rate_hz=imu.number("mpu_rate_hz", 1, 10_000),
        joycon_acc_range_g=acc_range, joycon_gyro_range_dps=gyro_range,
        setup_timeout_ms=jc.integer("setup_timeout_ms", 1, 10_000),
        setup_attempts=jc.integer("setup_attempts", 1, 100),
        min_visibility=cam.number("min_visibility", 0, 1),
        tracker_cores=cam.integer("tracker_cores", 0, 1),
        check_seconds=cam.number("check_seconds", 0, 10, low_open=True),
    )
    estimator = ImuKickParams(
        rest_gyro_dps=est.number("rest_gyro_dps", 0, 1000, low_open=True),
        rest_accel_g=est.number("rest_accel_g", 0, 2, low_open=True),
        bias_rest_seconds=est.number("bias_rest_seconds", 0, 10, low_open=True),
        turn_gyro_dps=est.number("turn_gyro_dps", 0, 1000),
        onset_dps=est.number("onset_dps", 0, 5000, low_open=True),
        lowpass_hz=est.number("lowpass_hz", 0, 1000, low_open=True),
        end_rest_seconds=est.number("end_rest_seconds", 0, 5, low_open=True),
        min_swing_seconds=est.number("min_swing_seconds", 0, 10),
        max_swing_seconds=est.number("max_swing_seconds", 0, 10, low_open=True),
        forward_axis=(axis[0], axis[1], axis[2]),
    )
    if estimator.min_swing_seconds >= estimator.max_swing_seconds:
        raise est.error("min_swing_seconds", "expected less than max_swing_seconds")
    config = SensorConfig(
        source=source,
        body=BodyParams(estimator=estimator, foot_clearance=sk.number("foot_clearance", 0, 1),
                        hip_width=body.number("hip_width", 0, 2, low_open=True),
                        hold_seconds=body.number("hold_seconds", 0, 5),
                        rest_rate_hz=body.number("rest_rate_hz", 1, 1000)),
        skf1_baud=serial.integer("skf1_baud", 1, 100_000_000),
        imu_baud=serial.integer("imu_baud", 1, 100_000_000),
        skf1_udp_port=udp.integer("skf1_port", 0, 65535),
        strapped_foot=imu.string("strapped_foot"),
    )
    if config.strapped_foot not in ("left", "right"):
        raise imu.error("strapped_foot", f"expected \"left\" or \"right\", got {config.strapped_foot!r}")
    for t in (conn, serial, udp, sk, imu, jc, est, body, cam, root):
        t.done()
    return config
