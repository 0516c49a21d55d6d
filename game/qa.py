"""`footvolley qa`: judge a scene before using it, from its exported files alone.

It reads what `simulate --export` wrote (scene.json, a BVH per player, ball.csv), runs its
own forward kinematics on the BVH files as written, and measures (engine/motion/quality.py)
per player: stance drift and planted-foot slip, the lowest joint, joint-speed pops against
the source clips; and per pass: the ball inside a body, the contact error and height at
both ends, the flight time, apex and bounces by kick class, and the passes flying outside
their class's window in the sport file. The numbers of the measurement and the aims are
data/qa.toml's.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from components.rally import KickClass
from engine.motion import motion_db
from engine.motion import quality as q
from engine.motion.bvh import read_bvh
from engine.motion.kinematics import motion_positions
from game.config import DATA_DIR, load_motions, load_qa, load_sport
from game.config.qa import QaConfig
from game.config.sport import SPORT_FILE, SportConfig
from game.errors import UsageError
from game.export import SCENE_FILE, SCENE_FORMAT
from game.figures import pyplot, save_figure


@dataclass(frozen=True)
class Scene:
    """An exported scene as read back: joint positions in metres, one frame per tick."""
    folder: Path
    manifest: dict
    names: list[str]                  # joint names, as in the BVH files
    parents: np.ndarray
    players: list[np.ndarray]         # per player (frames, joints, 3)
    ball: np.ndarray                  # (frames, 3)
    in_flight: np.ndarray             # (frames,) bool
    first_tick: int

    def row(self, tick: int) -> int | None:
        k = tick - self.first_tick
        return k if 0 <= k < self.ball.shape[0] else None


def read_scene(folder: str | Path) -> Scene:
    """The scene in `folder`; a UsageError naming the file when it is not one."""
    root = Path(folder)
    path = root / SCENE_FILE
    try:
        manifest = json.loads(path.read_text())
    except FileNotFoundError:
        raise UsageError(f"{folder}: no {SCENE_FILE} (export a scene with `simulate --export DIR`)") from None
    except (OSError, ValueError) as e:
        raise UsageError(f"{path}: not a scene file ({e})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != SCENE_FORMAT:
        raise UsageError(f"{path}: format is not {SCENE_FORMAT}")
    try:
        scale = float(manifest["metres_per_unit"])
        players, names, parents = [], None, None
        for p in manifest["players"]:
            motion = read_bvh(root / p["file"])
            positions, _ = motion_positions(motion, scale)
            players.append(positions)
            names, parents = motion.skeleton.names, motion.skeleton.parents.astype(np.int64)
        with open(root / manifest["ball"], newline="") as f:
            rows = list(csv.DictReader(f))
        ball = np.array([[float(r["x"]), float(r["y"]), float(r["z"])] for r in rows]).reshape(-1, 3)
        in_flight = np.array([r["in_flight"] == "1" for r in rows], np.bool_)
        first_tick = int(manifest["first_tick"])
    except (KeyError, TypeError, ValueError) as e:
        raise UsageError(f"{path}: missing or bad entry ({e})") from None
    if names is None or parents is None or any(p.shape[0] != ball.shape[0] for p in players):
        raise UsageError(f"{root}: the BVH files and ball.csv disagree on the number of frames")
    return Scene(folder=root, manifest=manifest, names=list(names), parents=parents, players=players, ball=ball,
                 in_flight=in_flight, first_tick=first_tick)


def clip_step_limits(sport: SportConfig, names: list[str]) -> np.ndarray:
    """Per joint of the scene: the most it moves in one frame in the motion database's clips."""
    db, _, _ = motion_db.cached(load_motions(sport.motions))
    limits = q.step_limits(db.positions, db.clip_start)
    missing = [n for n in names if n not in db.joint_names]
    if missing:
        raise UsageError(f"the scene's skeleton has joints the clips do not: {', '.join(missing)}")
    return limits[[db.joint_names.index(n) for n in names]]


def _leg(names: list[str], parents: np.ndarray, joint: str) -> np.ndarray:
    """The hit joint and its ancestors below the root: the kicking leg's bones."""
    chain, j = [], names.index(joint)
    while j >= 0 and parents[j] >= 0:
        chain.append(j)
        j = int(parents[j])
    return np.array(chain, np.int64)


