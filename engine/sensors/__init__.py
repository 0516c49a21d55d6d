"""Sensor input: transports (bytes in), decoders (bytes to samples) and estimators
(samples to the user's foot motion). Layered so each part is tested on its own:

    transport   serial (pyserial), UDP, HID (hidapi), replayed capture  -> byte chunks
    decoder     SKF1 skeleton frames, Joy-Con / DualShock / DualSense reports,
                IMF1 and MPU6050 text IMU frames                          -> samples
    estimator   IMU samples -> a foot trajectory (engine.sensors.imu_kicks)

Nothing here knows about any sport; game/sensor_feed.py puts the samples into the
game's input queue.
"""
