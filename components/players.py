"""Players: where they stand, what they play, how their transitions blend, what is drawn.

Poses are world joint positions of the motion database's skeleton, up to MAX_JOINTS.
"""

import numpy as np

from engine.ecs import Component, Field

# The runtime skeleton's joints (CMU's, with its end sites; every clip is retargeted onto it),
# and no more: the motion systems stream five pose rows per player every tick, and rows 48
# wide (room for other skeletons) cost player_motion 18% of its time at 1,000 matches.
MAX_JOINTS = 38

LINK, HIT = 0, 1  # PoseState.mode


class Player(Component):
    team = Field(np.int64)
    spot = Field(np.float64, (2,))      # home position on the court: x, z (m)
    home_yaw = Field(np.float64)        # facing at home, degrees from +Z towards +X


class PoseState(Component):
    frame = Field(np.int64)             # the database frame played (a row of its base-clip frames)
    mode = Field(np.int64)              # LINK or HIT
    link = Field(np.int64)              # the link section S_L played, -1 during a hit
    segment_last = Field(np.int64)      # last frame of the current segment
    jump_from = Field(np.int64)         # in LINK: the frame at which the S_T jump is taken ...
    jump_to = Field(np.int64)           # ... the frame it lands on ...
    jump_link = Field(np.int64)         # ... in this link section
    yaw = Field(np.float64)             # degrees the clip is turned about the vertical
    pivot = Field(np.float64, (3,))     # the clip point (ground) placed on the anchor
    anchor = Field(np.float64, (3,))
    correction = Field(np.float64, (3,))  # in a hit: the root's move still to spread over its run-up ...
    corrected_by = Field(np.int64)        # ... complete on this frame (its contact); -1: none
    contact = Field(np.int64)             # in a hit: its contact frame (the spot holds again after it)


class HitPlan(Component):
    """The queued next segment: a hit section to start on a given tick."""
    start_tick = Field(np.int64)        # -1: nothing queued
    first = Field(np.int64)             # its first and last database frames (S_H)
    last = Field(np.int64)
    contact = Field(np.int64)           # its contact frame: the run-up brings the root to the plan by then; the spot
                                        # holds again after it
    facing = Field(np.float64)          # the facing it starts with, degrees: the player turns to it first ...
    watch = Field(np.float64)           # ... after facing where the ball comes from, until face_hit_seconds before
    yaw = Field(np.float64)
    pivot = Field(np.float64, (3,))
    anchor = Field(np.float64, (3,))
    lift = Field(np.float64)            # m the kicking foot is raised by on the contact (0: as the clip) ...
    lift_leg = Field(np.int64)          # ... on this leg (a FootTables.legs row), rising from this tick ...
    lift_from_tick = Field(np.int64)
    lift_peak_tick = Field(np.int64)    # ... to the tick that plays the contact frame, falling until ...
    lift_to_tick = Field(np.int64)      # ... this one (whatever is played by then); KickLift once it starts
    lead_in = Field(np.int64, default=-1)   # the earliest frame it may be entered from (lead_in_reach; -1: not found yet)


class KickLift(Component):
    """The lift of the hit a player has started (its HitPlan's, copied when the hit starts,
    so the next hit can be queued while this one's leg still comes down): what kick_warp
    raises the leg by and foot_lock leaves unplanted."""
    height = Field(np.float64)          # m the kicking foot is raised by on the contact (0: none) ...
    leg = Field(np.int64)               # ... on this leg (a FootTables.legs row; -1: none) ...
    from_tick = Field(np.int64)         # ... rising from this tick to peak_tick, falling until to_tick
    peak_tick = Field(np.int64)
    to_tick = Field(np.int64)


class Inertialization(Component):
    offset = Field(np.float64, (MAX_JOINTS, 3))     # added to the played pose, decaying
    velocity = Field(np.float64, (MAX_JOINTS, 3))


class DrawnPose(Component):
    joints = Field(np.float64, (MAX_JOINTS, 3))     # world positions shown at this tick (feet locked)
    played = Field(np.float64, (MAX_JOINTS, 3))     # the motion played, blended: what the blends start from
    velocity = Field(np.float64, (MAX_JOINTS, 3))   # ... and its velocity


class FootLock(Component):
    """Each foot's lock (engine.foot_ik): where it was planted and how much it holds."""
    target = Field(np.float64, (2, 3))
    weight = Field(np.float64, (2,))
    locked = Field(np.bool_, (2,))
