"""The user's kick, cut online out of a stream made from the real clips, picks the hit clip."""

import numpy as np
import pytest

from components.user import USER_WINDOW_FRAMES
from engine.motion import motion_db
from engine.motion.kick_matching import match_kick
from engine.motion.online_hits import (
    APPENDED,
    NO_NEW_FRAME,
    REJECTED,
    DetectorState,
    OnlineHitDetector,
    analysis_gate,
    take_sample,
    take_stream_samples,
)
from game.config import load_motions


@pytest.fixture(scope="module")
def setup():
    spec = load_motions()
    return spec, motion_db.build(spec)


def stream_of(db, clip_name, rate=30.0, scale=1.0, turn=0.0, shift=(0.0, 0.0, 0.0)):
    """(times, joints) of a clip as a sensor would send it: `rate` Hz, a body `scale` times
    the subject's, turned `turn` degrees about the vertical and moved by `shift`."""
    clip = db.clip_names.index(clip_name)
    frames = db.clip_frames(clip)
    cols = [db.joint_names.index(j) for j in load_motions().user_joints]
    pos = db.positions[frames][:, cols] * scale
    a = np.deg2rad(turn)
    rot = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    pos = pos @ rot.T + np.array(shift)
    step = 120.0 / rate
    keep = np.arange(0, pos.shape[0], step).astype(int)
    return keep / 120.0, pos[keep]


CALIBRATION_SECONDS = 0.8  # the CMU kicks with a stance stand still for longer than this


def detect(spec, db, times, joints, forward_yaw=0.0):
    feet = (db.joint_names.index("LeftToeBase_End"), db.joint_names.index("RightToeBase_End"))
    det = OnlineHitDetector(spec.hit, 120.0, spec.motion_samples, db.leg_length(feet, int(CALIBRATION_SECONDS * 120)),
                            CALIBRATION_SECONDS, spec.facing_seconds, DetectorState(USER_WINDOW_FRAMES, forward_yaw))
    kicks = []
    for t, j in zip(times, joints):
        kicks += det.push(t, j)
    return det, kicks


def match(spec, db, kick):
    return match_kick(db, kick.features, spec.matching, spec.mirror_prefixes)


# The kicks that start with a stance (10_03 starts running, so there is nothing to calibrate on).
STANCE_KICKS = ("10_01", "10_02", "10_05", "10_06")


@pytest.mark.parametrize("clip", STANCE_KICKS)
@pytest.mark.parametrize("mirrored", [False, True])
def test_a_kick_played_as_the_user_matches_a_clip_of_its_foot(setup, clip, mirrored):
    spec, db = setup
    name = clip + ("_mirror" if mirrored else "")
    foot = "left" if mirrored else "right"
    _, kicks = detect(spec, db, *stream_of(db, name, scale=1.15, shift=(2.0, 0.0, -1.0)))
    assert [k.foot for k in kicks] == [foot]
    m = match(spec, db, kicks[0])
    assert bool(db.clips.mirrored[m.clip]) == mirrored
    assert db.joint_names[db.hits.bone[m.hit]].startswith("Left" if mirrored else "Right")
    assert db.clip_names[m.clip] == name   # 10_06 too, now its follow-through's bump is in S_H whatever the size


@pytest.mark.parametrize("scale", [0.8, 1.3])
def test_matching_works_for_any_body_size(setup, scale):
    spec, db = setup
    for clip in STANCE_KICKS:
        _, base = detect(spec, db, *stream_of(db, clip))
        _, sized = detect(spec, db, *stream_of(db, clip, scale=scale))
        assert match(spec, db, sized[0]).hit == match(spec, db, base[0]).hit
        assert sized[0].features.v_max == pytest.approx(base[0].features.v_max, rel=1e-9)
        assert np.allclose(sized[0].features.motion, base[0].features.motion, atol=1e-9)


