"""Sensor phase: the user's joint samples of this tick go through the online hit detector;
each kick it cuts out is matched to a database hit section (D_m), which the user's player
plays at its next touch (KickChoice) towards the player its aim picks (systems/rally), and
is announced (UserKickDetected).

Input channel UserJoints: one record per sensor sample, its time and the root, left hip,
right hip, left foot and right foot positions (x, y, z) in metres, Y up, and the seat of
the user whose sensor sent it (the player with that UserStream seat plays its kicks).
"""


from components.user import KickChoice, UserJoints, UserKickDetected, UserStream
from engine.ecs import system
from engine.motion.kick_matching import KickMatcher, match_kick
from engine.motion.online_hits import OnlineHitDetector, analysis_gate, take_stream_samples


@system(writes=(UserStream, KickChoice), emits=(UserKickDetected,), inputs=(UserJoints,), resources=(KickMatcher,))
def user_ingest(ctx):
    samples = ctx.inputs(UserJoints)
    if not samples.shape[0]:
        return
    k = ctx.resource(KickMatcher)
    seats = samples["seat"]
    present = sorted(set(seats.tolist()))
    stream = ctx.cached("stream", lambda: tuple(ctx.column(f) for f in TAKEN))
    half, threshold = analysis_gate(k.spec.hit)
    for seat in present:   # each user's samples, seats in order
        user = ctx.find(UserStream.seat, seat)
        if user is None:
            continue  # nobody is driven from this seat: the samples are recorded and ignored
        mine = samples if len(present) == 1 else samples[seats == seat]   # (one seat, the usual case: no mask)
        taken, due = take_stream_samples(mine["t"], mine["joints"], ctx.row_of(UserStream, user), *stream, 1.0 / ctx.dt,
                                         half, threshold)
        if not due:
            continue   # (most samples: a kernel takes them, and no analysis is due)
        state = ctx.row_copy(UserStream, user)   # read often by the analysis: plain attributes, stored back below
        detector = OnlineHitDetector(k.spec.hit, 1.0 / ctx.dt, k.spec.motion_samples, k.leg_length,
                                     k.spec.matching.calibration_seconds, k.spec.facing_seconds, state)
        kicks = detector.analyse() + [kick for t, joints in zip(mine["t"][taken:].tolist(), mine["joints"][taken:])
                                      for kick in detector.push(t, joints)]
        state.write_back()
        for kick in kicks:
            m = match_kick(k.db, kick.features, k.spec.matching, k.spec.mirror_prefixes)
            if m is None:
                continue
            choice = ctx.row_view(KickChoice, user)
            choice.hit, choice.d_m, choice.aim = m.hit, m.D_m, m.aim
            ctx.events(UserKickDetected).emit(
                player=user, tick=ctx.tick, first_frame=kick.first_frame, last_frame=kick.last_frame,
                foot=0 if kick.foot == "left" else 1, v_max=kick.v_max, hit=m.hit, variant=m.variant,
                d_m=m.D_m, aim=m.aim)


# take_stream_samples' columns, in its order
TAKEN = (UserStream.frames, UserStream.last_joints, UserStream.has_last, UserStream.count, UserStream.base,
         UserStream.start_time, UserStream.last_time, UserStream.rejected, UserStream.scale, UserStream.reported_left,
         UserStream.reported_right)
