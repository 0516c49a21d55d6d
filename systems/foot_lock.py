"""Motion phase, after player_motion and kick_warp: planted feet stay where they were
planted (engine.motion.foot_ik.lock_feet). The steering that keeps players on their spots
and turns them to their next hit moves the whole body; without this it would drag the
planted foot along. A foot kick_warp is lifting is not planted, whatever the clip has: the
lock would pull it back down against the lift, and the knee would snap when it let go."""

from functools import partial

import numba
import numpy as np

from components.players import DrawnPose, FootLock, KickLift, PoseState
from engine.ecs import system
from engine.ecs.jit import chunk, parallel_kernel, row_kernel
from engine.motion.foot_ik import FootTables, lock_feet
from engine.motion.motion_warp import lift_weight


@row_kernel
def foot_lock_kernel(frame, shown_joints, target, weight, locked, lift_height, lift_leg, lift_from_tick, lift_peak_tick,
                     lift_to_tick, planted, legs, moves_with_ankle, step, max_reach, max_slip, floor, max_pivot,
                     release_lift, tick, rows):
    """Every player of `rows` (its rows of LOCKED): its planted feet held."""
    rows_ps, rows_dp, rows_fl, rows_kl = rows
    down = np.empty(2, np.bool_)
    for i in range(rows_ps.shape[0]):
        ps, dp, fl, kl = rows_ps[i], rows_dp[i], rows_fl[i], rows_kl[i]
        down[0], down[1] = planted[frame[ps], 0], planted[frame[ps], 1]
        if lift_weight(tick, lift_height[kl], lift_leg[kl], lift_from_tick[kl], lift_peak_tick[kl], lift_to_tick[kl]) > 0:
            down[lift_leg[kl]] = False
        lock_feet(shown_joints[dp], down, target[fl], weight[fl], locked[fl], legs, moves_with_ankle, step,
                  max_reach, max_slip, floor, max_pivot, release_lift)


@parallel_kernel
def foot_lock_in_chunks(chunks, frame, shown_joints, target, weight, locked, lift_height, lift_leg, lift_from_tick,
                        lift_peak_tick, lift_to_tick, planted, legs, moves_with_ankle, step, max_reach, max_slip, floor,
                        max_pivot, release_lift, tick, rows):
    """foot_lock_kernel on every core, over `chunks` shares of the rows (ctx.row_chunks)."""
    for c in numba.prange(chunks):
        lo, hi = chunk(c, chunks, rows[0].shape[0])
        foot_lock_kernel(frame, shown_joints, target, weight, locked, lift_height, lift_leg, lift_from_tick,
                         lift_peak_tick, lift_to_tick, planted, legs, moves_with_ankle, step, max_reach, max_slip, floor,
                         max_pivot, release_lift, tick, (rows[0][lo:hi], rows[1][lo:hi], rows[2][lo:hi], rows[3][lo:hi]))


LOCKED = (PoseState, DrawnPose, FootLock, KickLift)   # the kernel's rows, in order


@system(reads=(PoseState, KickLift), writes=(DrawnPose, FootLock), resources=(FootTables,), per_row=LOCKED)
def foot_lock(ctx, rows):
    t = ctx.resource(FootTables)
    run = ctx.cached("kernel", lambda: partial(   # every argument but the tick and the rows, bound until a structural change
        foot_lock_kernel, ctx.column(PoseState.frame), ctx.column(DrawnPose.joints), *ctx.columns(FootLock),
        *ctx.columns(KickLift), t.planted, t.legs, t.moves_with_ankle, ctx.dt / t.params.blend_seconds,
        t.params.max_reach, t.params.max_slip, t.params.floor, t.params.max_pivot, t.params.release_lift))
    if ctx.row_chunks:
        foot_lock_in_chunks(ctx.row_chunks, *run.args, ctx.tick, rows)
    else:
        run(ctx.tick, rows)
