"""Plan phase: the rally. The ball holder's kick plus Table 1 make the next PendingPass, and
the receiver's hit section is queued so its contact frame comes when the ball arrives.

A serve runs the whole of Table 1: the server's S_B candidates (steps 1-2), the
receiver's (step 3), the exact flight (step 4) and the receiver's schedule (step 5). Each
later pass is planned on the tick the previous one leaves: its passer's contact is that
pass's target, fixed by its step 3, so steps 3-5 remain, with the passer's foot velocity
there giving the flight time. A pass that cannot be made ends the rally: the pass in
flight is still met by its receiver, its ball then lies where it lands, and the next serve
comes `restart_delay_seconds` after it has arrived.

Which hit section a player plays, and to whom: the user's last matched kick if the user
drives that player (KickChoice), sent to the player its aim picks among those the rules
allow (a side's touches_per_side); else the tactics: the next player in the sport's order
the rules allow, a toss to a teammate nearer than near_distance, a pass to a farther one,
an attack over the net; among the database's sections of that class the world's
generator picks one. Each pass flies inside its kick class's window (FlightChoice).

This logic runs in Python, once per serve or pass (a few times a second per match), and
never per player per tick. Meanwhile the motion phase runs on other cores for the players
of every match not planned this tick (SystemContext.start_beside): the rally reads and
writes only the players of the matches it plans.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from components.ball import Ball, PassLaunched
from components.body import Position, Velocity
from components.passes import PendingPass
from components.players import HIT, DrawnPose, HitPlan, KickLift, Player, PoseState
from components.rally import PLAY, SERVE, KickClass, PassPlanned, PlanBudget, PlayerNumber, Rally, RallyRules
from components.user import KickChoice
from engine.ball.ballistics import BallPhysics, sample_path
from engine.ball.pass_planning import ContactModel, FlightRequest, SolvedTimes, ball_centre, choose, nearest_time, plan_pass
from engine.ball.trajectory import FirstBounceMemo, FlightChoice, SolveFailure, Status
from engine.ecs import system
from engine.ecs.jit import kernel
from engine.motion.foot_ik import FootTables
from engine.motion.motion_db import placed_joint
from engine.motion.motion_tables import MotionTables
from engine.motion.motion_warp import lift_pops, reachable_lift
from engine.motion.placement import HitWindow, root_at, turned_vectors, wrap_degrees, yaw_degrees
from engine.motion.planned_bodies import PLAYING, QUEUED, least_clearance


class _Players:
    """Every match's players, grouped by match once a tick (a world of many matches plans
    several of them in one tick)."""

    def __init__(self, ctx):
        self.query = ctx.query(PlayerNumber, Player, DrawnPose, HitPlan, PoseState, KickLift)
        match_of = ctx.column(PlayerNumber.match)[self.query.rows[PlayerNumber]]
        self._by_match = np.argsort(match_of, kind="stable")   # (stable: each match's in query order)
        self._match_of = match_of[self._by_match]

    def of(self, match: int) -> np.ndarray:
        """The query positions (ascending) of one match's players."""
        lo, hi = np.searchsorted(self._match_of, [match, match + 1])
        return self._by_match[lo:hi]

    def of_matches(self, matches: np.ndarray) -> np.ndarray:
        """The entity ids of these matches' players."""
        return self.query.entities[self._by_match[np.isin(self._match_of, matches)]]


class _Match:
    """One match's players as the planner sees them this tick (their rows found once: no
    structural change happens inside the system)."""

    def __init__(self, ctx, players: _Players, match: int):
        q = players.query
        rows = q.rows[PlayerNumber]
        mine = players.of(match)
        nums = ctx.column(PlayerNumber.number)[rows[mine]].tolist()
        self.entity = dict(zip(nums, q.entities[mine].tolist()))
        self._player_row = dict(zip(nums, q.rows[Player][mine].tolist()))
        roots = ctx.column(DrawnPose.joints)[q.rows[DrawnPose][mine], ctx.resource(MotionTables).root]
        self._ground = {n: np.array([p[0], 0.0, p[2]]) for n, p in zip(nums, roots)}   # asked for often: not to be written
        self.plan_row = dict(zip(nums, q.rows[HitPlan][mine].tolist()))
        self.state_row = dict(zip(nums, q.rows[PoseState][mine].tolist()))
        self.lift_row = dict(zip(nums, q.rows[KickLift][mine].tolist()))
        self._team = dict(zip(nums, ctx.column(Player.team)[q.rows[Player][mine]].tolist()))   # asked for often
        self.ctx = ctx

    def ground(self, number: int) -> np.ndarray:
        """The player's root on the ground, now."""
        return self._ground[number]

    def ground_when_free(self, number: int) -> np.ndarray:
        """Where the player's root will be on the ground when the hit it plays ends (its last
        frame as placed, the run-up's correction complete); where it is, if it plays none."""
        ctx, row = self.ctx, self.state_row[number]
        if ctx.column(PoseState.mode)[row] != HIT:
            return self.ground(number)
        t = ctx.resource(MotionTables)
        anchor = ctx.column(PoseState.anchor)[row].copy()
        if ctx.column(PoseState.corrected_by)[row] >= 0:
            anchor += ctx.column(PoseState.correction)[row]
        x, z = root_at(t.positions, int(ctx.column(PoseState.segment_last)[row]), float(ctx.column(PoseState.yaw)[row]),
                       ctx.column(PoseState.pivot)[row], anchor, t.root)
        return np.array([x, 0.0, z])

    def busy_until(self, number: int) -> int:
        """The last tick of the hit the player plays now, its leg's lift included (now, if none)."""
        ctx, row, lift = self.ctx, self.state_row[number], self.lift_row[number]
        until = ctx.tick
        if ctx.column(PoseState.mode)[row] == HIT:
            until += int(ctx.column(PoseState.segment_last)[row] - ctx.column(PoseState.frame)[row])
        if ctx.column(KickLift.height)[lift] > 0.0:
            until = max(until, int(ctx.column(KickLift.to_tick)[lift]))
        return until

    def home_yaw(self, number: int) -> float:
        return float(self.ctx.column(Player.home_yaw)[self._player_row[number]])

    def facing_from(self, number: int, other: int) -> float:
        """The yaw from player `number` towards player `other`, degrees."""
        d = self.ground(other) - self.ground(number)
        return float(yaw_degrees(d[[0, 2]]))

    def team(self, number: int) -> int:
        return self._team[number]

    def spot(self, number: int) -> np.ndarray:
        return self.ctx.column(Player.spot)[self._player_row[number]]


