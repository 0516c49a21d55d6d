"""Motion phase, after player_motion and before foot_lock: a kick planned to meet the ball
in the air lifts its kicking leg (engine.motion.motion_warp): the displacement map's
weight on this tick times the lift of the hit started (KickLift), by IK on the shown pose. The map is in ticks,
so the leg comes down smoothly whatever is played after the hit."""

from functools import partial

from components.players import DrawnPose, KickLift
from engine.ecs import system
from engine.ecs.jit import row_kernel
from engine.motion.foot_ik import FootTables
from engine.motion.motion_warp import lift_leg, lift_weight


@row_kernel
def kick_warp_kernel(height, lifted_leg, from_tick, peak_tick, to_tick, shown_joints, legs, moves_with_ankle,
                     max_reach, tick, rows):
    """Every player of `rows` (its rows of KickLift, DrawnPose): its kicking leg lifted."""
    rows_kl, rows_dp = rows
    for i in range(rows_kl.shape[0]):
        kl, dp = rows_kl[i], rows_dp[i]
        leg = lifted_leg[kl]
        w = lift_weight(tick, height[kl], leg, from_tick[kl], peak_tick[kl], to_tick[kl])   # 0 outside the map
        if w > 0.0:
            lift_leg(shown_joints[dp], legs[leg], moves_with_ankle[leg], w * height[kl], max_reach)


@system(reads=(KickLift,), writes=(DrawnPose,), resources=(FootTables,), per_row=(KickLift, DrawnPose))
def kick_warp(ctx, rows):
    t = ctx.resource(FootTables)
    run = ctx.cached("kernel", lambda: partial(   # every argument but the tick and the rows, bound until a structural change
        kick_warp_kernel, *ctx.columns(KickLift), ctx.column(DrawnPose.joints), t.legs, t.moves_with_ankle,
        t.params.max_reach))
    run(ctx.tick, rows)
