"""The ball systems in a world: a PendingPass is spawned and consumed through the command
buffer, and the stepped ball meets the plan."""

import numpy as np
import pytest

from components.ball import Ball, BallArrived, BallBounced, PassLaunched
from components.body import Position, Velocity
from components.passes import PendingPass
from engine.ball.ballistics import BallPhysics
from engine.ball.trajectory import Rule, Trajectory, solve
from engine.ecs import NULL, Schedule, StaleEntityError, World
from systems.ball_flight import ball_flight
from systems.launch_passes import launch_passes
from systems.pass_arrival import pass_arrival

PHYS = BallPhysics(gravity=9.8, drag=0.2, restitution=0.7, tangential_keep=0.75, radius=0.11, net_x=0.0,
                   net_height=2.2, net_restitution=0.2)


def ball_world():
    world = World(seed=1)
    world.insert_resource(PHYS)
    ball = world.spawn({Ball: {"in_flight": False}, Position: {"value": (0, 0.11, 0)}, Velocity: {"value": (0, 0, 0)}})
    bound = (Schedule(("plan", "ball", "rules"))
             .add("plan", launch_passes).add("ball", ball_flight).add("rules", pass_arrival).bind(world))
    return world, ball, bound


def queue_pass(world, ball, trajectory: Trajectory, launch_tick: int, ticks: int):
    return world.commands.spawn({PendingPass: {
        "passer": NULL, "receiver": NULL, "ball": ball, "launch_tick": launch_tick,
        "arrival_tick": launch_tick + ticks, "p0": trajectory.p0, "v0": trajectory.v0,
        "target": trajectory.target, "bounces": trajectory.bounces, "receiver_joint": -1,
        "receiver_frame": -1}})


@pytest.mark.parametrize("start, target, ticks, bounces", [
    ((-5.0, 1.0, 1.0), (4.0, 0.9, -2.0), 200, 1),
    ((-3.0, 0.6, 0.0), (-6.0, 0.5, 3.0), 90, 0),
    ((2.0, 0.8, 4.0), (6.0, 0.4, -4.0), 300, 2),
])
def test_a_pending_pass_is_launched_flown_and_consumed(start, target, ticks, bounces):
    world, ball, bound = ball_world()
    plan = solve(start, target, ticks * world.dt, bounces, PHYS, 60.0, Rule.BOUNCE_FRACTION, 0.6)
    assert isinstance(plan, Trajectory)
    launch = 7
    pending = queue_pass(world, ball, plan, launch, ticks)
    world.commands.apply()
    bounce_ticks, arrivals = [], []
    while world.tick < launch + ticks:
        bound.run_tick()
        if len(world.events(PassLaunched)):
            assert world.tick - 1 == launch
        bounce_ticks += world.events(BallBounced).current()["tick"].tolist()
        got = world.events(BallArrived).current()
        arrivals += list(zip(got["tick"].tolist(), got["error"].tolist()))
    assert arrivals and arrivals[0][0] == launch + ticks == world.tick  # on the planned tick
    assert arrivals[0][1] < 1e-3                                       # within a millimetre
    assert np.linalg.norm(world.get(ball, Position.value) - np.array(target)) < 1e-3
    assert len(bounce_ticks) == bounces
    assert not world.entities.is_alive(pending)  # consumed through the command buffer


def test_a_pass_whose_ball_is_gone_fails_loudly():
    world, ball, bound = ball_world()
    plan = solve((-5, 1, 0), (4, 1, 0), 2.0, 1, PHYS, 60.0)
    queue_pass(world, ball, plan, 2, 240)
    world.commands.apply()
    world.despawn(ball)
    world.spawn({Ball: {"in_flight": False}, Position: {"value": (0, 0, 0)}, Velocity: {"value": (0, 0, 0)}})
    with pytest.raises(StaleEntityError, match="stale"):
        for _ in range(4):
            bound.run_tick()


@pytest.mark.parametrize("aligned", [True, False])
def test_ball_system_over_many_balls_matches_one_by_one_flight(aligned):
    from engine.ball.ballistics import sample_path

    world = World()
    world.insert_resource(PHYS)
    rng = np.random.default_rng(4)
    n = 500
    p0 = np.column_stack([rng.uniform(-8, 8, n), rng.uniform(0.2, 3, n), rng.uniform(-8, 8, n)])
    v0 = rng.normal(0, 6, (n, 3))
    ids = world.spawn_batch(n, {Ball: {"in_flight": np.ones(n, bool)}, Position: {"value": p0},
                                Velocity: {"value": v0}})
    if not aligned:  # the Velocity store's rows shuffled against the others': the kernel's other loop
        for e in ids[::3].tolist():
            v = world.get(e, Velocity.value).copy()
            world.remove(e, Velocity)
            world.insert(e, Velocity, value=v)
    assert world.query(Ball, Position, Velocity).aligned == aligned
    bound = Schedule(("ball",)).add("ball", ball_flight).bind(world)
    for _ in range(120):
        bound.run_tick()
    for i in range(0, n, 50):
        path, _ = sample_path(p0[i], v0[i], PHYS, world.dt, 120)
        assert np.abs(world.get(int(ids[i]), Position.value) - path[-1]).max() < 1e-12
