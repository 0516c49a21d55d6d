"""Sensor phase: the user's joint samples of this tick go through the online hit detector;
each kick it cuts out is matched to a database hit section (D_m), which the user's player
plays at its next touch (KickChoice), and is announced (UserKickDetected).

Input channel `user_joints`: one record per sensor sample, [time in seconds, then the root,
left hip, right hip, left foot and right foot positions (x, y, z) in metres, Y up].
"""

from components.user import KickChoice, UserKickDetected, UserStream
from engine.ecs import system
from engine.motion.kick_matching import hit_sides, match_kick
from engine.motion.online_hits import JOINTS, OnlineHitDetector

USER_RECORD = 1 + 3 * len(JOINTS)


@system(reads=(), writes=(UserStream, KickChoice), emits=(UserKickDetected,), inputs=("user_joints",))
def user_ingest(ctx):
    samples = ctx.inputs("user_joints")
    if not samples.shape[0]:
        return
    q = ctx.query(UserStream, KickChoice)
    if not len(q):
        return  # nobody is driven by the user: the samples are recorded and ignored
    user = int(q.entities[0])
    k = ctx.resource("kick_matcher")
    detector = OnlineHitDetector(k.spec.hit, 1.0 / ctx.dt, k.spec.motion_samples, k.leg_length,
                                 k.spec.matching.calibration_seconds, ctx.row_view(UserStream, user))
    for sample in samples:
        for kick in detector.push(float(sample[0]), sample[1:].reshape(len(JOINTS), 3)):
            m = match_kick(k.db, kick.features, k.spec.matching, k.spec.mirror_prefixes)
            if m is None:
                continue
            choice = ctx.row_view(KickChoice, user)
            choice.hit, choice.d_m = m.hit, m.D_m
            ctx.events(UserKickDetected).emit(
                player=user, tick=ctx.tick, first_frame=kick.first_frame, last_frame=kick.last_frame,
                foot=0 if kick.foot == "left" else 1, v_max=kick.features.v_max, hit=m.hit, variant=m.variant,
                d_m=m.D_m)


class KickMatcher:
    """What matching needs, prepared once (a resource): the database, its spec, the
    database's leg length measured as a user's is (both feet, over the calibration time),
    and the foot each hit section kicks with."""

    def __init__(self, db, spec):
        self.db, self.spec = db, spec
        joints = [db.joint_names.index(j) for j in spec.user_joints]
        frames = int(round(spec.matching.calibration_seconds * float(db.clip_fps[0])))
        self.leg_length = db.leg_length((joints[3], joints[4]), frames)
        self.hit_sides = hit_sides(db, spec.mirror_prefixes)
