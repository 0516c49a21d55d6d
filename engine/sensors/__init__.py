"""Sensor input: transports (bytes in), decoders (bytes to samples), estimators and the
user's body (samples to the five joints the hit detector reads). Layered so each part is
tested on its own:

    transport   serial (pyserial), UDP, HID (hidapi), replayed capture  -> byte chunks
    decoder     SKF1 skeleton frames, Joy-Con / DualShock / DualSense reports,
                IMF1 and MPU6050 text IMU frames                          -> samples
    estimator   IMU samples -> a foot swing (engine.sensors.imu_kicks)
    body        samples -> root, hips and feet on a levelled floor (engine.sensors.body)

Knows no sport. May import `engine.ecs` and `engine.linalg`; never `engine.motion`,
`engine.ball`, `components`, `systems` or `game`; game/user_input.py puts the joints
into the game's input queue.
"""
