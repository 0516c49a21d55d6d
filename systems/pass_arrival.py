"""Rules phase: a pending pass whose ball has reached its arrival time is consumed.

After tick t's ball phase the world is at time (t + 1) dt, so a pass with arrival tick A
arrives in tick A - 1: BallArrived reports the miss distance and the pass is despawned
through the command buffer. A winner's ball (nobody plays it) is dead from then on, and so
is the ball of a rally's last pass (PendingPass.last: its receiver met it, and no pass
from there could be planned).
"""

import numpy as np

from components.ball import Ball, BallArrived
from components.body import Position
from components.passes import PendingPass
from components.players import DrawnPose, PoseState
from engine.ball.ballistics import BallPhysics
from engine.ecs import system
from engine.ecs.jit import kernel


@kernel
def measure_arrivals(done, pass_rows, target, receiver_joint, receiver_frame, last, ball_at, ball_rows, pose_rows,
                     state_rows, joints, frame, dead, radius, error, contact, frame_error):
    """For each arriving pass i (its row pass_rows[done[i]]; its ball's and receiver's rows
    given): the ball's miss of the target, its contact error (the ball's surface to the
    receiver's hit bone; NaN for a winner) and the receiver's frame error. A winner's ball,
    and a rally's last pass's, is dead from now on."""
    for i in range(done.shape[0]):
        r = pass_rows[done[i]]
        p = ball_at[i]
        error[i] = np.sqrt((p[0] - target[r, 0]) ** 2 + (p[1] - target[r, 1]) ** 2 + (p[2] - target[r, 2]) ** 2)
        j = receiver_joint[r]
        if j < 0:   # a winner: nobody plays it
            dead[ball_rows[i]] = True
            contact[i], frame_error[i] = np.nan, 0
            continue
        bone = joints[pose_rows[i], j]
        contact[i] = np.sqrt((p[0] - bone[0]) ** 2 + (p[1] - bone[1]) ** 2 + (p[2] - bone[2]) ** 2) - radius
        frame_error[i] = frame[state_rows[i]] - receiver_frame[r]
        if last[r]:
            dead[ball_rows[i]] = True


@system(reads=(PendingPass, Position, DrawnPose, PoseState), writes=(Ball,), emits=(BallArrived,),
        resources=(BallPhysics,), commands=True)
def pass_arrival(ctx):
    q = ctx.query(PendingPass)
    rows = q.rows[PendingPass]
    done = ctx.where(q, PendingPass.arrival_tick, ctx.tick + 1)
    if not done.shape[0]:
        return
    balls = ctx.column(PendingPass.ball)[rows[done]]
    played = ctx.column(PendingPass.receiver_joint)[rows[done]] >= 0   # a winner's receiver plays no hit
    receivers = ctx.column(PendingPass.receiver)[rows[done]][played]
    pose_rows, state_rows = np.full(done.shape[0], -1, np.int32), np.full(done.shape[0], -1, np.int32)
    pose_rows[played], state_rows[played] = ctx.rows_of(DrawnPose, receivers), ctx.rows_of(PoseState, receivers)
    ball_at = ctx.column(Position.value)[ctx.rows_of(Position, balls)]
    error, contact = np.empty(done.shape[0]), np.empty(done.shape[0])
    frame_error = np.empty(done.shape[0], np.int64)
    measure_arrivals(done, rows, ctx.column(PendingPass.target), ctx.column(PendingPass.receiver_joint),
                     ctx.column(PendingPass.receiver_frame), ctx.column(PendingPass.last), ball_at,
                     ctx.rows_of(Ball, balls), pose_rows, state_rows,
                     ctx.column(DrawnPose.joints), ctx.column(PoseState.frame), ctx.column(Ball.dead),
                     ctx.resource(BallPhysics).radius, error, contact, frame_error)
    ctx.events(BallArrived).emit_many(pending_pass=q.entities[done], ball=balls, tick=ctx.tick + 1, error=error,
                                      contact_error=contact, frame_error=frame_error)
    ctx.commands.despawn(q.entities[done])