def _kick_class(ctx, match: _Match, kicker: int, target: int) -> KickClass:
    if match.team(kicker) != match.team(target):
        return KickClass.ATTACK
    d = match.ground(target) - match.ground(kicker)
    near = np.sqrt(d.dot(d)) < ctx.resource(RallyRules).near_distance   # (np.linalg.norm's own sum, without its checks)
    return KickClass.TOSS if near else KickClass.PASS


@dataclass(frozen=True)
class Kicker:
    """A player's next kick as planned: its hit section towards `target`, placed (facing,
    stand), with the hit bone's S_B samples there (window)."""
    number: int
    hit: int
    kick_class: KickClass
    d_m: float          # the D_m of the user's kick that chose it (NaN: the tactics)
    aim: float          # degrees from the kicker's facing the user aimed it (NaN: the tactics)
    target: int         # the player it is kicked to
    facing: float       # degrees, the hit's clip forward as played
    stand: np.ndarray
    window: HitWindow
    variant: int        # the directional variant: the hit's direction from the kicker's facing, to 45 degrees


def _kicker(ctx, m: _Match, number: int, position: int, touch: int, facing_now: float,
            ball_from: int = -1) -> Kicker:
    """A player's next kick, from order position `position` as its side's touch-th kick in a
    row: the user's matched kick sent to the player its aim picks, else the tactics' kick to
    the next player in the order the rules allow other than the one the ball comes from
    (`ball_from`, still following through; unless nobody else is allowed); turned to send
    the ball there. Either way the directional variant nearest the turn from the player's
    facing (`facing_now`, degrees: towards where the ball comes from, or at home for a
    serve) is played, and the player turns only the rest."""
    tables, rules = ctx.resource(MotionTables), ctx.resource(RallyRules)
    db = tables.db
    allowed = _allowed(m, rules, number, touch)
    onward = [n for n in allowed if n != ball_from] or allowed   # (the order's rhythm never sends it straight back)
    choice = ctx.row_view(KickChoice, m.entity[number])
    if choice.hit >= 0:
        hit, d_m, aim = int(choice.hit), float(choice.d_m), float(choice.aim)
        choice.hit = -1  # used once
        kick_class = KickClass(int(db.hits.kick_class[hit]))
        target = (_aimed(m, number, facing_now, aim, kick_class, allowed) if np.isfinite(aim)
                  else _next_in_order(rules.order, position, onward))
    else:
        target = _next_in_order(rules.order, position, onward)
        kick_class = _kick_class(ctx, m, number, target)
        rows = db.hits_of_class[kick_class]
        hit, d_m, aim = int(rows[ctx.rng.integers(rows.shape[0])]), float("nan"), float("nan")
    here = m.ground_when_free(number)   # (a ball sent straight back finds its passer still following through)
    facing = _facing(db, hit, here, m.ground(target))
    stand, window = _placed_kick(ctx, m.spot(number), hit, facing, here)
    variant = db.nearest_variant(int(db.hits.clip[hit]), float(wrap_degrees(facing - facing_now)))
    return Kicker(number=number, hit=hit, kick_class=kick_class, d_m=d_m, aim=aim, target=target, facing=facing,
                  stand=stand, window=window, variant=variant)


def _allowed(m: _Match, rules: RallyRules, kicker: int, touch: int) -> list[int]:
    """Whom `kicker`, making its side's touch-th kick in a row, may kick to: the players of
    the order on the other side, and its teammates while its side has a touch left."""
    limit = rules.touches_per_side
    return [n for n in sorted(set(rules.order)) if n != kicker
            and (m.team(n) != m.team(kicker) or limit == 0 or touch < limit)]


def _next_in_order(order: tuple[int, ...], position: int, allowed: list[int]) -> int:
    """The tactics' receiver: the first player after `position` in the order that the
    rules allow (the order's next one, unless an aimed kick has left the order's rhythm)."""
    for k in range(1, len(order) + 1):
        if order[(position + k) % len(order)] in allowed:
            return order[(position + k) % len(order)]
    return order[(position + 1) % len(order)]  # nobody allowed (an order of one player): as the order says


def _aimed(m: _Match, kicker: int, facing: float, aim: float, kick_class: KickClass, allowed: list[int]) -> int:
    """The receiver a user's kick aims at: of the players the rules allow (teammates for a
    toss or a pass, the other side for an attack, if the rules leave any of those), the one
    whose direction from the kicker, from its facing, is nearest the aim (ties: the lower
    number)."""
    attack = kick_class == KickClass.ATTACK
    wanted = [n for n in allowed if (m.team(n) != m.team(kicker)) == attack] or allowed

    def off(n: int) -> float:
        return abs(float(wrap_degrees(m.facing_from(kicker, n) - facing - aim)))

    return min(wanted, key=lambda n: (off(n), n))


def _position_after(order: tuple[int, ...], position: int, number: int) -> int:
    """The order position of `number`, the first at or after position + 1 (cyclically)."""
    for k in range(1, len(order) + 1):
        if order[(position + k) % len(order)] == number:
            return (position + k) % len(order)
    raise ValueError(f"player {number} is not in the order {order}")


def _segment_first(tables, hit: int) -> int:
    """The first frame a hit is played from: hit_pre_roll_frames before its S_H, inside its clip
    (the run-up of the kick), so the blend into it is over before the contact."""
    db = tables.db
    clip_start = int(db.clip_start[int(db.hits.clip[hit])])
    return max(clip_start, int(db.hits.first[hit]) - tables.playback.hit_pre_roll_frames)


def _facing(db, hit: int, frm: np.ndarray, to: np.ndarray) -> float:
    """The facing that sends this hit's kick from `frm` towards `to`, degrees."""
    d = to - frm
    return float(yaw_degrees(d[[0, 2]])) - float(db.hits.kick_yaw[hit])


def _queue_hit(ctx, match: _Match, number: int, hit: int, facing: float, stand: np.ndarray, contact_tick: int,
               contact_frame: int, ball_from: int | None = None, lift: Lift | None = None) -> None:
    """Step 5: queue the player's hit so `contact_frame` is drawn at time contact_tick * dt.
    A receiver watches the player the ball comes from (ball_from) until it turns to its hit,
    and meets the ball with its foot lifted (`lift`) when the ball comes in the air."""
    t = ctx.resource(MotionTables)
    queued = _hit_planned(t, hit, facing, stand, contact_tick, contact_frame, lift)
    plan = ctx.row_view(HitPlan, match.entity[number])
    plan.start_tick, plan.first, plan.last = queued.start_tick, queued.first, queued.last
    plan.contact = contact_frame
    plan.lift, plan.lift_leg = queued.lift, queued.lift_leg
    plan.lift_from_tick, plan.lift_peak_tick, plan.lift_to_tick = queued.lift_ticks
    plan.yaw = queued.yaw
    start_facing = t.db.facing[queued.first]  # the clip's own facing at the hit's first frame, turned by yaw
    plan.facing = plan.yaw + float(yaw_degrees(start_facing))
    plan.watch = plan.facing
    if ball_from is not None:
        plan.watch = match.facing_from(number, ball_from)
    plan.pivot = queued.pivot
    plan.anchor = queued.anchor
    plan.lead_in = -1   # (a new plan: player_motion finds its lead-in again)


