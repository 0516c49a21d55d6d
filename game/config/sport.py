"""data/sports/*.toml: a sport's ball, court, contact model, kicks, players and rules."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from engine.ball.ballistics import BallPhysics
from game.config.table import DATA_DIR, read_toml
from game.errors import DataError

SPORT_FILE = DATA_DIR / "sports" / "footvolley.toml"
TRAJECTORY_RULES = ("bounce_fraction", "least_speed", "hit_direction")


@dataclass(frozen=True)
class ContactModel:
    restitution: float
    foot_mass: float
    ball_mass: float

    @property
    def gain(self) -> float:
        """Ball speed per unit of foot speed: (1 + e) M / (M + m)."""
        return (1 + self.restitution) * self.foot_mass / (self.foot_mass + self.ball_mass)


@dataclass(frozen=True)
class TrajectoryConfig:
    bounces: int
    rule: str
    bounce_fraction: float
    min_flight_seconds: float
    max_flight_seconds: float


@dataclass(frozen=True)
class PlayerSpec:
    team: int
    spot: tuple[float, float]   # x, z
    home_yaw: float             # degrees from +Z towards +X


@dataclass(frozen=True)
class RallyConfig:
    order: tuple[int, ...]      # player indices: each passes to the next, cyclically
    user_player: int            # whose kicks the user's sensor picks; -1 for nobody
    serve_delay_seconds: float
    restart_delay_seconds: float
    near_distance: float        # tactics: a nearer teammate gets a toss, a farther one a pass


@dataclass(frozen=True)
class CourtConfig:
    length: float                   # m along x, centred on the net
    width: float                    # m along z, centred on z = 0
    surface: tuple[int, int, int]   # RGB, as drawn
    lines: tuple[int, int, int]


@dataclass(frozen=True)
class RulesConfig:
    touches_per_side: int           # kicks a side makes before the ball crosses (0: no limit)
    bounces_allowed: int            # ground bounces a pass may take
    winner_chance: float            # the chance an attack is not returned: the point is the attacker's


@dataclass(frozen=True)
class SportConfig:
    path: Path
    name: str
    motions: Path
    physics: BallPhysics
    ball_mass: float
    contact: ContactModel
    kick_limits: dict[str, float]   # class name -> fastest launch, m/s
    trajectory: TrajectoryConfig
    players: tuple[PlayerSpec, ...]
    rally: RallyConfig
    court: CourtConfig
    rules: RulesConfig


def load_sport(path: str | Path = SPORT_FILE) -> SportConfig:
    root = read_toml(path)
    name = root.string("name")
    motions = root.file("motions")
    b = root.table("ball")
    radius = b.number("radius", 0, 10, low_open=True)
    mass = b.number("mass", 0, 1000, low_open=True)
    gravity = b.number("gravity", 0, 1000, low_open=True)
    drag = b.number("drag", 0, 100)
    restitution = b.number("restitution", 0, 1)
    friction = b.number("friction", 0, 1)
    b.done()
    c = root.table("court")
    net_x = c.number("net_x", -1000, 1000)
    net_height = c.number("net_height", 0, 100)
    net_restitution = c.number("net_restitution", 0, 1)
    court = CourtConfig(c.number("length", 0, 1000, low_open=True), c.number("width", 0, 1000, low_open=True),
                        c.colour("surface"), c.colour("lines"))
    c.done()
    physics = BallPhysics(gravity, drag, restitution, 1.0 - friction, radius, net_x, net_height, net_restitution)
    t = root.table("contact")
    contact = ContactModel(t.number("restitution", 0, 1), t.number("foot_mass", 0, 1000, low_open=True), mass)
    t.done()
    kicks = root.table("kicks")
    limits = {key: kicks.number(key, 0, 1000, low_open=True) for key in sorted(kicks.values)}
    kicks.done()
    if not limits:
        raise DataError(f"{root.path}: kicks: expected at least one kick class")
    t = root.table("trajectory")
    rule = t.string("rule")
    if rule not in TRAJECTORY_RULES:
        raise t.error("rule", f"expected one of {', '.join(TRAJECTORY_RULES)}, got {rule!r}")
    trajectory = TrajectoryConfig(t.number("bounces", 0, 8, integer=True), rule,
                                  t.number("bounce_fraction", 0, 1),
                                  t.number("min_flight_seconds", 0, 60, low_open=True),
                                  t.number("max_flight_seconds", 0, 60, low_open=True))
    t.done()
    if trajectory.min_flight_seconds >= trajectory.max_flight_seconds:
        raise DataError(f"{root.path}: trajectory.min_flight_seconds must be less than max_flight_seconds")
    players = []
    for t in root.tables("players"):
        x, z = t.numbers("spot", 2)
        if abs(x - net_x) > court.length / 2 or abs(z) > court.width / 2:
            raise t.error("spot", f"expected a point on the {court.length:g} x {court.width:g} m court, got {[x, z]}")
        players.append(PlayerSpec(t.number("team", 0, 16, integer=True), (float(x), float(z)),
                                  t.number("home_yaw", -360, 360)))
        t.done()
    t = root.table("rules")
    rules = RulesConfig(t.number("touches_per_side", 0, 100, integer=True), t.number("bounces_allowed", 0, 8, integer=True),
                        t.number("winner_chance", 0, 1))
    if trajectory.bounces > rules.bounces_allowed:
        raise t.error("bounces_allowed", f"trajectory.bounces ({trajectory.bounces}) is more than the rules allow")
    t.done()
    t = root.table("rally")
    order = tuple(t.numbers("order", integer=True))
    if len(order) < 2 or any(not 0 <= i < len(players) for i in order):
        raise t.error("order", f"expected two or more player numbers from 0 to {len(players) - 1}, got {list(order)}")
    run = _longest_side_run([players[i].team for i in order])
    if rules.touches_per_side and run > rules.touches_per_side:
        raise t.error("order", f"a side kicks {run} times in a row; the rules allow {rules.touches_per_side}")
    user = t.number("user_player", -1, len(players) - 1, integer=True)
    rally = RallyConfig(order, user, t.number("serve_delay_seconds", 0, 60), t.number("restart_delay_seconds", 0, 60),
                        t.number("near_distance", 0, 1000))
    t.done()
    for needed in ("toss", "pass", "attack"):
        if needed not in limits:
            raise DataError(f"{root.path}: kicks.{needed}: missing (the tactics use toss, pass and attack)")
    root.done()
    return SportConfig(Path(path), name, motions, physics, mass, contact, limits, trajectory, tuple(players), rally,
                       court, rules)


def _longest_side_run(teams: list[int]) -> int:
    """The most kicks one team makes in a row, going round the order (0 if it never changes)."""
    if len(set(teams)) == 1:
        return 0
    start = next(i for i in range(len(teams)) if teams[i] != teams[i - 1])
    rotated = teams[start:] + teams[:start]
    best = run = 1
    for a, b in zip(rotated, rotated[1:]):
        run = run + 1 if a == b else 1
        best = max(best, run)
    return best
