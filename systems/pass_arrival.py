"""Rules phase: a pending pass whose ball has reached its arrival time is consumed.

After tick t's ball phase the world is at time (t + 1) dt, so a pass with arrival tick A
arrives in tick A - 1: BallArrived reports the miss distance and the pass is despawned
through the command buffer. A winner's ball (nobody plays it) is dead from then on.
"""

import numpy as np

from components.ball import Ball, BallArrived
from components.body import Position
from components.passes import PendingPass
from components.players import DrawnPose, PoseState
from engine.ball.ballistics import BallPhysics
from engine.ecs import system


@system(reads=(PendingPass, Position, DrawnPose, PoseState), writes=(Ball,), emits=(BallArrived,),
        resources=(BallPhysics,), commands=True)
def pass_arrival(ctx):
    q = ctx.query(PendingPass)
    rows = q.rows[PendingPass]
    done = ctx.where(q, PendingPass.arrival_tick, ctx.tick + 1)
    if not done.shape[0]:
        return
    balls = ctx.column(PendingPass.ball)[rows[done]]
    ball_rows = ctx.rows_of(Position, balls)
    ball_at = ctx.column(Position.value)[ball_rows]
    error = np.linalg.norm(ball_at - ctx.column(PendingPass.target)[rows[done]], axis=1)
    contact = np.full(done.shape[0], np.nan)
    frame_error = np.zeros(done.shape[0], np.int64)
    receivers = ctx.column(PendingPass.receiver)[rows[done]]
    joints = ctx.column(PendingPass.receiver_joint)[rows[done]]
    has = np.flatnonzero(joints >= 0)
    ctx.column(Ball.dead)[ctx.rows_of(Ball, balls[joints < 0])] = True   # a winner: nobody plays it
    if has.shape[0]:
        pose_rows = ctx.rows_of(DrawnPose, receivers[has])
        bones = ctx.column(DrawnPose.joints)[pose_rows, joints[has]]
        contact[has] = np.linalg.norm(ball_at[has] - bones, axis=1) - ctx.resource(BallPhysics).radius
        shown = ctx.column(PoseState.frame)[ctx.rows_of(PoseState, receivers[has])]
        frame_error[has] = shown - ctx.column(PendingPass.receiver_frame)[rows[done[has]]]
    ctx.events(BallArrived).emit_many(pending_pass=q.entities[done], ball=balls, tick=ctx.tick + 1, error=error,
                                      contact_error=contact, frame_error=frame_error)
    ctx.commands.despawn(q.entities[done])
