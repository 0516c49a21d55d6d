"""The 3D renderer (pyglet, one shader, numpy-built geometry, an orbit camera).

Draws arrays it is given; knows no world, component or sport. Imports nothing of ours
but `engine.linalg`; never `components`, `systems` or `game`.
"""