def _hit_planned(t, hit: int, facing: float, stand: np.ndarray, contact_tick: int, contact_frame: int,
                 lift: Lift | None) -> HitPlanned:
    """A hit placed (facing, stand) and timed so `contact_frame` is drawn on the tick before
    contact_tick (what _queue_hit queues, and what the planner's body check plays ahead)."""
    db = t.db
    first = _segment_first(t, hit)
    rise, fall = _lift_span(t, hit, contact_frame)
    peak = contact_tick - 1                                                      # the tick that plays contact_frame
    return HitPlanned(first=first, last=int(db.hits.last[hit]), start_tick=peak - (contact_frame - first),
                      yaw=facing - float(db.clips.forward_yaw[int(db.hits.clip[hit])]),
                      pivot=t.positions[int(db.hits.S_B_first[hit]), t.root] * np.array([1.0, 0.0, 1.0]),  # as placed
                      anchor=np.asarray(stand, np.float64), lift=0.0 if lift is None else lift.height,
                      lift_leg=-1 if lift is None else lift.leg, lift_ticks=(peak - rise, peak, peak + fall))


@dataclass(frozen=True)
class Lift:
    """A reception's kick lifted to meet the ball in the air."""
    height: float   # m, the kicking foot's rise on the contact frame
    leg: int        # a FootTables.legs row


def _joints_at(db, hit: int, facing: float, stand: np.ndarray, row: int, joints: np.ndarray) -> np.ndarray:
    """Where some joints are on row `row` of a hit's S_B as the hit is placed (facing, stand)."""
    first = int(db.hits.S_B_first[hit])
    return db.on_stand(db.positions[first + row, joints], first, int(db.hits.clip[hit]), facing, (stand[0], stand[2]))


def _lift(ctx, recv: Kicker, row: int, wanted: float) -> Lift:
    """The lift that brings the receiver's contact on S_B row `row` to a ball centre at
    height `wanted`, as far as its kicking leg reaches without folding past its limit."""
    t, feet = ctx.resource(MotionTables), ctx.resource(FootTables)
    db = t.db
    hit, facing, stand, window = recv.hit, recv.facing, recv.stand, recv.window
    leg = _leg_of(feet, int(db.hits.bone[hit]))
    if wanted <= 0.0:   # a ground kick: nothing to lift
        return Lift(0.0, leg)
    hip, knee, ankle = _joints_at(db, hit, facing, stand, row, feet.legs[leg, :3])
    length = float(np.linalg.norm(knee - hip) + np.linalg.norm(ankle - knee))
    centre = ball_centre(window.positions[row], window.velocities[row], ctx.resource(BallPhysics).radius)
    height = reachable_lift(hip, ankle, wanted - float(centre[1]), length, feet.params.max_reach,
                            feet.params.min_fold)
    contact = int(db.hits.S_B_first[hit]) + row
    rise, fall = _lift_span(t, hit, contact)
    last = min(contact + fall, int(db.clip_start[int(db.hits.clip[hit]) + 1]) - 1)  # (what follows, in its clip)
    for _ in range(LIFT_TRIES):  # a fast kick lifted high would swing the knee faster than any clip
        if height <= 0.0 or not lift_pops(t.positions, contact - rise, contact, last, height, feet.legs[leg],
                                          feet.moves_with_ankle[leg], feet.params.max_reach, feet.step_limits,
                                          feet.params.max_step_ratio):
            return Lift(height, leg)
        height *= LIFT_BACK_OFF
    return Lift(0.0, leg)


LIFT_TRIES, LIFT_BACK_OFF = 4, 0.6  # a lift that would pop is tried again this much lower, so often


def _lift_span(tables, hit: int, contact: int) -> tuple[int, int]:
    """(frames rising before the contact, frames falling after it) of a lifted kick: from its
    last step, lift_lead_frames before its S_H, to at least lift_fall_frames after."""
    db, pb = tables.db, tables.playback
    rise_from = max(_segment_first(tables, hit), int(db.hits.first[hit]) - pb.lift_lead_frames)
    return contact - rise_from, max(int(db.hits.last[hit]) - contact, pb.lift_fall_frames)


def _wanted_height(ctx, hit: int) -> float:
    """A reception's ball height, drawn from the sport's range for the receiver's kick class."""
    db = ctx.resource(MotionTables).db
    lo, hi = ctx.resource(RallyRules).contact_heights[int(db.hits.kick_class[hit])]
    return lo + (hi - lo) * float(ctx.rng.random()) if hi > 0.0 else 0.0


def _lifted(recv: Kicker, lift: Lift) -> Kicker:
    """The receiver's kick with its hit window raised by the lift (the window's rows are
    candidate contacts; the lift's displacement map is flat on the contact frame)."""
    raised = recv.window.positions + np.array([0.0, lift.height, 0.0])
    return replace(recv, window=HitWindow(raised, recv.window.velocities))


@system(reads=(Player, PlayerNumber, DrawnPose, PoseState, KickLift),
        writes=(Rally, HitPlan, KickChoice, Ball, Position, Velocity, PendingPass),
        listens=(PassLaunched,), emits=(PassPlanned,),
        resources=(MotionTables, FootTables, BallPhysics, ContactModel, FlightChoice, RallyRules, PlanBudget,
                   FirstBounceMemo),
        commands=True, rng=True, beside="motion")
def rally(ctx):
    q = ctx.query(Rally)
    if not len(q):
        return
    launched = np.sort(ctx.read(PassLaunched)["pending_pass"])
    plans = kicks_to_plan(q.rows[Rally], ctx.column(Rally.state), ctx.column(Rally.serve_tick), ctx.column(Rally.pending),
                          ctx.column(Rally.due), ctx.column(Rally.launch_tick), launched, ctx.tick,
                          ctx.resource(PlanBudget).kicks_per_tick)
    if not plans[0].shape[0]:
        return
    players = _Players(ctx)
    ctx.start_beside(players.of_matches(q.entities[plans[0]]))   # every other match's players move meanwhile
    for i, serving in zip(plans[0].tolist(), plans[1].tolist()):  # only the matches with a kick to plan now
        match = int(q.entities[i])
        r = ctx.row_view(Rally, match)
        if serving:
            _serve(ctx, _Match(ctx, players, match), match, r)
        else:
            r.due = -1
            _next_pass(ctx, _Match(ctx, players, match), match, r)


