"""A rally: who kicks next, from where and when, and what was planned; and the sport's
rally rules, the resource its planner reads."""

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from engine.ecs import Component, Event, Field

SERVE, PLAY = 0, 1  # Rally.state: waiting to serve (also after a dead ball), ball in play


class KickClass(IntEnum):
    """The tactics' kick classes: rows of the motion database's class table, slowest first."""
    TOSS = 0
    PASS = 1
    ATTACK = 2


@dataclass(frozen=True)
class RallyRules:
    """The sport's rally, as its planner reads it (a resource, from the sport file)."""
    order: tuple[int, ...]                  # player numbers: each kicks to the next, cyclically
    serve_delay_seconds: float              # the server holds the ball this long first
    restart_delay_seconds: float            # after a dead ball or a point
    near_distance: float                    # m: a nearer teammate gets a toss, a farther one a pass
    touches_per_side: int                   # kicks a side may make in a row (0: no limit)
    winner_chance: float                    # the chance an attack is not returned
    max_launch_speed: tuple[float, ...]     # m/s per KickClass: the fastest launch each may give
    contact_heights: tuple[tuple[float, float], ...]  # m per KickClass: the ball's centre at a reception, low-high


@dataclass(frozen=True)
class PlanBudget:
    """How many kicks the rally plans in one tick of a world (a resource, data/engine.toml
    [plan]); the others wait, the longest-waiting first, until their ball would leave."""
    kicks_per_tick: int


class Rally(Component):
    ball = Field(np.int64)
    state = Field(np.int64)
    serve_tick = Field(np.int64)            # SERVE: when the next serve is planned
    turn = Field(np.int64)                  # position in the sport's order of the next kicker
    pending = Field(np.int64)               # PLAY: the pass in flight (or about to leave)
    launch_tick = Field(np.int64)           # PLAY: the next pass leaves at this tick ...
    launch_point = Field(np.float64, (3,))  # ... the ball's centre there ...
    launch_bone = Field(np.float64, (3,))   # ... the kicker's hit bone and its velocity
    launch_foot_velocity = Field(np.float64, (3,))
    next_hit = Field(np.int64)              # PLAY: the hit section the next kicker plays ...
    next_variant = Field(np.int64)          # ... its directional variant ...
    next_dm = Field(np.float64)             # ... the D_m of the user's kick that chose it (NaN: tactics) ...
    next_aim = Field(np.float64)            # ... the aim it was sent by (NaN: tactics) ...
    next_receiver = Field(np.int64)         # ... and the player it goes to
    due = Field(np.int64, default=-1)       # PLAY: the tick the pass before it left, from which it is planned; -1: planned
    touch = Field(np.int64)                 # PLAY: the next kick is its side's touch-th in a row
    passes = Field(np.int64)
    score = Field(np.int64, (2,))           # points of teams 0 and 1
    rallies = Field(np.int64)               # rallies played to a point


class PlayerNumber(Component):
    """A player's number in its match (the sport file's order refers to it)."""
    match = Field(np.int64)
    number = Field(np.int64)


class PassPlanned(Event):
    pending_pass = Field(np.int64)
    match = Field(np.int64)
    passer = Field(np.int64)                # player numbers
    receiver = Field(np.int64)
    hit = Field(np.int64)                   # the passer's hit section (its clip and foot) ...
    variant = Field(np.int64)               # ... its directional variant ...
    kick_class = Field(np.int64)            # ... its kick class ...
    d_m = Field(np.float64)                 # ... the D_m of the user's kick that chose it, or NaN ...
    aim = Field(np.float64)                 # ... and its aim, degrees from the passer's facing (NaN: tactics)
    receiver_joint = Field(np.int64)        # the receiver's hit bone (-1: a winner, nobody plays it)
    launch_tick = Field(np.int64)
    arrival_tick = Field(np.int64)
    bounces = Field(np.int64)
    point_to = Field(np.int64)              # a winner: the team it scores for (-1: the receiver plays it)
