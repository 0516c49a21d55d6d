"""Input phase: which player each user drives. Input channel Control: the player's number in
the user's match and the user's seat. The seat's stream moves to that player (a fresh
stream: the detector calibrates again on the new player's first samples), unless another
seat drives it."""

import numpy as np

from components.rally import PlayerNumber
from components.user import Control, UserStream
from engine.ecs import system


@system(reads=(PlayerNumber,), writes=(UserStream,), inputs=(Control,), commands=True)
def user_control(ctx):
    wanted = ctx.inputs(Control)
    if not wanted.shape[0]:
        return
    players = ctx.query(PlayerNumber)
    rows = players.rows[PlayerNumber]
    match_of = ctx.column(PlayerNumber.match)
    driven = set(ctx.query(UserStream).entities.tolist())
    for seat in np.unique(wanted["seat"]).tolist():
        current = ctx.find(UserStream.seat, seat)
        if current is None:
            continue
        match = int(match_of[ctx.rows_of(PlayerNumber, np.array([current]))[0]])
        number = int(wanted["player"][wanted["seat"] == seat][-1])   # the seat's last request of the tick wins
        mine = (match_of[rows] == match) & (ctx.column(PlayerNumber.number)[rows] == number)
        if not mine.any():
            continue
        target = int(players.entities[np.flatnonzero(mine)[0]])
        if target not in driven:   # a player another seat drives stays theirs
            ctx.commands.remove(current, UserStream)
            ctx.commands.insert(target, UserStream, seat=seat)
            driven.discard(current)
            driven.add(target)