def event_role(passes: list[dict], player: int, tick: int) -> str:
    """Who the ball went into on `tick`, for the pass then in flight (the last to leave):
    its "passer", its "receiver", a "bystander"; or "dead ball" when no pass is in flight
    (after a rally's last pass arrives, the ball rolls on)."""
    flying = [p for p in passes if p["launch_tick"] <= tick <= p["arrival_tick"]]
    if not flying:
        return "dead ball"
    p = max(flying, key=lambda p: p["launch_tick"])
    return "passer" if p["passer"] == player else "receiver" if p["receiver"] == player else "bystander"


def _contacts(scene: Scene) -> list[dict]:
    """Every contact of a player with the ball: each pass's launch and its reception."""
    out = []
    for i, p in enumerate(scene.manifest["passes"]):
        out.append({"pass": i, "player": p["passer"], "tick": p["launch_tick"], "joint": p["passer_joint"],
                    "kind": "kick"})
        if p["receiver_joint"] is not None:
            out.append({"pass": i, "player": p["receiver"], "tick": p["arrival_tick"], "joint": p["receiver_joint"],
                        "kind": "reception"})
    return out


def measure(scene: Scene, limits: np.ndarray, cfg: QaConfig, sport: SportConfig) -> dict:
    fps = float(scene.manifest["fps"])
    radius = float(scene.manifest["ball_radius"])
    names, parents = scene.names, scene.parents
    toes = [names.index(n) for n in ("LeftToeBase", "RightToeBase")]
    bones = q.bones_of(parents, scene.players[0])
    contacts = [dict(c, row=scene.row(c["tick"])) for c in _contacts(scene) if scene.row(c["tick"]) is not None]
    near = int(round(cfg.contact_seconds * fps))
    min_stance = max(1, int(round(cfg.stance_seconds * fps)))
    players, events = [], []
    for k, pos in enumerate(scene.players):
        drift, slip = [], []
        for toe in toes:
            runs = q.stances(pos[:, toe], cfg.stance_height, min_stance)
            drift.append(q.stance_drift(pos[:, toe], runs))
            slip.append(q.stance_slip(pos[:, toe], runs))
        low = np.unravel_index(int(np.argmin(pos[:, :, 1])), pos.shape[:2])
        pops = q.pop_frames(pos, limits, cfg.pop_factor)
        excluded = np.zeros(pos.shape[:2], np.bool_)
        for c in contacts:
            if c["player"] == k:
                r = c["row"]
                excluded[max(0, r - near):r + near + 1, _leg(names, parents, c["joint"])] = True
        gap = q.clearance(scene.ball, pos, parents, bones, excluded)
        inside = scene.in_flight & (gap.gap < radius + cfg.clearance_margin)
        for a, b in q.runs(inside, 1):
            m = a + int(np.argmin(gap.gap[a:b + 1]))
            events.append({"player": k, "first_tick": scene.first_tick + a, "last_tick": scene.first_tick + b,
                           "bone": names[int(gap.bone[m])], "clearance": float(gap.gap[m] - radius),
                           "role": event_role(scene.manifest["passes"], k, scene.first_tick + a)})
        steps = q.joint_steps(pos)
        players.append({
            "name": scene.manifest["players"][k]["name"],
            "stance_drift": q.percentiles(np.concatenate(drift)),
            "slip_per_tick": q.percentiles(np.concatenate(slip)),
            "lowest_joint": {"height": float(pos[low[0], low[1], 1]), "joint": names[int(low[1])],
                             "tick": scene.first_tick + int(low[0])},
            "frames_below_floor": int((pos[:, :, 1] < cfg.floor).any(axis=1).sum()),
            "pop_frames": int(pops.shape[0]),
            "pops": _worst_pops(steps, limits, pops, names, scene.first_tick),
            "worst_joint_speed_ratio": float((steps / np.maximum(limits, 1e-9)).max()) if steps.shape[0] else 0.0,
            "ball_body_events": sum(e["player"] == k for e in events),
        })
    touch = []
    for c in contacts:
        r = c["row"]
        bone = scene.players[c["player"]][r, names.index(c["joint"])]
        touch.append({**{key: c[key] for key in ("pass", "player", "tick", "kind")},
                      "error": float(np.linalg.norm(scene.ball[r] - bone) - radius), "height": float(scene.ball[r, 1])})
    errors = np.abs([t["error"] for t in touch])
    report = {
        "scene": str(scene.folder), "frames": int(scene.ball.shape[0]), "fps": fps, "players": players,
        "ball_body_events": events, "contacts": touch,
        "contact_error": q.percentiles(errors), "contact_height": q.percentiles(np.array([t["height"] for t in touch])),
        "kick_classes": _flights(scene), "bounces_per_pass": _bounce_counts(scene, radius),
        "flights_outside_window": _outside_windows(scene, radius, sport),
    }
    report["aims"] = _aims(report, cfg)
    return report