@kernel
def kicks_to_plan(rows, state, serve_tick, pending, due, launch_tick, launched, tick, budget):
    """The matches (positions in rows, ascending) with a kick to plan on this tick, and
    whether each is a serve. Due are a serve whose tick has come and a pass whose pending
    pass (one of `launched`, sorted) has left, now (noted in `due`) or earlier; of those,
    the `budget` longest-waiting (ties: the lower position), and any pass whose ball leaves
    on the next tick (planned now, its PendingPass is there when it does)."""
    n = rows.shape[0]
    which, serving, since = np.empty(n, np.int64), np.empty(n, np.bool_), np.empty(n, np.int64)
    m = 0
    for i in range(n):
        r = rows[i]
        k = np.searchsorted(launched, pending[r])
        if state[r] == PLAY and k < launched.shape[0] and launched[k] == pending[r]:
            due[r] = tick
        if (state[r] == SERVE and serve_tick[r] <= tick) or (state[r] == PLAY and due[r] >= 0):
            which[m], serving[m] = i, state[r] == SERVE
            since[m] = serve_tick[r] if serving[m] else due[r]
            m += 1
    order = np.argsort(since[:m] * n + which[:m])   # unique keys: one order on every machine
    chosen = np.zeros(m, np.bool_)
    for j in range(m):
        k = order[j]
        chosen[k] = j < budget or (not serving[k] and launch_tick[rows[which[k]]] - tick <= 1)
    keep = np.flatnonzero(chosen)
    return which[keep], serving[keep]


def _window(ctx, kick_class: KickClass) -> tuple[int, int, tuple[float, float]]:
    """The fewest and most ticks a pass of this kick class may fly, and its apex window (m)."""
    w = ctx.resource(FlightChoice).windows[kick_class]
    return max(1, int(np.ceil(w.min_seconds / ctx.dt))), int(w.max_seconds / ctx.dt), (w.min_apex, w.max_apex)


def _longest(ctx) -> int:
    """The most ticks any pass may fly (how far a candidate launch is followed)."""
    return int(ctx.resource(FlightChoice).longest_seconds / ctx.dt)


def _placed_kick(ctx, spot: np.ndarray, hit: int, facing: float, here: np.ndarray) -> tuple[np.ndarray, HitWindow]:
    """A hit played at `facing` from where the player is (`here`), placed: its stand (the
    root's ground point at the S_B start) and its window (placed_kick)."""
    tables, physics = ctx.resource(MotionTables), ctx.resource(BallPhysics)
    db, pb = tables.db, tables.playback
    clip = int(db.hits.clip[hit])
    c, s = db.clip_turn(clip, facing)
    stand, positions, velocities = placed_kick(
        tables.positions, tables.root, _segment_first(tables, hit), int(db.hits.S_B_first[hit]),
        int(db.hits.S_B_last[hit]), int(db.hits.bone[hit]), int(db.clip_start[clip]), int(db.clip_start[clip + 1]),
        float(db.clips.fps[clip]), c, s, here, float(spot[0]), float(spot[1]), pb.spot_radius - pb.run_up_margin,
        physics.net_x, physics.net_height, physics.radius)
    return stand, HitWindow(positions, velocities)


@kernel
def placed_kick(positions, root, first, sb_first, sb_last, bone, clip_start, clip_stop, fps, c, s, here, sx, sz,
                radius, net_x, net_height, ball_radius):
    """(stand, window positions, window velocities) of a hit whose first played frame
    (`first`) has its root at `here`, turned by R(yaw) (c, s): the run-up starts from where
    the player stands, so the stand is where the root at the S_B start (sb_first) then
    lands. Moved where the run-up would carry the player too far: the root's path up to the
    contact (run-up and strike) within `radius` of its home spot (sx, sz) (after the contact
    player_motion holds the player inside), and the hit bone's whole S_B on its own side of
    the net, a ball's width from it (the player then starts its run-up from farther back)."""
    run_up = np.empty((sb_last + 1 - first, 3))
    for i in range(run_up.shape[0]):
        for a in range(3):
            run_up[i, a] = positions[first + i, root, a] - positions[sb_first, root, a]
    path = turned_vectors(run_up, c, s)   # from the S_B start, on the ground
    path[:, 1] = 0.0
    stand = here - path[0]                # the first frame's root on `here`
    stand = inside_radius(path, stand, sx, sz, radius)
    window, velocities = placed_joint(positions, clip_start, clip_stop, sb_first, sb_last + 1, bone, root, fps, c, s,
                                      stand[0], stand[2])
    if net_height > 0.0:
        side = 1.0 if sx > net_x else -1.0
        over = np.max(side * (net_x - window[:, 0])) + ball_radius   # > 0: past the net
        if over > 0.0:
            stand = stand + np.array([side * over, 0.0, 0.0])
            window, velocities = placed_joint(positions, clip_start, clip_stop, sb_first, sb_last + 1, bone, root, fps,
                                              c, s, stand[0], stand[2])
    return stand, window, velocities


@kernel
def inside_radius(path, stand, sx, sz, radius):
    """`stand` moved towards the spot (sx, sz) until the farthest of the root's `path`
    (displacements from the stand, (n, 3)) is within radius of it (four tries)."""
    for _ in range(4):
        best, k = -1.0, 0
        for i in range(path.shape[0]):
            reach = np.hypot(path[i, 0] + stand[0] - sx, path[i, 2] + stand[2] - sz)
            if reach > best:
                best, k = reach, i
        if best <= radius + 1e-9:
            break
        far = path[k] + stand - np.array([sx, 0.0, sz])
        stand = stand - far * (1.0 - radius / best)
    return stand


