"""Plan phase: a pending pass whose launch tick has come puts its ball on p0 with v0."""


from components.ball import Ball, PassLaunched
from components.body import Position, Velocity
from components.passes import PendingPass
from engine.ecs import system


@system(reads=(PendingPass,), writes=(Ball, Position, Velocity), emits=(PassLaunched,))
def launch_passes(ctx):
    q = ctx.query(PendingPass)
    rows = q.rows[PendingPass]
    due = ctx.where(q, PendingPass.launch_tick, ctx.tick)
    if not due.shape[0]:
        return
    balls = ctx.column(PendingPass.ball)[rows[due]]
    ball_rows, pos_rows, vel_rows = (ctx.rows_of(c, balls) for c in (Ball, Position, Velocity))
    ctx.column(Position.value)[pos_rows] = ctx.column(PendingPass.p0)[rows[due]]
    ctx.column(Velocity.value)[vel_rows] = ctx.column(PendingPass.v0)[rows[due]]
    ctx.column(Ball.in_flight)[ball_rows] = True
    ctx.column(Ball.dead)[ball_rows] = False
    ctx.events(PassLaunched).emit_many(pending_pass=q.entities[due], ball=balls, tick=ctx.tick)