def test_a_small_user_s_slow_step_is_no_kick_though_it_would_be_one_at_the_database_s_size(setup):
    """10_05 by a user 0.6 times the subject's size, at half speed: its foot peaks at about
    4 m/s as measured (under min_peak_speed), 6.7 m/s scaled to the database's body."""
    spec, db = setup
    times, joints = stream_of(db, "10_05", rate=60.0, scale=0.6)
    _, slow = detect(spec, db, times * 2.0, joints)
    _, full = detect(spec, db, times, joints)            # the same small user kicking at full speed
    assert slow == []
    (kick,) = full
    assert kick.foot == "right" and spec.hit.min_peak_speed < kick.v_max < kick.features.v_max
    assert kick.v_max == pytest.approx(0.6 * kick.features.v_max, rel=0.02)   # as moved, and at the database's size


def test_the_section_is_cut_online_around_the_fastest_frame_and_reported_promptly(setup):
    spec, db = setup
    _, kicks = detect(spec, db, *stream_of(db, "10_02", rate=120.0))
    (kick,) = kicks
    fastest = 351 - 1  # the data README's fastest frame of 10_02, on a grid that starts at frame 1
    assert kick.first_frame <= fastest <= kick.last_frame
    assert kick.final_frame == kick.last_frame + 1  # the tick after the section ends
    # Offline and online cut the same section: the database's own S_H of 10_02.
    clip = db.clip_names.index("10_02")
    hit = int(np.flatnonzero(db.hits.clip == clip)[0])
    start = int(db.clip_start[clip])
    assert (kick.first_frame, kick.last_frame) == (db.hits.first[hit] - start, db.hits.last[hit] - start)


def test_the_same_kick_turned_by_90_degrees_matches_the_90_degree_variant(setup):
    spec, db = setup
    _, straight = detect(spec, db, *stream_of(db, "10_02"))
    _, turned = detect(spec, db, *stream_of(db, "10_02", turn=90.0))
    a, b = match(spec, db, straight[0]), match(spec, db, turned[0])
    assert a.clip == b.clip and a.hit == b.hit
    assert (db.variants.direction[b.variant] - db.variants.direction[a.variant]) % 360 == 90


def test_garbage_samples_are_dropped_and_counted(setup):
    spec, db = setup
    times, joints = stream_of(db, "10_02")
    noisy_t, noisy_j = [], []
    for i, (t, j) in enumerate(zip(times, joints)):
        noisy_t.append(t)
        noisy_j.append(j)
        if i % 25 == 7:
            noisy_t += [t + 0.001, t - 0.5]  # a NaN frame, then one from the past
            noisy_j += [np.full_like(j, np.nan), j]
    det, kicks = detect(spec, db, np.array(noisy_t), np.array(noisy_j))
    assert det.s.rejected == 2 * len([i for i in range(len(times)) if i % 25 == 7])
    assert [k.foot for k in kicks] == ["right"]
    assert db.clip_names[match(spec, db, kicks[0]).clip] == "10_02"


def test_no_person_in_the_stance_is_not_calibrated_on_and_the_real_stream_still_is(setup):
    """Samples of 1e300 m are refused; a 'stance' with every joint at one point (no legs) is
    dropped and calibration waits for a real stance: the kick that follows is still found."""
    spec, db = setup
    times, joints = stream_of(db, "10_02")
    far = np.full((12, 5, 3), 1e300)
    collapsed = np.zeros((int(CALIBRATION_SECONDS * 30) + 5, 5, 3))
    lead = len(far) + len(collapsed)
    t = np.concatenate([np.arange(lead) / 30.0, times + lead / 30.0])
    det, kicks = detect(spec, db, t, np.concatenate([far, collapsed, joints]))
    assert det.s.rejected >= len(far) + len(collapsed) and det.s.scale > 0
    assert [k.foot for k in kicks] == ["right"]


ALL_STANCE_KICKS = [c + m for c in STANCE_KICKS for m in ("", "_mirror")]


