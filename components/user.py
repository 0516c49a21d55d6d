"""The user's motion stream and the kicks cut out of it."""

import numpy as np

from engine.ecs import Component, Event, Field, Input

USER_JOINTS = 5          # root, left hip, right hip, left foot, right foot (engine.online_hits.JOINTS)
USER_WINDOW_FRAMES = 480  # the most of the resampled stream kept (4 s at 120 Hz)


class UserJoints(Input):
    """A user sensor sample (systems/user_ingest)."""
    t = Field(np.float64)                          # seconds since the stream's first sample
    joints = Field(np.float64, (USER_JOINTS, 3))   # root, left hip, right hip, left foot, right foot (m, Y up)
    seat = Field(np.int64, default=0)              # whose: a UserStream's seat (0 alone; a peer's in a session)


class KeyKick(Input):
    """A typed kick (systems/keyboard_kicks)."""
    foot = Field(np.int64)             # 0 left, 1 right
    direction = Field(np.float64)      # degrees from the user's forward
    kick_class = Field(np.int64)       # a KickClass
    seat = Field(np.int64, default=0)


class Control(Input):
    """The player the user drives (systems/user_control)."""
    player = Field(np.int64)           # its number in the user's match
    seat = Field(np.int64, default=0)


class UserStream(Component):
    """The online hit detector's state (engine.online_hits), so snapshots carry it. The
    player that has it is driven by a user: seat 0 alone, each peer's in a network session."""
    frames = Field(np.float64, (USER_WINDOW_FRAMES, USER_JOINTS, 3))
    count = Field(np.int64)            # frames in the buffer
    base = Field(np.int64)             # grid index of buffer row 0
    start_time = Field(np.float64)     # stream time of grid frame 0
    last_time = Field(np.float64)
    last_joints = Field(np.float64, (USER_JOINTS, 3))
    has_last = Field(np.bool_)
    scale = Field(np.float64)          # database leg / user leg; 0 until calibrated
    forward_yaw = Field(np.float64)
    forward_known = Field(np.bool_)    # given by the caller, else calibrated from the stance
    reported_left = Field(np.int64, default=-1)    # last S_H frame reported per foot (-1: none yet)
    reported_right = Field(np.int64, default=-1)
    rejected = Field(np.int64)         # samples dropped: out of order or not finite
    seat = Field(np.int64)             # the user's: the inputs stamped with it drive this player


class KickChoice(Component):
    """The hit section a player will play at its next touch (-1: the tactics choose)."""
    hit = Field(np.int64)
    d_m = Field(np.float64)
    aim = Field(np.float64)            # degrees from the player's facing the kick is aimed (NaN: the tactics aim)


class UserKickDetected(Event):
    player = Field(np.int64)
    tick = Field(np.int64)
    first_frame = Field(np.int64)      # S_H on the user's resampled stream
    last_frame = Field(np.int64)
    foot = Field(np.int64)             # 0 left, 1 right
    v_max = Field(np.float64)
    hit = Field(np.int64)              # the matched database hit section ...
    variant = Field(np.int64)          # ... and directional variant
    d_m = Field(np.float64)
    aim = Field(np.float64)            # degrees from the user's calibrated forward the kick went
