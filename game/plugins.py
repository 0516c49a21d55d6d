"""The match's features as plugins (after Bevy's plugins and flecs's modules): each set-up
function takes the loaded data files and returns the resources the feature provides, the
input channels it declares and the systems it brings. game/schedule.py says where each
system runs; World.add_plugin inserts the resources, and binding the schedule checks that
every resource a system declares is there."""

from __future__ import annotations

from components.players import MAX_JOINTS
from components.rally import PlanBudget
from components.user import Control, KeyKick, UserJoints
from engine.ball.trajectory import MEMO_SLOTS, FirstBounceMemo
from engine.ecs import Plugin
from engine.ecs.row_phase import Cores
from engine.motion.foot_ik import FootTables
from engine.motion.kick_matching import KickMatcher
from engine.motion.motion_db import MotionDatabase, MotionSpec
from engine.motion.motion_tables import MotionTables
from game.config import EngineConfig, SportConfig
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

USER_INPUTS = (UserJoints, KeyKick, Control)  # the input channels of a match (and of its recordings)


def user_plugin(db: MotionDatabase, spec: MotionSpec) -> Plugin:
    """The user: who they drive, their sensor's kicks (S_H detection, D_m), typed kicks."""
    return Plugin("user", systems=(user_control, user_ingest, keyboard_kicks),
                  resources=(KickMatcher(db, spec),), inputs=USER_INPUTS)


def rally_plugin(sport: SportConfig, budget: PlanBudget) -> Plugin:
    """The rally: who kicks next, Table 1's plan (at most budget's kicks a tick), points; the
    first-bounce times its flights share, one slot per flight time."""
    return Plugin("rally", systems=(rally,), resources=(sport.contact, sport.flight, sport.rally, budget,
                                                         FirstBounceMemo.with_slots(MEMO_SLOTS)))


def passes_plugin() -> Plugin:
    """Pending passes: launched on their tick, consumed on arrival."""
    return Plugin("passes", systems=(launch_passes, pass_arrival))


def players_plugin(db: MotionDatabase, spec: MotionSpec, cores: Cores) -> Plugin:
    """Players: link sections, transitions, queued hits, inertialization, lifted kicks, foot
    locks; on every core in a big world (cores)."""
    return Plugin("players", systems=(player_motion, kick_warp, foot_lock),
                  resources=(MotionTables(db, spec.playback, spec.transition, MAX_JOINTS),
                             FootTables(db, spec.foot_lock, float(db.clips.fps[0])), cores))


def ball_plugin(sport: SportConfig) -> Plugin:
    """The ball's exact flight."""
    return Plugin("ball", systems=(ball_flight,), resources=(sport.physics,))


def match_plugins(sport: SportConfig, db: MotionDatabase, spec: MotionSpec, engine: EngineConfig) -> tuple[Plugin, ...]:
    return (user_plugin(db, spec), rally_plugin(sport, engine.plan), passes_plugin(), players_plugin(db, spec, engine.cores),
            ball_plugin(sport))
