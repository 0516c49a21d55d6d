"""Motion phase, after player_motion and before foot_lock: a kick planned to meet the ball
in the air lifts its kicking leg (engine.motion.motion_warp): the displacement map's
weight on this tick times the planned lift, by IK on the shown pose. The map is in ticks,
so the leg comes down smoothly whatever is played after the hit."""

from components.players import DrawnPose, HitPlan
from engine.ecs import system
from engine.ecs.jit import kernel
from engine.motion.foot_ik import FootTables
from engine.motion.motion_warp import lift_leg, warp_weight


@kernel
def kick_warp_kernel(rows_hp, rows_dp, lift, leg_of, from_tick, peak_tick, to_tick, shown_joints, legs,
                     moves_with_ankle, max_reach, tick):
    for i in range(rows_hp.shape[0]):
        hp, dp = rows_hp[i], rows_dp[i]
        leg = leg_of[hp]
        if lift[hp] == 0.0 or leg < 0:
            continue
        w = warp_weight(tick, from_tick[hp], peak_tick[hp], to_tick[hp])   # 0 outside the map
        if w > 0.0:
            lift_leg(shown_joints[dp], legs[leg], moves_with_ankle[leg], w * lift[hp], max_reach)


@system(reads=(HitPlan,), writes=(DrawnPose,), resources=(FootTables,))
def kick_warp(ctx):
    q = ctx.query(HitPlan, DrawnPose)
    if not len(q):
        return
    t = ctx.resource(FootTables)
    kick_warp_kernel(q.rows[HitPlan], q.rows[DrawnPose], ctx.column(HitPlan.lift), ctx.column(HitPlan.lift_leg),
                     ctx.column(HitPlan.lift_from_tick), ctx.column(HitPlan.lift_peak_tick),
                     ctx.column(HitPlan.lift_to_tick), ctx.column(DrawnPose.joints), t.legs, t.moves_with_ankle,
                     t.params.max_reach, ctx.tick)
