"""Every data file is read and validated here, and nowhere else: one module per kind of file.

    table    the validating TOML reader every loader uses (DATA_DIR, Table, read_toml)
    engine   data/engine.toml           the clock
    motions  data/motions/*.toml        the motion database spec
    sport    data/sports/*.toml         a sport
    sensors  data/sensors.toml          sensor ingest
    teams    data/teams/*.toml          teams and the user's player
    skeletons data/skeletons/*.toml     BVH conventions' joint names, the units a BVH may be in, body trackers' joints
    qa       data/qa.toml               how `footvolley qa` measures a scene
    net      data/net.toml              network sessions

A bad file raises one DataError naming the file, the key and what was expected. Each
loader checks every key it knows and refuses keys it does not, so a typo in a data file
is an error rather than a silently ignored setting.
"""

from __future__ import annotations

from pathlib import Path

from game.config.engine import EngineConfig, load_engine
from game.config.motions import load_motions
from game.config.qa import QaConfig, load_qa
from game.config.sensors import SensorConfig, load_sensors
from game.config.skeletons import load_skeleton_map, load_tracker_maps, load_units
from game.config.sport import SportConfig, load_sport
from game.config.table import DATA_DIR
from game.config.teams import TEAMS_FILE, TeamsConfig, load_teams
from game.errors import DataError

__all__ = ["DATA_DIR", "TEAMS_FILE", "DataError", "EngineConfig", "SensorConfig", "QaConfig", "SportConfig", "TeamsConfig",
           "check_file", "load_engine", "load_motions", "load_qa", "load_sensors", "load_sport", "load_teams"]


def check_file(path: str | Path) -> str:
    """Validate one data file by what it is (its folder or name); returns what it was."""
    p = Path(path)
    if p.suffix == ".bvh":
        from engine.motion.bvh import read_bvh
        from game.user_motion import conformed, listed_clip, user_joint_rows

        spec = load_motions()   # what --user-motion and replay: need of it, in any tool's names and units
        user_joint_rows(conformed(read_bvh(p), spec, p, listed_clip(spec, p) is not None).skeleton, spec, p)
        return "BVH clip"
    if p.parent.name == "sports":
        sport = load_sport(p)
        load_motions(sport.motions)
        return f"sport {sport.name}"
    if p.parent.name == "teams":
        load_teams(p)
        return "teams"
    if p.parent.name == "skeletons":
        if p.name == "units.toml":
            load_units(p)
            return "units"
        if p.name == "trackers.toml":
            return f"body trackers' joints of {', '.join(load_tracker_maps(p))}"
        return f"skeleton names of {load_skeleton_map(p, load_motions().user_joints).name}"
    if p.parent.name == "motions":
        load_motions(p)
        return "motion data"
    if p.name == "sensors.toml":
        load_sensors(p)
        return "sensors"
    if p.name == "qa.toml":
        load_qa(p)
        return "qa measures"
    if p.name == "net.toml":
        from game.config.net import load_net

        load_net(p)
        return "network sessions"
    if p.name == "engine.toml":
        load_engine(p)
        return "engine"
    raise DataError(f"{p}: not a data file this game knows (sports/, teams/, motions/, skeletons/, engine.toml, "
                    f"sensors.toml, qa.toml, net.toml or a .bvh)")
