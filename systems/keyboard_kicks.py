"""Sensor phase: kicks typed on the keyboard, for a person with no sensor at all.

Input channel KeyKick: the foot, the direction in degrees from the user's forward, the
kick class and the typing user's seat. The kick picks, among the database's hit sections of that foot and class,
the one whose peak speed is the class's median, and the directional variant nearest the
direction; the user's player plays it at its next touch (KickChoice), aimed by the typed
direction, as it would a kick cut from a sensor, and it is announced (UserKickDetected, with no S_H: its frames are -1).
"""

import numpy as np

from components.user import KeyKick, KickChoice, UserKickDetected, UserStream
from engine.ecs import system
from engine.motion.kick_matching import KickMatcher


@system(reads=(UserStream,), writes=(KickChoice,), emits=(UserKickDetected,), inputs=(KeyKick,),
        resources=(KickMatcher,))
def keyboard_kicks(ctx):
    typed = ctx.inputs(KeyKick)
    if not typed.shape[0]:
        return
    k = ctx.resource(KickMatcher)
    db = k.db
    for foot, direction, kick_class, seat in zip(typed["foot"].tolist(), typed["direction"].tolist(),
                                                 typed["kick_class"].tolist(), typed["seat"].tolist()):
        user = ctx.find(UserStream.seat, seat)
        wanted = "left" if foot == 0 else "right"
        rows = np.flatnonzero((k.hit_sides == wanted) & (db.hits.kick_class == kick_class))
        if user is None or not (np.isfinite(direction) and rows.shape[0]):
            continue  # a class this foot has no section of: nothing to play
        speeds = db.hits.v_max[rows]
        hit = int(rows[np.argmin(np.abs(speeds - np.median(speeds)))])
        choice = ctx.row_view(KickChoice, user)
        choice.hit, choice.d_m, choice.aim = hit, 0.0, direction
        ctx.events(UserKickDetected).emit(player=user, tick=ctx.tick, first_frame=-1, last_frame=-1,
                                          foot=0 if wanted == "left" else 1, v_max=float(db.hits.v_max[hit]),
                                          hit=hit, variant=db.nearest_variant(int(db.hits.clip[hit]), direction), d_m=0.0,
                                          aim=direction)