def _worst_pops(steps: np.ndarray, limits: np.ndarray, pops: np.ndarray, names: list[str], first_tick: int) -> list:
    """Up to POPS_LISTED pop frames, worst first: the tick, the joint that moved most over
    its limit, and by how many times its limit."""
    ratio = steps[pops - 1] / np.maximum(limits, 1e-9)
    worst = np.argsort(-ratio.max(axis=1), kind="stable")[:POPS_LISTED]
    return [{"tick": first_tick + int(pops[i]), "joint": names[int(np.argmax(ratio[i]))],
             "ratio": float(ratio[i].max())} for i in worst]


POPS_LISTED = 10


def _flown(scene: Scene):
    """(pass number, pass, launch row, arrival row) of every pass whose whole flight the scene holds."""
    for i, p in enumerate(scene.manifest["passes"]):
        a, b = scene.row(p["launch_tick"]), scene.row(p["arrival_tick"])
        if a is not None and b is not None:
            yield i, p, a, b


def _flights(scene: Scene) -> dict:
    """Per kick class: flight times (s) and apex heights (m, the ball's centre) of its passes."""
    fps = float(scene.manifest["fps"])
    by_class: dict[str, tuple[list, list]] = {}
    for _, p, a, b in _flown(scene):
        times, apexes = by_class.setdefault(p["class"], ([], []))
        times.append((b - a) / fps)
        apexes.append(float(scene.ball[a:b + 1, 1].max()))
    return {name: {"flight_seconds": q.percentiles(np.array(t)), "apex": q.percentiles(np.array(h))}
            for name, (t, h) in sorted(by_class.items())}


MAX_STEP = 0.15  # m: the most a ball near the ground moves up or down in a tick (18 m/s at 120 Hz)


def _bounces(height: np.ndarray, radius: float) -> int:
    """The ground touches in a flight's ball heights: its lowest points no farther from the
    ground than the ball moves in a tick there (a bounce falls between two samples; a free
    flight has no lowest point inside it)."""
    mid = height[1:-1]
    step = np.maximum(np.abs(mid - height[:-2]), np.abs(height[2:] - mid))
    lows = (mid <= height[:-2]) & (mid < height[2:]) & (mid - radius <= np.minimum(step, MAX_STEP) + 0.01)
    return int(lows.sum())


def _bounce_counts(scene: Scene, radius: float) -> dict:
    """{bounces: passes}: the ground touches of the ball between each pass's launch and arrival."""
    counts: dict[str, int] = {}
    for _, _, a, b in _flown(scene):
        key = str(_bounces(scene.ball[a:b + 1, 1], radius))
        counts[key] = counts.get(key, 0) + 1
    return dict(sorted(counts.items()))


def _outside_windows(scene: Scene, radius: float, sport: SportConfig) -> list[dict]:
    """The passes that fly outside their kick class's window in the sport file (time, apex)
    or bounce more than its rules allow: each with what was measured."""
    fps = float(scene.manifest["fps"])
    out = []
    for i, p, a, b in _flown(scene):
        w = sport.flight.windows[KickClass[p["class"].upper()]]
        seconds, apex = (b - a) / fps, float(scene.ball[a:b + 1, 1].max())
        bounces = _bounces(scene.ball[a:b + 1, 1], radius)
        timed = w.min_seconds - 0.5 / fps <= seconds <= w.max_seconds + 0.5 / fps   # (whole ticks)
        if not (timed and w.min_apex <= apex <= w.max_apex and bounces <= sport.rules.bounces_allowed):
            out.append({"pass": i, "class": p["class"], "flight_seconds": seconds, "apex": apex, "bounces": bounces})
    return out


def _aims(report: dict, cfg: QaConfig) -> dict:
    """Each aim with the scene's value beside it: met or not."""
    out = {}

    def aim(name: str, value, limit: float, at_most: bool = True) -> None:
        met = value is not None and (value <= limit if at_most else value >= limit)
        out[name] = {"value": value, "aim": limit, "met": bool(met)}

    players = report["players"]
    drift_med = [p["stance_drift"]["median"] or 0.0 for p in players]
    drift_p95 = [p["stance_drift"]["p95"] or 0.0 for p in players]
    aim("stance_drift_median", max(drift_med, default=0.0), cfg.drift_median_aim)
    aim("stance_drift_p95", max(drift_p95, default=0.0), cfg.drift_p95_aim)
    aim("lowest_joint", min((p["lowest_joint"]["height"] for p in players), default=0.0), cfg.floor, at_most=False)
    aim("pop_frames", sum(p["pop_frames"] for p in players), 0)
    aim("ball_body_events", len(report["ball_body_events"]), 0)
    aim("contact_error", report["contact_error"]["max"], cfg.contact_error_aim)
    aim("flights_outside_window", len(report["flights_outside_window"]), 0)
    return out