def _receiver_side(ctx, m: _Match, passer: Touch, receiver: int, launch: int) -> tuple[Kicker, int, np.ndarray]:
    """The receiver's kick (its hit chosen for its own kick, towards the player it sends the
    ball to): step 3's input; the fewest ticks the ball leaving on tick `launch` may fly
    (the receiver's swing, after whatever hit it still plays: a ball sent straight back
    to its passer waits for the passer's follow-through); the point it aims at."""
    position, touch = _touch_after(ctx, m, passer, receiver)
    recv = _kicker(ctx, m, receiver, position, touch, m.facing_from(receiver, passer.number), passer.number)
    tables = ctx.resource(MotionTables)
    busy = max(0, m.busy_until(receiver) - launch)
    lead = busy + int(tables.db.hits.S_B_last[recv.hit]) - _segment_first(tables, recv.hit) + 2
    next_target = m.ground(recv.target) + np.array([0.0, 0.5, 0.0])
    return recv, lead, next_target


@dataclass(frozen=True)
class Touch:
    """Who kicks: its number, its position in the sport's order, and the touch-th kick in a
    row its side makes with it."""
    number: int
    position: int
    touch: int


def _touch_after(ctx, m: _Match, passer: Touch, receiver: int) -> tuple[int, int]:
    """(order position, touch) of the receiver of `passer`'s kick."""
    order = ctx.resource(RallyRules).order
    touch = passer.touch + 1 if m.team(receiver) == m.team(passer.number) else 1
    return _position_after(order, passer.position, receiver), touch


def _serve(ctx, m: _Match, match: int, r) -> None:
    tables = ctx.resource(MotionTables)
    db = tables.db
    rules, flight, physics = ctx.resource(RallyRules), ctx.resource(FlightChoice), ctx.resource(BallPhysics)
    longest = _longest(ctx)
    order = rules.order
    server = Touch(number=order[r.turn % len(order)], position=r.turn % len(order), touch=1)
    s = _kicker(ctx, m, server.number, server.position, server.touch, m.home_yaw(server.number))
    receiver = s.target
    wait = int(round(rules.serve_delay_seconds / ctx.dt))  # the server holds the ball this long first
    recv, lead, next_target = _receiver_side(ctx, m, server, receiver, ctx.tick + 2 + wait)
    gain = ctx.resource(ContactModel).gain
    wanted = _wanted_height(ctx, recv.hit)

    min_ticks, max_ticks, apex = _window(ctx, s.kick_class)

    def planned(lift: Lift):   # step 3 over the longest flight, as every reception's (the next pass's class is not known)
        window = _lifted(recv, lift).window
        row = first_row if lift.height == 0.0 else choose(window, next_target, gain, physics, ctx.dt, longest)[0]
        return plan_pass(s.window, window, next_target, gain, physics, ctx.dt, flight.bounces,
                         rules.max_launch_speed[s.kick_class], max(min_ticks, lead), max_ticks, flight.rule,
                         flight.bounce_fraction, apex, receiver_row=row, memo=ctx.resource(FirstBounceMemo))

    first_row, _, _ = choose(recv.window, next_target, gain, physics, ctx.dt, longest)  # step 3, on the ground
    lift = _lift(ctx, recv, first_row, wanted)
    plan = planned(lift)
    if not isinstance(plan, SolveFailure) and plan.receiver_frame != first_row:  # the lifted window chose another row
        there = _lift(ctx, recv, plan.receiver_frame, wanted)
        if there.height < lift.height:
            lift, plan = there, planned(there)
    recv = _lifted(recv, lift)
    if isinstance(plan, SolveFailure):
        r.serve_tick = ctx.tick + 1 + int(rules.restart_delay_seconds / ctx.dt)
        return
    s_contact = int(db.hits.S_B_first[s.hit]) + plan.launch_frame
    launch = ctx.tick + 2 + wait + (s_contact - _segment_first(tables, s.hit))
    _queue_hit(ctx, m, server.number, s.hit, s.facing, s.stand, launch, s_contact)   # (first: the body check sees it)
    winner = _winner(ctx, m, server.number, receiver)
    target = plan.trajectory.target
    if winner:   # an ace: aimed beside the receiver, who lets it pass
        target = _beside(m.ground(receiver), target, tables.playback.winner_miss)
    request = _flight_request(ctx, plan.trajectory.p0, target, lead, s.kick_class,   # (step 4 as plan_pass solved it)
                              s.window.velocities[plan.launch_frame])
    found = request.solve(plan.travel_ticks) if winner else (plan.travel_ticks, plan.trajectory)
    if isinstance(found, SolveFailure):   # no ace beside the receiver: the serve is played to her
        winner, found = False, (plan.travel_ticks, plan.trajectory)
    _, (travel, trajectory) = _clearest(ctx, m, (server.number, s.hit, -1 if winner else receiver, recv,
                                                 plan.receiver_frame, lift), launch, found, request)
    ball = ctx.row_view(Ball, r.ball)
    ball.in_flight = False  # held by the server's pending hit
    ball.dead = False
    ctx.row_view(Position, r.ball).value = trajectory.p0
    ctx.row_view(Velocity, r.ball).value = 0.0
    kick = PasserKick(hit=s.hit, variant=s.variant, kick_class=s.kick_class, d_m=s.d_m, aim=s.aim)
    _commit(ctx, m, match, r, server, kick, recv, lift, plan.receiver_frame, launch, travel, trajectory, winner)


def _next_pass(ctx, m: _Match, match: int, r) -> None:
    tables, rules = ctx.resource(MotionTables), ctx.resource(RallyRules)
    db, pb = tables.db, tables.playback
    order = rules.order
    passer = Touch(number=order[r.turn % len(order)], position=r.turn % len(order), touch=int(r.touch))
    receiver = int(r.next_receiver)
    kick_class = KickClass(int(db.hits.kick_class[r.next_hit]))  # chosen for this kick when it was received
    kick = PasserKick(hit=int(r.next_hit), variant=int(r.next_variant), kick_class=kick_class, d_m=float(r.next_dm),
                      aim=float(r.next_aim))
    winner = _winner(ctx, m, passer.number, receiver)
    best = None
    tried: dict = {}   # a hit drawn again is the same reception: planned once
    for _ in range(1 + pb.body_retry_hits):  # a flight through somebody: the receiver tries another of its hits
        planned = _reception(ctx, m, r, passer, receiver, kick_class, winner, tried)
        if planned is not None and (best is None or planned[0] > best[0]):
            best = planned
        if best is not None and (best[0] >= pb.body_margin or winner or not np.isnan(best[1].d_m)):  # (a user's kick
            # is kept; a winner is played by nobody)
            break
    if best is not None and best[0] < pb.body_unplayable and not winner and _has_winners(ctx, m, passer.number, receiver):
        # an attack no reception meets without the ball going through the receiver: it is a winner
        winner = True
        best = _reception(ctx, m, r, passer, receiver, kick_class, winner, tried) or best
    if best is None:   # a dead ball: the pass in flight is the rally's last; the next serve is its receiver's
        r.state = SERVE
        r.turn = _position_after(order, passer.position, receiver)
        r.serve_tick = int(r.launch_tick) + 1 + int(rules.restart_delay_seconds / ctx.dt)   # (once it has arrived)
        ctx.row_view(PendingPass, int(r.pending)).last = True
        return
    _, recv, lift, f_h2, (travel, trajectory) = best
    _commit(ctx, m, match, r, passer, kick, recv, lift, f_h2, r.launch_tick, travel, trajectory, winner)


