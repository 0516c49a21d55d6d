"""The one place that shows what runs in a tick, and in which order.

    input    who the user drives (a Control record)
    sensor   the user's joint samples: online S_H detection and the D_m match; typed kicks
    plan     pending passes launched; on a serve or a launch, the next pass planned (Table 1)
    motion   clip time, S_T jumps, queued hits, inertialization; then kicks lifted to meet the
             ball in the air, and planted feet held
    ball     the exact drag-and-bounce flight of every ball
    rules    a pass that has arrived: its contact error, consumed
A sync point (commands applied) follows every phase. The systems come from the plugins of
game/plugins.py; Schedule.check_plugins keeps the two lists in agreement.
"""

from engine.ecs import InputQueue, Schedule
from game.plugins import USER_INPUTS
from systems.ball_flight import ball_flight
from systems.foot_lock import foot_lock
from systems.keyboard_kicks import keyboard_kicks
from systems.kick_warp import kick_warp
from systems.launch_passes import launch_passes
from systems.pass_arrival import pass_arrival
from systems.player_motion import player_motion
from systems.rally import rally
from systems.user_control import user_control
from systems.user_ingest import user_ingest

PHASES = ("input", "sensor", "plan", "motion", "ball", "rules")


def match_schedule() -> Schedule:
    """A match: the user's kicks, the rally's plans, players, the ball, passes ending."""
    return (Schedule(PHASES)
            .add("input", user_control)
            .add("sensor", user_ingest, keyboard_kicks)
            .add("plan", launch_passes, rally)   # launches first: the rally plans on a launch
            .add("motion", player_motion, kick_warp, foot_lock)   # the body moves, a kick lifts, planted feet hold
            .add("ball", ball_flight)
            .add("rules", pass_arrival))


def input_queue() -> InputQueue:
    return InputQueue(USER_INPUTS)