def run_qa(folder: str | Path, sport_file: str | None = None) -> dict:
    """The report of the scene in `folder`, judged by `sport_file`'s rules and clips (else
    the shipped sport the scene names, else footvolley)."""
    scene = read_scene(folder)
    shipped = DATA_DIR / "sports" / f"{scene.manifest.get('sport')}.toml"
    sport = load_sport(sport_file or (shipped if shipped.is_file() else SPORT_FILE))
    return measure(scene, clip_step_limits(sport, scene.names), load_qa(), sport)


def describe(report: dict) -> str:
    """The report as a reader scans it: one line per player, the passes, the aims."""
    cm = 100.0

    def stat(s: dict, scale: float = cm, unit: str = "cm") -> str:
        if not s["count"]:
            return "none"
        return f"median {s['median'] * scale:.1f}, p95 {s['p95'] * scale:.1f}, max {s['max'] * scale:.1f} {unit}"

    lines = [f"{report['scene']}: {report['frames']} frames at {report['fps']:g} fps"]
    for p in report["players"]:
        lines.append(f"  {p['name']}: stance drift {stat(p['stance_drift'])} over {p['stance_drift']['count']} "
                     f"stances; slip per tick {stat(p['slip_per_tick'])}; lowest joint "
                     f"{p['lowest_joint']['height'] * cm:+.1f} cm ({p['lowest_joint']['joint']}); "
                     f"{p['pop_frames']} pop frames; {p['ball_body_events']} ball-in-body events")
    for e in report["ball_body_events"]:
        lines.append(f"  ball in player {e['player']}'s {e['bone']} at ticks {e['first_tick']}..{e['last_tick']} "
                     f"({e['clearance'] * cm:+.1f} cm; {e['role']})")
    lines.append(f"  contacts: error {stat(report['contact_error'])}; ball height {stat(report['contact_height'])}")
    for name, c in report["kick_classes"].items():
        lines.append(f"  {name}: flight {stat(c['flight_seconds'], 1.0, 's')}; apex {stat(c['apex'], 1.0, 'm')}")
    lines.append("  bounces per pass: " + ", ".join(f"{k}: {v}" for k, v in report["bounces_per_pass"].items()))
    for f in report["flights_outside_window"]:
        lines.append(f"  pass {f['pass']} ({f['class']}) outside its window: {f['flight_seconds']:.2f} s, "
                     f"apex {f['apex']:.2f} m, {f['bounces']} bounce(s)")
    for name, a in report["aims"].items():
        lines.append(f"  {'ok  ' if a['met'] else 'MISS'} {name}: {a['value']} (aim {a['aim']})")
    return "\n".join(lines)


def plot_qa(report: dict, out: str) -> None:
    """The distributions: stance drift and slip per player, contact heights and errors,
    flight times per kick class."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    players = report["players"]
    axes[0, 0].bar([p["name"] for p in players], [(p["stance_drift"]["median"] or 0) * 100 for p in players],
                   label="median")
    axes[0, 0].plot([p["name"] for p in players], [(p["stance_drift"]["p95"] or 0) * 100 for p in players], "o",
                    color="tab:red", label="p95")
    axes[0, 0].set_ylabel("stance drift (cm)")
    axes[0, 0].legend(fontsize=8)
    axes[0, 1].hist([c["height"] for c in report["contacts"]], bins=20, color="tab:green")
    axes[0, 1].set_xlabel("ball height at contact (m)")
    axes[1, 0].hist([c["error"] * 100 for c in report["contacts"]], bins=20, color="tab:purple")
    axes[1, 0].set_xlabel("contact error (cm)")
    classes = report["kick_classes"]
    axes[1, 1].bar(list(classes), [c["flight_seconds"]["median"] or 0 for c in classes.values()],
                   yerr=[(c["flight_seconds"]["max"] or 0) - (c["flight_seconds"]["median"] or 0)
                         for c in classes.values()])
    axes[1, 1].set_ylabel("flight time (s), median and max")
    fig.suptitle(f"qa: {report['scene']}")
    fig.tight_layout()
    save_figure(fig, out)