def _winner(ctx, m: _Match, passer: int, receiver: int) -> bool:
    """Whether this kick is a winner: an attack the receiver does not return."""
    return _has_winners(ctx, m, passer, receiver) and ctx.rng.random() < ctx.resource(RallyRules).winner_chance


def _has_winners(ctx, m: _Match, passer: int, receiver: int) -> bool:
    """Whether a kick from `passer` to `receiver` may be a winner: an attack, in a sport that has them."""
    return m.team(receiver) != m.team(passer) and ctx.resource(RallyRules).winner_chance > 0.0


def _reception(ctx, m: _Match, r, passer: Touch, receiver: int, kick_class: KickClass, winner: bool, tried: dict):
    """Steps 3-4 for the pass leaving now: (its least body clearance, the receiver's lifted
    side, the lift, the receiver's contact row, (ticks, Trajectory)), or None when no
    flight can be made. A winner is aimed winner_miss beside where the receiver's foot
    would meet it, and the receiver stands. `tried`: this pass's receptions so far, by what
    decides them (the generator's draws are made all the same, so what follows is too)."""
    recv, lead, next_target = _receiver_side(ctx, m, passer, receiver, int(r.launch_tick))
    wanted = _wanted_height(ctx, recv.hit)
    key = (recv.hit, recv.target, recv.facing, recv.stand.tobytes(), np.array([recv.d_m, recv.aim]).tobytes(), lead, wanted,
           winner)   # (as bytes, NaN equals NaN)
    if key not in tried:
        tried[key] = _planned_reception(ctx, m, r, passer, recv, lead, next_target, wanted, kick_class, winner)
    return tried[key]


def _planned_reception(ctx, m: _Match, r, passer: Touch, recv: Kicker, lead: int, next_target: np.ndarray,
                       wanted: float, kick_class: KickClass, winner: bool):
    """_reception's plan for the receiver's kick `recv` (_receiver_side's) met at ball height `wanted`."""
    phys = ctx.resource(BallPhysics)
    gain = ctx.resource(ContactModel).gain
    longest = _longest(ctx)
    receiver = recv.number
    f_h2, _, _ = choose(recv.window, next_target, gain, phys, ctx.dt, longest)  # step 3
    lift = _lift(ctx, recv, f_h2, wanted)                                        # in the air, as the sport wants
    recv = _lifted(recv, lift)
    r_window = recv.window
    p_h2 = ball_centre(r_window.positions[f_h2], r_window.velocities[f_h2], phys.radius)
    if winner:
        p_h2 = _beside(m.ground(receiver), p_h2, ctx.resource(MotionTables).playback.winner_miss)
    here = HitWindow(np.array([r.launch_bone]), np.array([r.launch_foot_velocity]))
    _, ticks, _ = choose(here, p_h2, gain, phys, ctx.dt, longest)
    request = _flight_request(ctx, np.array(r.launch_point), p_h2, lead, kick_class, np.array(r.launch_foot_velocity))
    found = request.solve(ticks)
    if isinstance(found, SolveFailure):
        return None
    gap, found = _clearest(ctx, m, (passer.number, r.next_hit, -1 if winner else receiver, recv, f_h2, lift),
                           r.launch_tick, found, request)
    return gap, recv, lift, f_h2, found


def _flight_request(ctx, p0: np.ndarray, target: np.ndarray, lead: int, kick_class: KickClass,
                    direction: np.ndarray) -> FlightRequest:
    """Step 4 for one launch and target: asked at preferred ticks, the exact flight nearest them
    (solve_nearest_time) within the kick class's window and no sooner than `lead` ticks,
    each flight time solved once (the body check's retries ask again with other times), the
    first-bounce times of each once in the world (FirstBounceMemo: every ground kick shares them)."""
    rules, flight, phys = ctx.resource(RallyRules), ctx.resource(FlightChoice), ctx.resource(BallPhysics)
    min_ticks, max_ticks, apex = _window(ctx, kick_class)
    return FlightRequest.of(p0, target, max(min_ticks, lead), max_ticks, ctx.dt, flight.bounces, phys,
                            rules.max_launch_speed[kick_class], flight.rule, flight.bounce_fraction, direction, apex,
                            SolvedTimes.up_to(max_ticks), ctx.resource(FirstBounceMemo))


def _beside(body: np.ndarray, point: np.ndarray, miss: float) -> np.ndarray:
    """`point` moved `miss` further out from `body`'s root, on the ground plane (a ball the
    player lets go passes beside it, not through it)."""
    out = (point - body) * np.array([1.0, 0.0, 1.0])
    n = float(np.linalg.norm(out))
    return point + (out / n if n > 1e-9 else np.array([1.0, 0.0, 0.0])) * miss


