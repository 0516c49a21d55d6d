"""Input phase: which player the user drives. Input channel `control`: [player number in
the user's match]. The user's stream moves to that player (a fresh stream: the detector
calibrates again on the new player's first samples)."""

import numpy as np

from components.rally import PlayerNumber
from components.user import UserStream
from engine.ecs import system

CONTROL_RECORD = 1


@system(reads=(PlayerNumber,), writes=(UserStream,), inputs=("control",), commands=True)
def user_control(ctx):
    wanted = ctx.inputs("control")
    if not wanted.shape[0]:
        return
    q = ctx.query(UserStream, PlayerNumber)
    if not len(q):
        return
    current = int(q.entities[0])
    match = int(ctx.column(PlayerNumber, "match")[q.rows[PlayerNumber][0]])
    players = ctx.query(PlayerNumber)
    rows = players.rows[PlayerNumber]
    number = int(wanted[-1, 0])          # the last request of the tick wins
    mine = (ctx.column(PlayerNumber, "match")[rows] == match) & (ctx.column(PlayerNumber, "number")[rows] == number)
    if not mine.any():
        return
    target = int(players.entities[np.flatnonzero(mine)[0]])
    if target != current:
        ctx.commands.remove(current, UserStream)
        ctx.commands.insert(target, UserStream, reported_left=-1, reported_right=-1)
