"""Motion capture to played motion: BVH files, forward kinematics, motion edits and the
BVH fit for export, the hit analysis (F_H, F_S, S_B, S_H, S_L), pose features and D_p
transitions, inertialization, placement, foot IK, online hit detection and D_m matching,
and the cached motion database.

Knows kicks and feet, not any sport's rules. May import `engine.ecs` (errors, atomic
writes) and `engine.linalg`; never `engine.ball`, `engine.sensors`, `engine.render`,
`components`, `systems` or `game`.
"""