def _clearest(ctx, m: _Match, sides, launch: int, found, request: FlightRequest):
    """The flight `found` (ticks, Trajectory) leaving on tick `launch` if the ball clears
    every body on its way by body_margin, else the first of the flight times
    body_retry_ticks away (request.solve(preferred ticks)) that does, or the clearest of
    them: (least clearance, flight). The bodies are the players (engine.motion.planned_bodies),
    each as it will be (bodies_as_queued): playing on what it plays now, then the hit queued
    for it; the receiver playing its new hit into the contact (its row replaced, as each
    flight times it). Left out: the passer's and receiver's kicking legs own_contact_frames
    from their contacts. A flight that clears every body by body_margin reports body_margin
    (how much more does not matter). sides: (passer, its hit, receiver (-1: nobody plays
    it), _receiver_side's hit side, the receiver's contact row of its S_B, its Lift). The
    search is one kernel (clearest_flight)."""
    t, feet = ctx.resource(MotionTables), ctx.resource(FootTables)
    db, pb = t.db, t.playback
    passer, passer_hit, receiver, recv, receiver_row, lift = sides
    numbers = sorted(m.entity)
    rows = np.array([[m.plan_row[n], m.state_row[n], m.lift_row[n]] for n in numbers], np.int64)
    bodies = bodies_as_queued(rows, ctx.columns(PoseState), ctx.columns(HitPlan), ctx.columns(KickLift))
    travel, trajectory = found
    queued = _hit_planned(t, recv.hit, recv.facing, recv.stand, launch + travel,   # (its contact on this flight's arrival)
                          int(db.hits.S_B_first[recv.hit]) + receiver_row, lift)
    receiver_plan = (queued.first, queued.last, queued.start_tick, queued.yaw, queued.pivot, queued.anchor,
                     queued.lift, queued.lift_leg, np.array(queued.lift_ticks, np.int64))
    legs = np.stack([_kicking_leg(feet, int(db.hits.bone[recv.hit])), _kicking_leg(feet, int(db.hits.bone[passer_hit]))])
    body = (t.positions, t.parents, t.body_bones, t.root, t.reach_from_root, t.root_height, t.root_across, t.frame_extent,
            feet.legs, feet.moves_with_ankle, feet.params.max_reach, feet.slack)
    gap, which, ticks, v0, t1 = clearest_flight(
        trajectory.p0, trajectory.v0, travel, np.array(pb.body_retry_ticks, np.int64), request.args, launch, ctx.tick,
        bodies, numbers.index(receiver) if receiver in numbers else -1, receiver_plan, numbers.index(passer),
        pb.own_contact_frames, legs, body, pb.body_margin)
    return gap, (found if which < 0 else (ticks, request.trajectory(ticks, v0, t1)))


@kernel
def clearest_flight(p0, v0, travel, shifts, request, launch, now_tick, bodies, receiver, receiver_plan, passer,
                    own_frames, legs, body, margin):
    """_clearest's search: (least clearance, which flight (-1: the one found, else the one
    returned), its ticks, v0 and first bounce time). `request`: FlightRequest.args (its
    retries leave from its p0, the found flight's); `bodies`: bodies_as_queued's arrays;
    `receiver_plan`: the receiver's hit as _hit_planned queues it for the found flight
    (first, last, start_tick, yaw, pivot, anchor, lift, lift_leg, lift_ticks), a later or
    earlier arrival moving its ticks with it; receiver and passer: their rows (-1: none);
    legs: their kicking legs, (2, joints); body: the tables least_clearance reads."""
    n = bodies[0].shape[0]
    own_from, own_to, own = np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros((n, legs.shape[1]), np.bool_)
    sides = (receiver, receiver_plan, travel, passer, own_frames, legs, own_from, own_to, own)
    phys, dt = request[6], request[4]
    best_gap = flight_clearance(p0, v0, travel, launch, now_tick, bodies, sides, body, phys, dt, margin)
    which, best_ticks, best_v0, best_t1 = -1, travel, v0, -1.0
    tried = np.full(shifts.shape[0] + 1, -1, np.int64)   # (a time asked for may come back to one already checked)
    tried[0] = travel
    for k in range(shifts.shape[0]):
        if best_gap >= margin:
            break
        status, ticks, other_v0, t1 = nearest_time(request, travel + shifts[k])
        if status != Status.OK or np.any(tried[:k + 1] == ticks):
            continue
        tried[k + 1] = ticks
        gap = flight_clearance(request[0], other_v0, ticks, launch, now_tick, bodies, sides, body, phys, dt, margin)
        if gap > best_gap:
            which, best_gap, best_ticks, best_v0, best_t1 = k, gap, ticks, other_v0, t1
    return best_gap, which, best_ticks, best_v0, best_t1


@kernel
def flight_clearance(p0, v0, travel, launch, now_tick, bodies, sides, body, phys, dt, margin):
    """The least clearance (m, ball surface to bone) of the flight leaving p0 at v0 on tick
    `launch` for `travel` ticks, or margin if it clears every body by that: the receiver's
    row of `bodies` replaced by its hit met on this arrival, the kicking legs left out
    near the contacts (clearest_flight's `sides`)."""
    receiver, plan, planned_travel, passer, own_frames, legs, own_from, own_to, own = sides
    first, last, start_tick, yaw, pivot, anchor, correction, corrected_by, lift, lift_leg, lift_ticks = bodies
    (positions, parents, bones, root, extent, root_height, root_across, frame_extent, feet_legs, moves_with_ankle,
     max_reach, slack) = body
    ball, _ = sample_path(p0, v0, phys, dt, travel)
    near = min(own_frames, travel)
    if receiver >= 0:   # its hit as _queue_hit will queue it, the contact on the arrival
        late = travel - planned_travel
        first[receiver, QUEUED], last[receiver, QUEUED], start_tick[receiver] = plan[0], plan[1], plan[2] + late
        yaw[receiver, QUEUED], pivot[receiver, QUEUED], anchor[receiver, QUEUED] = plan[3], plan[4], plan[5]
        lift[receiver, QUEUED], lift_leg[receiver, QUEUED] = plan[6], plan[7]
        lift_ticks[receiver, QUEUED] = plan[8] + late
        own_from[receiver], own_to[receiver], own[receiver] = travel - near, travel + 1, legs[0]
    if passer != receiver:
        own_from[passer], own_to[passer], own[passer] = 0, near + 1, legs[1]
    enough = margin + phys.radius   # ball centre to bone
    least = least_clearance(ball, launch + np.arange(travel + 1), positions, now_tick, first, last, start_tick, yaw,
                            pivot, anchor, correction, corrected_by, lift, lift_leg, lift_ticks, own_from, own_to, own,
                            parents, bones, root, extent, root_height, root_across, frame_extent, enough, feet_legs,
                            moves_with_ankle, max_reach, slack)
    return margin if least >= enough else least - phys.radius


@dataclass(frozen=True)
class HitPlanned:
    """A hit as queued (HitPlan's placement and lift): frame `first` drawn on start_tick, on
    to `last`; the lift's leg raised by warp_weight x lift between lift_ticks (from, peak, to)."""
    first: int
    last: int
    start_tick: int     # -1: none queued
    yaw: float
    pivot: np.ndarray
    anchor: np.ndarray
    lift: float = 0.0
    lift_leg: int = -1
    lift_ticks: tuple[int, int, int] = (0, 0, 0)


