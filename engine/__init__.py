"""The generic runtime: nothing here knows a sport, a team or a rule.

    engine.ecs      the entity-component-system: world, columns, events, schedule, inputs
    engine.motion   motion capture: BVH, kinematics, hit analysis, the motion database
    engine.ball     ball flight: exact drag-and-bounce flight, trajectory solvers, Table 1
    engine.sensors  sensor input: transports, decoders, the user's body from a device
    engine.render   the 3D renderer
    engine.linalg   3x3 rotations and products shared by motion, ball and sensors

Layers (tests/test_layers.py keeps them): `ecs` imports nothing else of ours; the others
may import `ecs`, `linalg` and each other as listed in their own docstrings, and never
`components`, `systems` or `game`. Every numba kernel is compiled through `ecs.jit`.
"""
