"""Every data file is read and validated here, and nowhere else.

A bad file raises one DataError naming the file, the key and what was expected. Each
loader checks every key it knows and refuses keys it does not, so a typo in a data file
is an error rather than a silently ignored setting.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from engine.ballistics import BallPhysics
from engine.foot_ik import FootLockParams
from engine.hit_analysis import HitParams
from engine.motion_db import ClipSpec, MatchWeights, MotionSpec, Playback, TransitionParams
from engine.sensors.imu_kicks import ImuKickParams
from engine.sensors.sources import SourceSettings
from game.errors import DataError

DATA_DIR = Path(__file__).resolve().parent.parent / "data"


class Table:
    """A TOML table being validated: typed getters that name file and key on failure."""

    def __init__(self, values: dict, path: Path, prefix: str = ""):
        self.values = values
        self.path = path
        self.prefix = prefix
        self._seen: set[str] = set()

    def _where(self, key: str) -> str:
        return f"{self.path}: {self.prefix}{key}"

    def _get(self, key: str):
        self._seen.add(key)
        if key not in self.values:
            raise DataError(f"{self._where(key)}: missing")
        return self.values[key]

    def number(self, key: str, low: float = -math.inf, high: float = math.inf, *, integer=False,
               low_open=False) -> float:
        value = self._get(key)
        kind = "an integer" if integer else "a number"
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
            raise DataError(f"{self._where(key)}: expected {kind}, got {value!r}")
        if not math.isfinite(value) or value < low or value > high or (low_open and value == low):
            lo = "(" if low_open else "["
            raise DataError(f"{self._where(key)}: expected {kind} in {lo}{low}, {high}], got {value!r}")
        return int(value) if integer else float(value)

    def table(self, key: str) -> "Table":
        value = self._get(key)
        if not isinstance(value, dict):
            raise DataError(f"{self._where(key)}: expected a table, got {value!r}")
        return Table(value, self.path, f"{self.prefix}{key}.")

    def tables(self, key: str, required: bool = True) -> list["Table"]:
        """An array of tables ([[key]]); absent means empty unless required."""
        self._seen.add(key)
        value = self.values.get(key, None)
        if value is None and not required:
            return []
        if not isinstance(value, list) or not value or not all(isinstance(v, dict) for v in value):
            raise DataError(f"{self._where(key)}: expected one or more [[{key}]] tables")
        return [Table(v, self.path, f"{self.prefix}{key}[{i}].") for i, v in enumerate(value)]

    def string(self, key: str, allow_empty: bool = False) -> str:
        value = self._get(key)
        if not isinstance(value, str) or (not value and not allow_empty):
            raise DataError(f"{self._where(key)}: expected a{'' if allow_empty else ' non-empty'} string, got {value!r}")
        return value

    def strings(self, key: str) -> list[str]:
        value = self._get(key)
        if not isinstance(value, list) or not value or not all(isinstance(v, str) and v for v in value):
            raise DataError(f"{self._where(key)}: expected a list of names, got {value!r}")
        return value

    def numbers(self, key: str, length: int | None = None, *, integer=False) -> list:
        value = self._get(key)
        ok = isinstance(value, list) and value and all(
            isinstance(v, int if integer else (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in value)
        if not ok or (length is not None and len(value) != length):
            size = f"{length} " if length else ""
            raise DataError(f"{self._where(key)}: expected a list of {size}{'integers' if integer else 'numbers'}, got {value!r}")
        return value

    def file(self, key: str) -> Path:
        """A path relative to this data file, which must exist."""
        path = (self.path.parent / self.string(key)).resolve()
        if not path.is_file():
            raise DataError(f"{self._where(key)}: no such file {path}")
        return path

    def error(self, key: str, message: str) -> DataError:
        return DataError(f"{self._where(key)}: {message}")

    def done(self) -> None:
        unknown = sorted(set(self.values) - self._seen)
        if unknown:
            raise DataError(f"{self._where(unknown[0])}: unknown key (known: {', '.join(sorted(self._seen))})")


def read_toml(path: str | Path) -> Table:
    path = Path(path)
    try:
        with open(path, "rb") as f:
            return Table(tomllib.load(f), path)
    except FileNotFoundError:
        raise DataError(f"{path}: no such file") from None
    except OSError as exc:
        raise DataError(f"{path}: cannot read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise DataError(f"{path}: not valid TOML ({exc})") from None


@dataclass(frozen=True)
class ClockConfig:
    tick_hz: float
    max_frame_seconds: float
    max_steps_per_frame: int


@dataclass(frozen=True)
class EngineConfig:
    clock: ClockConfig


def load_engine(path: str | Path = DATA_DIR / "engine.toml") -> EngineConfig:
    root = read_toml(path)
    t = root.table("clock")
    clock = ClockConfig(
        tick_hz=t.number("tick_hz", 1, 10_000),
        max_frame_seconds=t.number("max_frame_seconds", 0, 10, low_open=True),
        max_steps_per_frame=t.number("max_steps_per_frame", 1, 1000, integer=True),
    )
    t.done()
    root.done()
    return EngineConfig(clock)


MOTIONS_FILE = DATA_DIR / "motions" / "footvolley.toml"


def load_motions(path: str | Path = MOTIONS_FILE) -> MotionSpec:
    """The motion database spec of a sport: clips, skeleton names, analysis parameters."""
    root = read_toml(path)
    units = root.table("units")
    metres = units.number("metres_per_unit", 0, 100, low_open=True)
    units.done()
    sk = root.table("skeleton")
    skeleton = {k: sk.string(k) for k in ("root", "left_hip", "right_hip")}
    pairs = sk._get("mirror_prefixes")
    if not (isinstance(pairs, list) and all(isinstance(p, list) and len(p) == 2 and all(isinstance(x, str) and x for x in p)
                                            for p in pairs)):
        raise sk.error("mirror_prefixes", f"expected a list of [left, right] name prefixes, got {pairs!r}")
    bones = tuple(sk.strings("feature_bones"))
    default_bone = sk.string("default_hit_bone")
    user_joints = tuple(sk.strings("user_joints"))
    if len(user_joints) != 5:
        raise sk.error("user_joints", f"expected 5 names (root, left hip, right hip, left foot, right foot), got {len(user_joints)}")
    sk.done()

    clips = []
    for t in root.tables("clips"):
        first, last = t.numbers("frames", 2, integer=True)
        if not 0 <= first <= last:
            raise t.error("frames", f"expected [first, last] with 0 <= first <= last, got {[first, last]}")
        clips.append(ClipSpec(t.string("name"), str(t.file("file")), first, last, t.string("hit_bone", True) or None))
        t.done()
    by_name = {c.name: c for c in clips}
    for t in root.tables("derived", required=False):
        source = t.string("from")
        if source not in by_name:
            raise t.error("from", f"no clip named {source!r}; clips are {', '.join(by_name)}")
        base = by_name[source]
        first, last = t.numbers("frames", 2, integer=True)
        if not base.first <= first <= last <= base.last:
            raise t.error("frames", f"expected a range inside {source}'s [{base.first}, {base.last}], got {[first, last]}")
        clips.append(ClipSpec(t.string("name"), base.path, first, last, base.hit_bone,
                              t.number("speed", 0.05, 1.0, low_open=True), source))
        t.done()
    names = [c.name for c in clips]
    if len(set(names)) != len(names):
        raise DataError(f"{root.path}: clip name {next(n for n in names if names.count(n) > 1)!r} is used twice")

    a = root.table("analysis")
    hit = HitParams(
        height_smoothing_frames=_odd(a, "height_smoothing_frames"),
        speed_smoothing_frames=_odd(a, "speed_smoothing_frames"),
        height_threshold=a.number("height_threshold", -10, 10),
        min_peak_speed=a.number("min_peak_speed", 0, 100),
        merge_peaks_frames=a.number("merge_peaks_frames", 0, 10_000, integer=True),
        max_hit_gap_frames=a.number("max_hit_gap_frames", 1, 10_000, integer=True),
        descent_epsilon=a.number("descent_epsilon", 0, 1),
    )
    samples = a.number("motion_samples", 2, 1000, integer=True)
    min_link = a.number("min_link_frames", 1, 100_000, integer=True)
    a.done()

    classes = []
    for t in root.tables("classes"):
        classes.append((t.string("name"), t.number("max_speed", 0, 1e6, low_open=True)))
        t.done()
    if [c[1] for c in classes] != sorted(c[1] for c in classes):
        raise DataError(f"{root.path}: classes: max_speed must rise from one class to the next")

    d = root.table("directions")
    directions = tuple(float(x) for x in d.numbers("degrees"))
    d.done()
    tr = root.table("transitions")
    window = tr.number("window_frames", 1, 10_000, integer=True)
    transition = TransitionParams(window, tr.number("stride_frames", 1, 10_000, integer=True),
                                  tr.number("position_weight", 0, 1e6), tr.number("velocity_weight", 0, 1e6))
    tr.done()
    mt = root.table("matching")
    matching = MatchWeights(mt.number("speed_weight", 0, 1e6), mt.number("motion_weight", 0, 1e6),
                            mt.number("timing_weight", 0, 1e6), mt.number("calibration_seconds", 0.1, 10))
    mt.done()
    pb = root.table("playback")
    playback = Playback(pb.number("blend_half_life", 0, 10, low_open=True),
                        pb.number("hit_blend_half_life", 0, 10, low_open=True),
                        pb.number("return_speed", 0, 100), pb.number("spot_radius", 0, 100),
                        pb.number("min_link_frames_played", 1, 100_000, integer=True),
                        pb.number("turn_rate", 0, 100_000), pb.number("approach_speed", 0, 100),
                        pb.number("hit_pre_roll_frames", 0, 10_000, integer=True),
                        pb.number("face_hit_seconds", 0, 60))
    pb.done()
    fl = root.table("foot_lock")
    legs = []
    for side in ("left", "right"):
        chain = fl.strings(f"{side}_leg")
        if len(chain) != 4:
            raise fl.error(f"{side}_leg", f"expected 4 joint names (hip, knee, ankle, toe), got {chain}")
        legs.append(tuple(chain))
    foot_lock = FootLockParams(tuple(legs), fl.number("contact_height", 0, 1), fl.number("contact_speed", 0, 100),
                               fl.number("blend_seconds", 0, 10, low_open=True),
                               fl.number("max_reach", 0, 1, low_open=True), fl.number("max_slip", 0, 10))
    fl.done()
    if min_link < window:
        raise DataError(f"{root.path}: analysis.min_link_frames ({min_link}) must be at least "
                        f"transitions.window_frames ({window})")
    root.done()
    return MotionSpec(str(Path(path)), metres, skeleton["root"], skeleton["left_hip"], skeleton["right_hip"],
                      tuple(tuple(p) for p in pairs), bones, default_bone, user_joints, tuple(clips), hit, samples, min_link,
                      tuple(classes), directions, transition, matching, playback, foot_lock)


def _odd(t: Table, key: str) -> int:
    value = t.number(key, 1, 999, integer=True)
    if value % 2 == 0:
        raise t.error(key, f"expected an odd number of frames, got {value}")
    return value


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
                        _colour(c, "surface"), _colour(c, "lines"))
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


def _colour(t: Table, key: str) -> tuple[int, int, int]:
    values = t.numbers(key, 3, integer=True)
    if not all(0 <= v <= 255 for v in values):
        raise t.error(key, f"expected three integers from 0 to 255, got {values}")
    return tuple(values)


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


SENSORS_FILE = DATA_DIR / "sensors.toml"


@dataclass(frozen=True)
class SensorConfig:
    source: SourceSettings
    estimator: ImuKickParams
    skf1_baud: int
    imu_baud: int
    skf1_udp_port: int
    foot_clearance: float
    hip_width: float
    hold_seconds: float
    rest_rate_hz: float
    strapped_foot: str


def load_sensors(path: str | Path = SENSORS_FILE) -> SensorConfig:
    root = read_toml(path)
    conn, serial, udp = root.table("connection"), root.table("serial"), root.table("udp")
    sk, imu, jc, est, body = (root.table(k) for k in ("skeleton", "imu", "joycon", "estimator", "virtual_body"))
    axis = imu.numbers("forward_axis", 3)
    if sum(a * a for a in axis) < 1e-6:
        raise imu.error("forward_axis", "expected a non-zero axis")
    acc_range = jc.number("acc_range_g", integer=True)
    gyro_range = jc.number("gyro_range_dps", integer=True)
    if acc_range not in (2, 4, 8, 16):
        raise jc.error("acc_range_g", f"expected one of 2, 4, 8, 16, got {acc_range}")
    if gyro_range not in (250, 500, 1000, 2000):
        raise jc.error("gyro_range_dps", f"expected one of 250, 500, 1000, 2000, got {gyro_range}")
    source = SourceSettings(
        reconnect_seconds=conn.number("reconnect_seconds", 0, 60, low_open=True),
        stall_seconds=conn.number("stall_seconds", 0, 60, low_open=True),
        max_frame_bytes=conn.number("max_frame_bytes", 64, 1 << 20, integer=True),
        min_confidence=sk.number("min_confidence", 0, 255, integer=True),
        imu_rate_hz=imu.number("imf1_rate_hz", 1, 10_000),
        mpu_lsb_per_g=imu.number("mpu_lsb_per_g", 0, 1e6, low_open=True),
        mpu_lsb_per_dps=imu.number("mpu_lsb_per_dps", 0, 1e6, low_open=True),
        mpu_rate_hz=imu.number("mpu_rate_hz", 1, 10_000),
        joycon_acc_range_g=acc_range, joycon_gyro_range_dps=gyro_range,
        setup_timeout_ms=jc.number("setup_timeout_ms", 1, 10_000, integer=True),
        setup_attempts=jc.number("setup_attempts", 1, 100, integer=True),
    )
    estimator = ImuKickParams(
        rest_gyro_dps=est.number("rest_gyro_dps", 0, 1000, low_open=True),
        rest_accel_g=est.number("rest_accel_g", 0, 2, low_open=True),
        bias_rest_seconds=est.number("bias_rest_seconds", 0, 10, low_open=True),
        turn_gyro_dps=est.number("turn_gyro_dps", 0, 1000),
        onset_dps=est.number("onset_dps", 0, 5000, low_open=True),
        lowpass_hz=est.number("lowpass_hz", 0, 1000, low_open=True),
        end_rest_seconds=est.number("end_rest_seconds", 0, 5, low_open=True),
        min_swing_seconds=est.number("min_swing_seconds", 0, 10),
        max_swing_seconds=est.number("max_swing_seconds", 0, 10, low_open=True),
        forward_axis=tuple(float(a) for a in axis),
    )
    if estimator.min_swing_seconds >= estimator.max_swing_seconds:
        raise est.error("min_swing_seconds", "expected less than max_swing_seconds")
    config = SensorConfig(
        source=source, estimator=estimator,
        skf1_baud=serial.number("skf1_baud", 1, 1e8, integer=True),
        imu_baud=serial.number("imu_baud", 1, 1e8, integer=True),
        skf1_udp_port=udp.number("skf1_port", 0, 65535, integer=True),
        foot_clearance=sk.number("foot_clearance", 0, 1),
        hip_width=body.number("hip_width", 0, 2, low_open=True),
        hold_seconds=body.number("hold_seconds", 0, 5),
        rest_rate_hz=body.number("rest_rate_hz", 1, 1000),
        strapped_foot=imu.string("strapped_foot"),
    )
    if config.strapped_foot not in ("left", "right"):
        raise imu.error("strapped_foot", f"expected \"left\" or \"right\", got {config.strapped_foot!r}")
    for t in (conn, serial, udp, sk, imu, jc, est, body, root):
        t.done()
    return config


TEAMS_FILE = DATA_DIR / "teams" / "default.toml"


@dataclass(frozen=True)
class TeamSpec:
    name: str
    colour: tuple[int, int, int]
    players: tuple[str, ...]


@dataclass(frozen=True)
class TeamsConfig:
    path: Path
    teams: tuple[TeamSpec, ...]
    user: str                       # the name of the player the user drives

    def names_for(self, sport: "SportConfig") -> list[str]:
        """Each of the sport's players' name: the k-th player of team t is teams[t].players[k]."""
        seen: dict[int, int] = {}
        out = []
        for p in sport.players:
            k = seen.get(p.team, 0)
            seen[p.team] = k + 1
            out.append(self.teams[p.team].players[k])
        return out


def load_teams(path: str | Path = TEAMS_FILE, sport: "SportConfig | None" = None) -> TeamsConfig:
    """Team names, colours and player names; with `sport`, also checked against its players."""
    root = read_toml(path)
    teams = []
    for t in root.tables("teams"):
        teams.append(TeamSpec(t.string("name"), _colour(t, "colour"), tuple(t.strings("players"))))
        t.done()
    names = [n for team in teams for n in team.players]
    if len(set(names)) != len(names):
        raise DataError(f"{root.path}: teams: player names must be unique")
    user = root.string("user")
    if user not in names:
        raise root.error("user", f"expected one of the players ({', '.join(names)}), got {user!r}")
    root.done()
    config = TeamsConfig(Path(path), tuple(teams), user)
    if sport is not None:
        for team in sorted({p.team for p in sport.players}):
            need = sum(1 for p in sport.players if p.team == team)
            if team >= len(teams):
                raise DataError(f"{root.path}: teams: {sport.name} has a team {team}; this file has {len(teams)} teams")
            if len(teams[team].players) < need:
                raise DataError(f"{root.path}: teams[{team}].players: {sport.name} needs {need}, "
                                f"got {len(teams[team].players)}")
    return config


def check_file(path: str | Path) -> str:
    """Validate one data file by what it is (its folder or name); returns what it was."""
    p = Path(path)
    if p.suffix == ".bvh":
        from engine.bvh import read_bvh

        read_bvh(p)
        return "BVH clip"
    if p.parent.name == "sports":
        sport = load_sport(p)
        load_motions(sport.motions)
        return f"sport {sport.name}"
    if p.parent.name == "teams":
        load_teams(p)
        return "teams"
    if p.parent.name == "motions":
        load_motions(p)
        return "motion data"
    if p.name == "sensors.toml":
        load_sensors(p)
        return "sensors"
    if p.name == "engine.toml":
        load_engine(p)
        return "engine"
    raise DataError(f"{p}: not a data file this game knows (sports/, teams/, motions/, engine.toml, "
                    f"sensors.toml or a .bvh)")