@pytest.mark.parametrize("clip", ALL_STANCE_KICKS)
def test_a_jittery_30_hz_sensor_gives_the_120_hz_kick_its_foot_clip_and_direction(setup, clip):
    """1 cm of jitter on every joint at 30 Hz (five draws): one kick each time, of the same
    foot, matched to the same clip and played as the same directional variant as the clean
    120 Hz stream. Before a section ended where the foot was back down (not on the flat top
    of a swing, a follow-through's bump or a jitter wiggle), and before a kick's facing was
    held over facing_seconds in the clips as in the stream, 26 of these 40 agreed."""
    spec, db = setup
    (clean,) = detect(spec, db, *stream_of(db, clip, rate=120.0))[1]
    m = match(spec, db, clean)
    assert db.clip_names[m.clip] == clip
    want = (clean.foot, m.clip, db.variants.direction[m.variant])
    for seed in range(5):
        times, joints = stream_of(db, clip, rate=30.0)
        joints = joints + np.random.default_rng(seed).normal(0.0, 0.01, joints.shape)
        (kick,) = detect(spec, db, times, joints)[1]
        m = match(spec, db, kick)
        assert (kick.foot, m.clip, db.variants.direction[m.variant]) == want, seed


@pytest.mark.parametrize("rate", [120.0, 30.0])
def test_a_kick_is_matched_within_4_ticks_of_its_foot_coming_down(setup, rate):
    """The stream's own end of each shipped kick is the database's S_H end of its clip (the
    foot back down, cut offline from the whole clip); the sample whose arrival makes the
    online section final comes at most 4 ticks (120 Hz frames) after it, and never before."""
    spec, db = setup
    for clip in ALL_STANCE_KICKS:
        ci = db.clip_names.index(clip)
        own_end = int(db.hits.last[np.flatnonzero(db.hits.clip == ci)[0]] - db.clip_start[ci])
        det = detect(spec, db, [], [])[0]
        ready = []
        for t, j in zip(*stream_of(db, clip, rate=rate)):
            ready += [round(t * 120.0) - own_end for _ in det.push(t, j)]
        assert len(ready) == 1 and 0 <= ready[0] <= 4, (clip, ready)


def test_the_analysis_runs_only_while_a_new_kick_may_be_there_and_cuts_the_same_kicks(setup, monkeypatch):
    """The detector skips its analysis when no foot has been high enough since its last
    reported kick (may_have_new_hit, in take_samples): on every stance kick, jittery at
    30 Hz, the kicks it reports are those of the analysis run after every sample, and the
    analysis runs on fewer than half of the samples."""
    spec, db = setup
    runs = {"analysed": 0}
    detect_every_sample, gated_push = OnlineHitDetector._detect, OnlineHitDetector.push

    def counted(self):
        runs["analysed"] += 1
        return detect_every_sample(self)

    def push_then_analyse(self, t, j):   # once calibrated, the analysis after every sample, due or not
        return gated_push(self, t, j) + (detect_every_sample(self) if self.s.scale else [])

    for clip in ALL_STANCE_KICKS:
        times, joints = stream_of(db, clip, rate=30.0)
        joints = joints + np.random.default_rng(3).normal(0.0, 0.01, joints.shape)
        with monkeypatch.context() as m:
            m.setattr(OnlineHitDetector, "push", push_then_analyse)
            _, always = detect(spec, db, times, joints)
        runs["analysed"] = 0
        with monkeypatch.context() as m:
            m.setattr(OnlineHitDetector, "_detect", counted)
            _, gated = detect(spec, db, times, joints)
        assert [(k.foot, k.first_frame, k.last_frame, k.final_frame, k.v_max) for k in gated] == \
            [(k.foot, k.first_frame, k.last_frame, k.final_frame, k.v_max) for k in always], clip
        assert all(np.array_equal(a.features.motion, b.features.motion) for a, b in zip(gated, always))
        assert len(always) == 1
        assert runs["analysed"] < 0.5 * len(times), (clip, runs["analysed"], len(times))


