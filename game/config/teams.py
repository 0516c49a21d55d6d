"""data/teams/*.toml: team names, colours, player names, the player the user drives and
the players a network session's peers drive."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from game.config.sport import SportConfig
from game.config.table import DATA_DIR, read_toml
from game.errors import DataError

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
    peers: tuple[str, ...] = ()     # a network session's players, by seat (the host's first)

    def names_for(self, sport: SportConfig) -> list[str]:
        """Each of the sport's players' name: the k-th player of team t is teams[t].players[k]."""
        seen: dict[int, int] = {}
        out = []
        for p in sport.players:
            k = seen.get(p.team, 0)
            seen[p.team] = k + 1
            out.append(self.teams[p.team].players[k])
        return out


def load_teams(path: str | Path = TEAMS_FILE, sport: SportConfig | None = None) -> TeamsConfig:
    """Team names, colours and player names; with `sport`, also checked against its players."""
    root = read_toml(path)
    teams = []
    for t in root.tables("teams"):
        teams.append(TeamSpec(t.string("name"), t.colour("colour"), tuple(t.strings("players"))))
        t.done()
    names = [n for team in teams for n in team.players]
    if len(set(names)) != len(names):
        raise DataError(f"{root.path}: teams: player names must be unique")
    user = root.string("user")
    if user not in names:
        raise root.error("user", f"expected one of the players ({', '.join(names)}), got {user!r}")
    peers = tuple(root.strings("peers")) if "peers" in root.values else ()
    for name in peers:
        if name not in names:
            raise root.error("peers", f"expected players of these teams ({', '.join(names)}), got {name!r}")
    if len(set(peers)) != len(peers):
        raise root.error("peers", "a player is driven by one peer at most")
    root.done()
    config = TeamsConfig(Path(path), tuple(teams), user, peers)
    if sport is not None:
        for team in sorted({p.team for p in sport.players}):
            need = sum(1 for p in sport.players if p.team == team)
            if team >= len(teams):
                raise DataError(f"{root.path}: teams: {sport.name} has a team {team}; this file has {len(teams)} teams")
            if len(teams[team].players) < need:
                raise DataError(f"{root.path}: teams[{team}].players: {sport.name} needs {need}, "
                                f"got {len(teams[team].players)}")
    return config
