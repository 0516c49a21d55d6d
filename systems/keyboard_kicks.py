"""Sensor phase: kicks typed on the keyboard, for a person with no sensor at all.

Input channel `key_kick`: [foot (0 left, 1 right), direction in degrees from the user's
forward, kick class (a row of the database's class table)]. The kick picks, among the
database's hit sections of that foot and class, the one whose peak speed is the class's
median, and the directional variant nearest the direction; the user's player plays it at
its next touch (KickChoice), as it would a kick cut from a sensor, and it is announced
(UserKickDetected, with no S_H: its frames are -1).
"""

import numpy as np

from components.user import KickChoice, UserKickDetected, UserStream
from engine.ecs import system

KEY_KICK_RECORD = 3


@system(reads=(UserStream,), writes=(KickChoice,), emits=(UserKickDetected,), inputs=("key_kick",))
def keyboard_kicks(ctx):
    typed = ctx.inputs("key_kick")
    if not typed.shape[0]:
        return
    q = ctx.query(UserStream, KickChoice)
    if not len(q):
        return
    user = int(q.entities[0])
    k = ctx.resource("kick_matcher")
    db = k.db
    for foot, direction, kick_class in typed.tolist():
        wanted = "left" if foot < 0.5 else "right"
        rows = np.flatnonzero((k.hit_sides == wanted) & (db.hit_class == int(kick_class)))
        if not (np.isfinite(direction) and rows.shape[0]):
            continue  # a class this foot has no section of: nothing to play
        speeds = db.hit_v_max[rows]
        hit = int(rows[np.argmin(np.abs(speeds - np.median(speeds)))])
        choice = ctx.row_view(KickChoice, user)
        choice.hit, choice.d_m = hit, 0.0
        ctx.events(UserKickDetected).emit(player=user, tick=ctx.tick, first_frame=-1, last_frame=-1,
                                          foot=0 if wanted == "left" else 1, v_max=float(db.hit_v_max[hit]),
                                          hit=hit, variant=db.nearest_variant(int(db.hit_clip[hit]), direction), d_m=0.0)
