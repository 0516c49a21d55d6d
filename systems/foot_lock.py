"""Motion phase, after player_motion: planted feet stay where they were planted
(engine.motion.foot_ik.lock_feet). The steering that keeps players on their spots and turns
them to their next hit moves the whole body; without this it would drag the planted foot
along."""


from components.players import DrawnPose, FootLock, PoseState
from engine.ecs import system
from engine.ecs.jit import kernel
from engine.motion.foot_ik import FootTables, lock_feet


@kernel
def foot_lock_kernel(rows_ps, rows_dp, rows_fl, frame, shown_joints, target, weight, locked, shown, planted, legs,
                     moves_with_ankle, step, max_reach, max_slip, floor):
    for i in range(rows_ps.shape[0]):
        ps, dp, fl = rows_ps[i], rows_dp[i], rows_fl[i]
        lock_feet(shown_joints[dp], planted[frame[ps]], target[fl], weight[fl], locked[fl], shown[fl], legs,
                  moves_with_ankle, step, max_reach, max_slip, floor)


@system(reads=(PoseState,), writes=(DrawnPose, FootLock), resources=(FootTables,))
def foot_lock(ctx):
    q = ctx.query(PoseState, DrawnPose, FootLock)
    if not len(q):
        return
    t = ctx.resource(FootTables)
    foot_lock_kernel(q.rows[PoseState], q.rows[DrawnPose], q.rows[FootLock], ctx.column(PoseState.frame),
                     ctx.column(DrawnPose.joints), *ctx.columns(FootLock), t.planted, t.legs, t.moves_with_ankle,
                     ctx.dt / t.params.blend_seconds, t.params.max_reach, t.params.max_slip, t.params.floor)