@kernel
def bodies_as_queued(rows, pose_state, hit_plan, kick_lift):
    """The players whose (HitPlan, PoseState, KickLift) rows are `rows` (players, 3) as the
    body check sees them (PlannedBodies' first, last, start_tick, yaw, pivot, anchor,
    correction, corrected_by, lift, lift_leg, lift_ticks): playing on what they play now
    (this tick's player_motion draws the frame after PoseState's, on to its hit's end or its
    next jump, its run-up's correction included) and then the hit their HitPlans have
    queued. The component arguments are their columns in declared order."""
    frame, mode, _, segment_last, jump_from, _, _, yaw, pivot, anchor, correction, corrected_by, _ = pose_state
    (hp_start_tick, hp_first, hp_last, _, _, _, hp_yaw, hp_pivot, hp_anchor, hp_lift, hp_lift_leg, hp_lift_from_tick,
     hp_lift_peak_tick, hp_lift_to_tick, _) = hit_plan
    kl_height, kl_leg, kl_from_tick, kl_peak_tick, kl_to_tick = kick_lift
    n = rows.shape[0]
    first, last, start = np.empty((n, 2), np.int64), np.empty((n, 2), np.int64), np.empty(n, np.int64)
    turned, about, put = np.empty((n, 2)), np.empty((n, 2, 3)), np.empty((n, 2, 3))
    left, by = np.empty((n, 3)), np.empty(n, np.int64)
    raised, leg, ticks = np.empty((n, 2)), np.empty((n, 2), np.int64), np.empty((n, 2, 3), np.int64)
    for i in range(n):
        hp, ps, kl = rows[i, 0], rows[i, 1], rows[i, 2]
        end = segment_last[ps] if mode[ps] == HIT else jump_from[ps]
        first[i, PLAYING], last[i, PLAYING] = frame[ps] + 1, max(end, frame[ps] + 1)
        first[i, QUEUED], last[i, QUEUED], start[i] = hp_first[hp], hp_last[hp], hp_start_tick[hp]
        turned[i, PLAYING], turned[i, QUEUED] = yaw[ps], hp_yaw[hp]
        about[i, PLAYING], about[i, QUEUED] = pivot[ps], hp_pivot[hp]
        put[i, PLAYING], put[i, QUEUED] = anchor[ps], hp_anchor[hp]
        left[i], by[i] = correction[ps], corrected_by[ps]
        raised[i, PLAYING], raised[i, QUEUED] = kl_height[kl], hp_lift[hp]
        leg[i, PLAYING], leg[i, QUEUED] = kl_leg[kl], hp_lift_leg[hp]
        ticks[i, PLAYING, 0], ticks[i, PLAYING, 1], ticks[i, PLAYING, 2] = kl_from_tick[kl], kl_peak_tick[kl], kl_to_tick[kl]
        ticks[i, QUEUED, 0], ticks[i, QUEUED, 1], ticks[i, QUEUED, 2] = \
            hp_lift_from_tick[hp], hp_lift_peak_tick[hp], hp_lift_to_tick[hp]
    return first, last, start, turned, about, put, left, by, raised, leg, ticks


def _leg_of(feet: FootTables, bone: int) -> int:
    """The FootTables.legs row whose foot holds the hit bone."""
    return 0 if feet.moves_with_ankle[0, bone] else 1


def _kicking_leg(feet: FootTables, bone: int) -> np.ndarray:
    """(joints,) bool: the leg (thigh, shin and foot) that holds the hit bone."""
    return feet.whole_legs[_leg_of(feet, bone)]


@dataclass(frozen=True)
class PasserKick:
    """The kick a pass leaves with: the passer's hit section and its directional variant,
    its class, and the user's D_m and aim that chose it (NaN: the tactics)."""
    hit: int
    variant: int
    kick_class: KickClass
    d_m: float
    aim: float


def _commit(ctx, m: _Match, match: int, r, passer: Touch, kick: PasserKick, recv: Kicker, lift: Lift,
            receiver_row: int, launch: int, travel: int, trajectory, winner: bool) -> None:
    """Queue the receiver's hit (step 5), spawn the PendingPass, and note where the next pass
    leaves and to whom. recv = _receiver_side's, lifted by `lift`."""
    db = ctx.resource(MotionTables).db
    rules = ctx.resource(RallyRules)
    receiver = recv.number
    r_contact = int(db.hits.S_B_first[recv.hit]) + receiver_row
    arrival = launch + travel
    scorer = m.team(passer.number)
    if not winner:
        _queue_hit(ctx, m, receiver, recv.hit, recv.facing, recv.stand, arrival, r_contact, ball_from=passer.number,
                   lift=lift)
    pending = ctx.commands.spawn({PendingPass: {
        "passer": m.entity[passer.number], "receiver": m.entity[receiver], "ball": r.ball, "launch_tick": launch,
        "arrival_tick": arrival, "p0": trajectory.p0, "v0": trajectory.v0, "target": trajectory.target,
        "bounces": trajectory.bounces, "receiver_joint": -1 if winner else int(db.hits.bone[recv.hit]),
        "receiver_frame": r_contact}})
    ctx.events(PassPlanned).emit(pending_pass=pending, match=match, passer=passer.number, receiver=receiver,
                                 hit=kick.hit, variant=kick.variant, kick_class=int(kick.kick_class), d_m=kick.d_m,
                                 aim=kick.aim, receiver_joint=-1 if winner else int(db.hits.bone[recv.hit]),
                                 launch_tick=launch, arrival_tick=arrival, bounces=trajectory.bounces,
                                 point_to=scorer if winner else -1)
    r.passes += 1
    if winner:  # the receiver lets it go: the ball flies on to the floor; the scorers serve next
        if not np.isnan(recv.d_m):  # a user's kick chosen for the receiver waits for its next touch
            choice = ctx.row_view(KickChoice, m.entity[receiver])
            choice.hit, choice.d_m, choice.aim = recv.hit, recv.d_m, recv.aim
        score = r.score
        score[scorer] += 1
        r.score, r.rallies, r.state = score, r.rallies + 1, SERVE
        r.turn = _first_kick_of(m, rules.order, scorer)
        r.serve_tick = arrival + 1 + int(rules.restart_delay_seconds / ctx.dt)
        return
    r.state, r.pending = PLAY, pending
    r.turn, r.touch = _touch_after(ctx, m, passer, receiver)
    r.launch_tick = arrival
    r.launch_point = trajectory.target
    r.launch_bone = recv.window.positions[receiver_row]
    r.launch_foot_velocity = recv.window.velocities[receiver_row]
    r.next_hit, r.next_variant, r.next_dm, r.next_aim = recv.hit, recv.variant, recv.d_m, recv.aim
    r.next_receiver = recv.target


def _first_kick_of(m: _Match, order: tuple, team: int) -> int:
    """The position in the order where `team`'s run of kicks starts (where it serves from)."""
    teams = [m.team(i) for i in order]
    for k in range(len(order)):
        if teams[k] == team and teams[k - 1] != team:
            return k
    return 0
