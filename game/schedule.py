"""The one place that shows what runs in a tick, and in which order.

    input    outside input (sensor frames, keys) from the input queue into components
    sensor   user joints into the runtime's frame
    hit      online hit-section detection on the user's stream
    plan     the ball holder's kick and the pass plan
    motion   clip time, transitions, inertialization
    ball     ball flight and contacts
    rules    touches, points, spawning and expiry
    extract  poses into render buffers
A sync point (commands applied) follows every phase.
"""

from engine.ecs import InputQueue, Schedule
from systems.ball_flight import ball_flight
from systems.foot_lock import foot_lock
from systems.keyboard_kicks import KEY_KICK_RECORD, keyboard_kicks
from systems.launch_passes import launch_passes
from systems.pass_arrival import pass_arrival
from systems.player_motion import player_motion
from systems.rally import rally
from systems.user_control import CONTROL_RECORD, user_control
from systems.user_ingest import USER_RECORD, user_ingest

PHASES = ("input", "sensor", "hit", "plan", "motion", "ball", "rules", "extract")

INPUT_CHANNELS = {
    "user_joints": ("<f8", (USER_RECORD,)),  # a user sensor sample: time, then 5 joints (systems/user_ingest)
    "key_kick": ("<f8", (KEY_KICK_RECORD,)),  # a typed kick: foot, direction, class (systems/keyboard_kicks)
    "control": ("<f8", (CONTROL_RECORD,)),    # the player the user drives (systems/user_control)
}


def match_schedule() -> Schedule:
    """A match: the user's kicks, the rally's plans, players, the ball, passes ending."""
    return (Schedule(PHASES)
            .add("input", user_control)
            .add("sensor", user_ingest, keyboard_kicks)
            .add("plan", launch_passes, rally)   # launches first: the rally plans on a launch
            .add("motion", player_motion, foot_lock)   # the body moves, then planted feet hold
            .add("ball", ball_flight)
            .add("rules", pass_arrival))


def input_queue() -> InputQueue:
    return InputQueue(INPUT_CHANNELS)