def test_a_stream_row_taken_in_batches_by_the_kernel_is_the_detector_fed_sample_by_sample(setup):
    """The game's way (systems/user_ingest): a tick's samples into the stream's row of
    columns by take_stream_samples, the detector only from a sample that asks for the
    analysis; the same kicks and the same state as push on every sample, with two bad
    samples (a time that goes back, a NaN time) in the stream."""
    spec, db = setup
    times, joints = stream_of(db, "10_02", rate=30.0)
    times, joints = np.insert(times, [40, 90], [times[39] - 0.5, np.nan]), np.insert(joints, [40, 90], joints[0], axis=0)
    one, by_push = detect(spec, db, times, joints)
    det, _ = detect(spec, db, times[:0], joints[:0])
    s = det.s
    names = ("frames", "last_joints", "has_last", "count", "base", "start_time", "last_time", "rejected", "scale",
             "reported_left", "reported_right")
    columns = [np.array([getattr(s, n)]) for n in names]
    by_batch, half, threshold = [], *analysis_gate(spec.hit)
    for lo in range(0, times.shape[0], 3):   # three samples a tick
        t, j = times[lo:lo + 3], joints[lo:lo + 3]
        taken, due = take_stream_samples(t, j, 0, *columns, 120.0, half, threshold)
        if due:
            for n, c in zip(names, columns):
                setattr(s, n, c[0] if c.ndim > 1 else c[0].item())
            by_batch += det.analyse() + [k for tk, jk in zip(t[taken:], j[taken:]) for k in det.push(tk, jk)]
            for n, c in zip(names, columns):
                c[0] = getattr(s, n)
    assert [(k.foot, k.first_frame, k.last_frame, k.final_frame, k.v_max) for k in by_batch] == \
        [(k.foot, k.first_frame, k.last_frame, k.final_frame, k.v_max) for k in by_push] and len(by_push) == 1
    assert [c[0].item() if c.ndim == 1 else None for c in columns][2:] == \
        [getattr(one.s, n) for n in names[2:]] and one.s.rejected == 2
    assert np.array_equal(columns[0][0], one.s.frames)


def test_samples_are_resampled_onto_the_frame_grid_and_a_full_window_keeps_its_newer_half():
    """A known answer: 10 frames/s, a window of 4 frames; samples of every joint at 0, 1
    and 2 at 0 s, 0.25 s and 0.5 s."""
    frames, last = np.zeros((4, 5, 3)), np.zeros((5, 3))
    state = (False, 0, 0, 0.0, 0.0)   # has_last, count, base, start_time, last_time

    def sample(t, value):
        nonlocal state
        has_last, count, base, start, last_time = state
        taken, count, base, start, last_time = take_sample(t, np.full((5, 3), value), frames, last, has_last, count,
                                                           base, start, last_time, 10.0)
        if taken != REJECTED:
            state = (True, count, base, start, last_time)
        return taken

    assert sample(0.0, 0.0) == APPENDED and state[1:3] == (1, 0)
    assert sample(0.05, 0.5) == NO_NEW_FRAME                          # no grid time in (0, 0.05]
    assert sample(0.25, 1.0) == APPENDED and state[1:3] == (3, 0)      # 0.1 s and 0.2 s, from the 0.05 s sample
    assert np.allclose(frames[1:3, :, :], np.array([0.625, 0.875])[:, None, None])
    assert sample(0.2, 9.0) == REJECTED and sample(0.3, np.nan) == REJECTED and sample(0.3, 2e3) == REJECTED
    assert sample(0.5, 2.0) == APPENDED                                # 0.3, 0.4, 0.5 s: the window slides once
    assert state[1:] == (4, 2, 0.0, 0.5)                               # rows are grid frames 2..5
    assert np.allclose(frames[:, 0, 0], [0.875, 1.2, 1.6, 2.0]) and np.array_equal(last, np.full((5, 3), 2.0))

