import numpy as np

from engine.ecs import FixedStepClock


def test_irregular_frames_give_the_exact_number_of_steps():
    clock = FixedStepClock(hz=120, max_frame=0.25, max_steps=1000)
    rng = np.random.default_rng(5)
    frames = rng.uniform(0.001, 0.05, 2000)  # a fake clock: jittery frame times
    steps = sum(clock.advance(f) for f in frames)
    total_ns = sum(round(f * 1e9) for f in frames)
    assert steps == total_ns // clock.step_ns
    assert 0 <= clock.fraction < 1
    assert abs(clock.fraction - (total_ns % clock.step_ns) / clock.step_ns) < 1e-12


def test_long_frame_is_clamped_and_steps_are_capped():
    clock = FixedStepClock(hz=100, max_frame=0.25, max_steps=8)
    assert clock.advance(10.0) == 8  # clamped to 0.25 s = 25 steps, capped to 8
    assert clock.dropped_ns == round(9.75e9) + 17 * clock.step_ns
    assert clock.fraction == 0.0
    assert clock.advance(0.015) == 1
    assert abs(clock.fraction - 0.5) < 1e-9


def test_sixty_hz_frames_at_120_hz_alternate_nothing():
    clock = FixedStepClock(hz=120)
    assert [clock.advance(1 / 60) for _ in range(6)] == [2, 2, 2, 2, 2, 2]
