"""The ball: exact linear-drag flight with bounces and a net (ballistics), the trajectory
solvers (the fast all-roots one and the paper's Newton + conjugate gradients), and the
paper's Table 1 pass planning between two hit windows.

Knows balls, nets and passes, not any sport's rules (the rule that picks among exact
solutions is a parameter). May import `engine.ecs`, `engine.linalg` and
`engine.motion.placement` (a hit window); never `components`, `systems` or `game`.
"""
