"""Input phase: which player the user drives. Input channel Control: the player's number in
the user's match. The user's stream moves to that player (a fresh stream: the detector
calibrates again on the new player's first samples)."""

import numpy as np

from components.rally import PlayerNumber
from components.user import Control, UserStream
from engine.ecs import system


@system(reads=(PlayerNumber,), writes=(UserStream,), inputs=(Control,), commands=True)
def user_control(ctx):
    wanted = ctx.inputs(Control)
    if not wanted.shape[0]:
        return
    current = ctx.single(UserStream, PlayerNumber)
    if current is None:
        return
    players = ctx.query(PlayerNumber)
    rows = players.rows[PlayerNumber]
    match_of = ctx.column(PlayerNumber.match)
    match = int(match_of[ctx.rows_of(PlayerNumber, np.array([current]))[0]])
    number = int(wanted["player"][-1])          # the last request of the tick wins
    mine = (match_of[rows] == match) & (ctx.column(PlayerNumber.number)[rows] == number)
    if not mine.any():
        return
    target = int(players.entities[np.flatnonzero(mine)[0]])
    if target != current:
        ctx.commands.remove(current, UserStream)
        ctx.commands.insert(target, UserStream, reported_left=-1, reported_right=-1)
