"""A rollback session (after GGPO and GGRS): several peers simulate the same world, and
only input records cross the wire.

Each peer's input stream is its seat's records per tick. Local input read at tick t is
applied at t + input_delay; a remote seat's ticks not yet received are predicted to bring
nothing new, and when they arrive bringing something, the world goes back to the first of
them (World.load_state of the state saved before it) and simulates the ticks again;
only ticks past the confirmed one (below) are saved: no rollback returns to the others. A
peer runs at most max_prediction ticks past the last tick every seat's input is known
for (the confirmed tick), and a peer that is ahead of another waits a tick (time
synchronisation), one that is behind runs two.

The host is the hub: it welcomes peers after a handshake (the caller's `admit` compares
versions and fingerprints), relays every seat's stream to the others and to spectators,
and decides for a peer it no longer hears: after disconnect_seconds the seat's stream
goes on as empty ticks the host writes (its player follows the tactics), until the peer
comes back (its own stream resumes at a tick the host names, after the state it sends).
Peers exchange the state hash of every hash_every-th confirmed tick; a mismatch stops
both, each writing its snapshot of that tick.
"""

from __future__ import annotations

import enum
import os
import random
import select
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from engine.ecs import Input, InputQueue, World
from engine.ecs.rollback import DesyncError
from engine.ecs.world import WorldState
from engine.net import protocol as wire
from engine.net.endpoint import Address, Endpoint, NetError
from engine.net.protocol import Header, InputBlock, Inputs, Kind, PacketError, StateChunk, VersionError

Records = tuple[tuple[int, bytes], ...]   # one tick of one seat: (channel number, packed record)
FOREVER = 1 << 62
HASHES_AHEAD = 100   # a peer's hashes kept while this one catches up: 100 x hash_every_ticks ahead at most


class Role(enum.Enum):
    HOST = "host"
    PLAYER = "join"
    SPECTATOR = "watch"


@dataclass(frozen=True)
class SessionConfig:
    """data/net.toml's [session] (game/config/net.py)."""
    input_delay: int           # ticks between reading local input and applying it
    max_prediction: int        # ticks a peer runs past the confirmed tick
    ring_ticks: int            # saved states kept for rollbacks
    hash_every: int            # ticks between exchanged state hashes
    keepalive_seconds: float
    disconnect_seconds: float
    handshake_seconds: float
    sync_slack: float          # ticks ahead of a peer that make this one wait a tick
    max_packet_ticks: int      # input ticks one datagram repeats, at most
    max_datagrams: int         # datagrams read per poll
    rejoin_lead_ticks: int     # a returning peer's own input starts this far past the host's tick
    chunk_bytes: int           # a state's datagram size when sent to a returning peer or spectator
    resend_seconds: float      # a state chunk not acknowledged is sent again this often


@dataclass(frozen=True)
class SeatInfo:
    player: int                # the player its user drives
    name: str


class Simulation(Protocol):
    """What a session drives: a world, its input queue (the local inputs, and the recording
    of the confirmed ones), a tick from given inputs, and its state as bytes."""
    world: World
    inputs: InputQueue

    def run_inputs(self, inputs: dict[type[Input], np.ndarray]) -> None: ...
    def rewound(self, tick: int) -> None: ...
    def state_bytes(self, state: WorldState) -> bytes: ...
    def load_state_bytes(self, data: bytes) -> None: ...
    def write_snapshot(self, state: WorldState, path: str) -> None: ...


class SessionDesync(DesyncError):
    """Two peers' confirmed states differ: the message names the tick and both hashes."""


@dataclass
class _Link:
    """One remote peer (on the host: each joiner and spectator; elsewhere: the host)."""
    address: Address
    seat: int                  # its seat, -1 for a spectator
    name: str
    last_heard: float
    sequence: int = 0
    last_sequence: int = -1
    remote_tick: int = 0
    remote_tick_at: float = 0.0
    echo_ms: int = 0           # its last sent_ms ...
    echo_at: float = 0.0       # ... heard at
    rtt_ms: float = float("nan")
    last_sent: float = -1e9
    acked: dict[int, int] = field(default_factory=dict)     # per seat: every tick up to this it has
    sent_up_to: dict[int, int] = field(default_factory=dict)
    connected: bool = True
    ready: bool = False        # built its match (the host starts when every joiner is)
    started: bool = False      # has sent input since START
    transfer: _Transfer | None = None
    start_body: dict[str, Any] | None = None


@dataclass
class _Transfer:
    tick: int
    chunks: list[bytes]
    acked: set[int] = field(default_factory=set)
    last_sent: float = -1e9


class Session:
    """One peer's side. The host and joiners run `handshake`/`lobby`, then `attach` the
    simulation, `start`, and call `advance` once per frame."""

    def __init__(self, role: Role, endpoint: Endpoint, config: SessionConfig, dt: float,
                 clock: Callable[[], float], seat_field: str = "seat"):
        self.role, self.endpoint, self.config, self.dt = role, endpoint, config, dt
        self.clock = clock
        self.seat_field = seat_field
        self.session_id = random.SystemRandom().getrandbits(32) if role is Role.HOST else 0
        self.links: dict[Address, _Link] = {}
        self.seats: list[SeatInfo] = []
        self.local_seat = 0 if role is Role.HOST else -1
        self.sim: Simulation | None = None
        self.bad_packets: dict[str, int] = {}
        self.rollbacks = self.max_rollback = self.waits = self.resends = self.resimulated = 0
        self.desyncs = 0
        self.messages: list[str] = []          # what the session has to tell the user, in order
        self.started = False
        self.finished = False
        self._t0 = clock()
        self._refused: str | None = None
        self._welcome: dict[str, Any] | None = None
        self._admit: Callable[[dict[str, Any], list[SeatInfo]], dict[str, Any] | str] | None = None
        self._incoming: dict[int, bytes] = {}  # state chunks arriving
        self._resume_at: tuple[int, int] | None = None   # (state tick, own stream's first tick) of a START
        self._expected_chunks = 0
        self._welcome_extra: dict[str, Any] = {}
        self.own_from = 0                      # a returning joiner: the first tick of its stream it sends
        self.players_wanted = 1                # the host's lobby: seats it waits for
        self.received: list[int] = []          # per seat (attach): every tick up to this is known

    # -- time -------------------------------------------------------------------------
    def _ms(self) -> int:
        return int((self.clock() - self._t0) * 1000) & 0xFFFFFFFF

    def _wait(self, seconds: float) -> None:
        """Block until a datagram comes or `seconds` pass (the handshake's loops only)."""
        select.select([self.endpoint.sock], [], [], seconds)

    # -- the handshake ------------------------------------------------------------------
    def handshake(self, host: Address, hello: dict[str, Any]) -> dict[str, Any]:
        """A joiner or spectator asks the host in; returns the WELCOME body (seat, seats,
        seed, ...). NetError if refused (with the host's reason) or unanswered."""
        link = _Link(address=host, seat=-1, name="host", last_heard=self.clock())
        self.links[host] = link
        deadline = self.clock() + self.config.handshake_seconds
        body = dict(hello, role=self.role.value)
        while self._welcome is None or not self._welcome["full"]:   # until every seat of the lobby is taken
            if self._refused is not None:
                raise NetError(f"refused by the host {host[0]}:{host[1]}: {self._refused}")
            now = self.clock()
            if self._welcome is None and now > deadline:
                raise NetError(f"no answer from a host at {host[0]}:{host[1]} in {self.config.handshake_seconds:g} s")
            if self._welcome is not None and now - link.last_heard > self.config.disconnect_seconds:
                raise NetError(f"the host {host[0]}:{host[1]} stopped answering before the match began")
            if now - link.last_sent > 0.25:
                self._send_json(link, Kind.HELLO, body)   # again: the host answers every HELLO, so both know the other is there
            self._wait(0.02)
            self._poll()
        welcome = self._welcome
        self.session_id = int(welcome["session"])
        self.local_seat = int(welcome["seat"])
        self.seats = [SeatInfo(int(p), str(n)) for p, n in welcome["seats"]]
        return welcome

    def open_lobby(self, own: SeatInfo,
                   admit: Callable[[dict[str, Any], list[SeatInfo]], dict[str, Any] | str]) -> None:
        """The host takes seat 0; `admit(hello, seats)` returns the peer's seat (`player`,
        `name`) or a refusal (a str naming what differs)."""
        self.seats = [own]
        self._admit = admit

    def lobby(self, players: int, on_change: Callable[[str], None] | None = None) -> list[SeatInfo]:
        """The host waits until `players` seats (its own among them) are taken."""
        self.players_wanted = players
        while len(self.seats) < players:
            before = len(self.seats)
            self._wait(0.02)
            self._poll()
            if on_change is not None and len(self.seats) != before:
                on_change(f"{self.seats[-1].name} joined ({len(self.seats)} of {players})")
        for link in self.links.values():   # the full table, to every peer that waits for it
            if link.connected:
                self._send_json(link, Kind.WELCOME, self._welcome_body(link))
        return list(self.seats)

    # -- running ---------------------------------------------------------------------------
    def attach(self, sim: Simulation) -> None:
        """The match every peer builds from the same files and the WELCOME's seed and seats."""
        self.sim = sim
        n = len(self.seats)
        self.stream: list[dict[int, Records]] = [{} for _ in range(n)]
        self.received = [-1] * n
        self.source_from = [0] * n               # host: the first tick a seat's own peer sends
        self.fill_until = [-1] * n               # host: it writes a seat's empty ticks up to this (a dropped peer's)
        self._ring: dict[int, WorldState] = {}
        self._hashes: dict[int, str] = {}        # the hash at tick t as last simulated ...
        self._hash_states: dict[int, WorldState] = {}
        self._confirmed_hash: dict[int, str] = {}
        self._remote_hash: dict[int, tuple[str, _Link]] = {}
        self._rollback_to: int | None = None
        self.recorded = sim.world.tick - 1       # confirmed ticks written to the recording
        self._dtypes = sim.inputs.record_dtypes()
        self._sizes = tuple(d.itemsize for d in self._dtypes)
        if self.local_seat >= 0:
            for t in range(self.config.input_delay):
                self._store(self.local_seat, t, ())

    def start(self) -> None:
        """Host: wait until every joiner has built its match, then START. Joiner: READY,
        then wait for START (and, joining a match under way, the state it names)."""
        if self.role is Role.HOST:
            while not all(link.ready for link in self.links.values() if link.seat >= 0):
                if self._lost_all_waiting():
                    break
                for link in self.links.values():
                    if link.connected and self.clock() - link.last_sent > self.config.keepalive_seconds:
                        self._send_json(link, Kind.WELCOME, self._welcome_body(link))
                self._wait(0.02)
                self._poll()
            for link in self.links.values():
                if link.ready:
                    link.start_body = {"tick": 0}
                    self._send_json(link, Kind.START, link.start_body)
            self.started = True
            return
        link = next(iter(self.links.values()))   # a joiner's one link: the host
        deadline = self.clock() + self.config.handshake_seconds + self.config.disconnect_seconds
        while not self.started:
            if self.clock() > deadline:
                raise NetError(f"the host {link.address[0]}:{link.address[1]} never started the match")
            if self.clock() - link.last_sent > 0.1:
                self._send_json(link, Kind.READY, {})
            self._wait(0.02)
            self._poll()

    def advance(self, last_tick: int) -> int:
        """One frame: read the network, roll back if a remote input proved a prediction
        wrong, run the ticks time synchronisation allows (none past `last_tick`), send.
        Returns the ticks run forward."""
        self._poll()
        self._drop_silent()
        self._fill_for_host()
        w = self.simulation.world
        if self._rollback_to is not None:
            if self._rollback_to < w.tick:
                self._resimulate(self._rollback_to)
            self._rollback_to = None
        for link in self.links.values():   # a peer ready to join the match under way gets the corrected state
            if self.started and link.ready and link.connected and not link.started and link.start_body is None:
                self._begin_catch_up(link)
        ran = 0
        for _ in range(self._ticks_this_frame()):
            if w.tick >= last_tick:
                break
            if self.role is Role.SPECTATOR:
                if w.tick > self.confirmed:
                    break
            elif w.tick > self.confirmed + self.config.max_prediction:
                self.waits += 1
                break
            self._take_local(w.tick)
            self._run(w.tick)
            ran += 1
        self._fill_for_host()
        self._confirm()
        self._send_all()
        return ran

    def done(self, last_tick: int) -> bool:
        """`last_tick` reached, and every tick before it confirmed (no rollback can come)."""
        return self.simulation.world.tick >= last_tick and self.confirmed >= last_tick - 1 and self._rollback_to is None

    def finish(self, last_tick: int) -> None:
        """At the end: until every tick before `last_tick` is confirmed, then until the
        others have this peer's stream that far (bounded by disconnect_seconds), then BYE."""
        while not self.done(last_tick):
            self.advance(last_tick)
            self._wait(self.dt)
        deadline = self.clock() + self.config.disconnect_seconds
        while self.clock() < deadline and not self._others_have(last_tick - 1):
            self._wait(self.dt)
            self._poll()
            self._fill_for_host()
            self._send_all()
        self._goodbye()
        self.finished = True

    def leave(self) -> None:
        """Say goodbye (a window closed): the host gives this peer's player to the tactics at once."""
        self._goodbye()
        self.endpoint.close()

    def _goodbye(self) -> None:
        for link in self.links.values():
            if link.connected:
                for _ in range(3):   # three: one lost costs the others only the disconnect wait
                    self._send(link, wire.header_bytes(self._header(link, Kind.BYE)))

    @property
    def simulation(self) -> Simulation:
        assert self.sim is not None, "attach the simulation first"
        return self.sim

    @property
    def confirmed(self) -> int:
        return min(self.received) if self.received else -1

    # -- the ticks ---------------------------------------------------------------------------
    def _ticks_this_frame(self) -> int:
        """Time synchronisation: 1, or 0 when this peer is ahead of a peer it plays with by
        more than sync_slack ticks, or 2 when it is behind by as much (a spectator catches
        up on whatever is confirmed, four at a time)."""
        if self.role is Role.SPECTATOR:
            return 4
        now = self.clock()
        ahead = [self.simulation.world.tick - self._remote_now(link, now) for link in self.links.values()
                 if link.connected and self._plays(link) and link.started]
        if not ahead:
            return 1
        if max(ahead) > self.config.sync_slack:
            self.waits += 1
            return 0
        return 2 if max(ahead) < -self.config.sync_slack else 1

    def _plays(self, link: _Link) -> bool:
        """A link to a peer that drives a seat (on a joiner, the host)."""
        return link.seat >= 0 or self.role is not Role.HOST

    def _remote_now(self, link: _Link, now: float) -> float:
        """The tick `link`'s peer is at now, from the tick it last said and half the round trip."""
        rtt = 0.0 if np.isnan(link.rtt_ms) else link.rtt_ms / 1000.0
        return link.remote_tick + (now - link.remote_tick_at + rtt / 2) / self.dt

    def _take_local(self, tick: int) -> None:
        """This tick's local input, stamped for tick + input_delay and marked with our seat."""
        records = self.simulation.inputs.take(tick)
        if self.local_seat < 0:
            return
        at = tick + self.config.input_delay
        if at < self.own_from or at <= self.received[self.local_seat]:
            return   # a returning peer's ticks the host still writes
        packed = []
        for number, record in records:
            record = record.copy()
            record[self.seat_field] = self.local_seat
            packed.append((number, record.tobytes()))
        self._store(self.local_seat, at, tuple(packed))

    def _inputs_of(self, tick: int) -> dict[type[Input], np.ndarray]:
        records = [(number, np.frombuffer(raw, self._dtypes[number]).reshape(()))
                   for s in range(len(self.seats)) for number, raw in self.stream[s].get(tick, ())]
        return self.simulation.inputs.pack(records)

    def _run(self, tick: int) -> None:
        w = self.simulation.world
        if tick > self.confirmed:
            self._ring[tick] = w.save_state()
        else:   # every input of it known: no rollback can return to it (nor a rejoin, which starts after it)
            self._ring.pop(tick, None)
        self.simulation.run_inputs(self._inputs_of(tick))
        if w.tick % self.config.hash_every == 0:
            self._hashes[w.tick] = w.state_hash()
            self._hash_states[w.tick] = w.save_state()
        self._ring.pop(tick - self.config.ring_ticks, None)

    def _resimulate(self, tick: int) -> None:
        w = self.simulation.world
        state = self._ring.get(tick)
        if state is None:
            raise NetError(f"rollback to tick {tick} is beyond the {self.config.ring_ticks} saved ticks")
        now = w.tick
        w.load_state(state)
        self.simulation.rewound(tick)
        self.rollbacks += 1
        self.max_rollback = max(self.max_rollback, now - tick)
        while w.tick < now:
            self._run(w.tick)
            self.resimulated += 1

    def _store(self, seat: int, tick: int, records: Records) -> bool:
        """Keep a seat's tick; True if it was new."""
        stream = self.stream[seat]
        if tick <= self.received[seat] or tick in stream:
            return False
        stream[tick] = records
        while self.received[seat] + 1 in stream:
            self.received[seat] += 1
        if records and self.sim is not None and tick < self.simulation.world.tick and seat != self.local_seat:
            self._rollback_to = tick if self._rollback_to is None else min(self._rollback_to, tick)
        return True

    def _confirm(self) -> None:
        """Write newly confirmed ticks to the recording, trade their hashes, forget old ones."""
        w = self.simulation.world
        upto = min(self.confirmed, w.tick - 1)
        queue = self.simulation.inputs
        for t in range(self.recorded + 1, upto + 1):
            if queue.recording:
                queue.write(t, [(number, np.frombuffer(raw, self._dtypes[number]).reshape(()))
                                for s in range(len(self.seats)) for number, raw in self.stream[s].get(t, ())])
            if (t + 1) % self.config.hash_every == 0 and t + 1 in self._hashes:
                digest = self._hashes[t + 1]
                self._confirmed_hash[t + 1] = digest
                for link in self.links.values():
                    if link.connected and (self.role is Role.HOST or link.seat == -1):
                        if link.started or self.role is not Role.HOST:
                            self._send(link, wire.encode_hash(self._header(link, Kind.HASH), t + 1, bytes.fromhex(digest)))
                self._check_hash(t + 1)
        self.recorded = max(self.recorded, upto)
        keep = self.recorded - self.config.ring_ticks
        for table in (self._hashes, self._hash_states, self._confirmed_hash, self._remote_hash):
            for t in [t for t in table if t < keep - 4 * self.config.hash_every]:
                del table[t]
        oldest = min([keep] + [min(link.acked.values(), default=keep) for link in self.links.values()
                               if link.connected and self.role is Role.HOST])
        for stream in self.stream:
            for t in [t for t in stream if t < oldest]:
                del stream[t]

    def _check_hash(self, tick: int) -> None:
        ours, theirs = self._confirmed_hash.get(tick), self._remote_hash.get(tick)
        if ours is None or theirs is None:
            return
        digest, link = theirs
        if digest != ours:
            self._desync(tick, ours, digest, link)

    def _desync(self, tick: int, ours: str, theirs: str | None, link: _Link) -> None:
        self.desyncs += 1
        path = self._write_desync_snapshot(tick)
        for _ in range(3):
            self._send(link, wire.encode_tick(self._header(link, Kind.DESYNC), tick))
        whose = "the host's" if link.seat < 0 or self.role is not Role.HOST else f"{link.name}'s"
        other = f", {whose} {theirs}" if theirs else f"; {whose} differs"
        raise SessionDesync(f"desync at tick {tick}: this peer's state {ours}{other}; this peer's snapshot "
                            f"of tick {tick} is {path}, the other peer writes its own")

    def _write_desync_snapshot(self, tick: int) -> str:
        role = "host" if self.role is Role.HOST else (f"seat{self.local_seat}" if self.local_seat >= 0 else "watch")
        path = os.path.abspath(f"footvolley-desync-tick{tick}-{role}.snapshot")
        state = self._hash_states.get(tick)
        if state is not None:
            self.simulation.write_snapshot(state, path)
        return path

    # -- the host's decisions ---------------------------------------------------------------
    def _fill_for_host(self) -> None:
        """The host writes empty ticks for a seat nobody sends (dropped, or not back yet); a
        joiner that has lost the host writes them for every other seat."""
        if self.sim is None or not self.started:
            return
        horizon = self.simulation.world.tick + self.config.input_delay
        lost = self.role is not Role.HOST and self._host_lost()
        for seat in range(len(self.seats)):
            if seat != self.local_seat:
                upto = horizon if lost else min(horizon, self.fill_until[seat])
                for t in range(self.received[seat] + 1, upto + 1):
                    self._store(seat, t, ())

    def _host_lost(self) -> bool:
        link = self._host_link()
        return link is not None and not link.connected

    def _drop_silent(self) -> None:
        now = self.clock()
        for link in self.links.values():
            playing = link.started or self.role is not Role.HOST and self.started   # a joiner's host: since START
            patience = self.config.disconnect_seconds if playing else self.config.handshake_seconds
            if link.connected and now - link.last_heard > patience:
                self._drop(link, f"{link.name} is not answering ({patience:g} s)")

    def _drop(self, link: _Link, why: str, goodbye: bool = False) -> None:
        link.connected = False
        link.transfer = None
        if self.role is Role.HOST and link.seat >= 0:
            self.fill_until[link.seat] = FOREVER
            self.messages.append(f"{why}: {self.seats[link.seat].name} follows the tactics")
        elif self.role is not Role.HOST and not goodbye:
            self.messages.append(f"{why}: the match goes on here alone, the others' players follow the tactics")
        else:
            self.messages.append(f"{why}")

    def _lost_all_waiting(self) -> bool:
        self._drop_silent()
        return not any(link.connected for link in self.links.values() if link.seat >= 0)

    def _host_link(self) -> _Link | None:
        if self.role is Role.HOST:
            return None
        return next(iter(self.links.values()), None)

    def _welcome_peer(self, hello: dict[str, Any], address: Address) -> None:
        assert self._admit is not None
        link = self.links.get(address)
        if link is not None and link.connected:   # its WELCOME was lost
            self._send_json(link, Kind.WELCOME, self._welcome_body(link))
            return
        role = hello.get("role")
        answer = self._admit(hello, list(self.seats)) if role in ("join", "watch") else "not a join or a watch"
        if isinstance(answer, str):
            self._refuse(address, answer)
            return
        name = str(answer.get("name", "spectator"))
        dropped = [k for k in range(1, len(self.seats))
                   if not any(lk.seat == k and lk.connected for lk in self.links.values())]
        if role == "watch":
            seat = -1
        elif self.started and hello.get("player") is None and dropped:
            seat = dropped[0]   # a peer coming back takes the seat it left
        elif self.started and hello.get("player") is None and any(
                lk.connected and lk.seat > 0 and self.clock() - lk.last_heard > 3 * self.config.keepalive_seconds
                for lk in self.links.values()):
            return   # a peer gone quiet may be this one, back before its seat is dropped: it asks again
        else:
            player = int(answer["player"])
            taken = {s.player: k for k, s in enumerate(self.seats)}
            if player in taken:
                seat = taken[player]
                holder = next((lk for lk in self.links.values() if lk.seat == seat and lk.connected), None)
                if seat == 0 or holder is not None or not self.started:
                    self._refuse(address, f"{self.seats[seat].name} is driven by another peer already")
                    return
            elif self.started:
                self._refuse(address, "the match has started: only a dropped peer's player can be taken back")
                return
            elif len(self.seats) >= self.players_wanted:
                self._refuse(address, f"the session is full ({self.players_wanted} players)")
                return
            else:
                self.seats.append(SeatInfo(player, name))
                seat = len(self.seats) - 1
        link = _Link(address=address, seat=seat, name=name if seat < 0 else self.seats[seat].name,
                     last_heard=self.clock())
        self.links[address] = link
        self._send_json(link, Kind.WELCOME, self._welcome_body(link))
        self.messages.append(f"{link.name} {'watches' if seat < 0 else 'joins'} from {address[0]}:{address[1]}")

    def _welcome_body(self, link: _Link) -> dict[str, Any]:
        return {"session": self.session_id, "seat": link.seat, "seats": [[s.player, s.name] for s in self.seats],
                "full": len(self.seats) >= self.players_wanted, "under_way": self.started, **self._welcome_extra}

    def set_welcome(self, extra: dict[str, Any]) -> None:
        """What the WELCOME tells every peer besides its seat: the seed, say."""
        self._welcome_extra = extra

    def _refuse(self, address: Address, reason: str) -> None:
        self.messages.append(f"refused {address[0]}:{address[1]}: {reason}")
        h = Header(Kind.REFUSE, 0, self.session_id, 0, 0, self._ms(), 0, 0)
        self.endpoint.send(wire.encode_json(h, {"reason": reason}), address)

    def _begin_catch_up(self, link: _Link) -> None:
        """A peer ready to join a match under way: the state of the last confirmed tick and
        every input since; its own stream resumes rejoin_lead_ticks past the host's tick."""
        w = self.simulation.world
        tick = min(self.confirmed + 1, w.tick)   # every input before it known, and simulated here
        state = self._ring.get(tick) if tick < w.tick else w.save_state()
        if state is None:
            tick, state = w.tick, w.save_state()
        data = self.simulation.state_bytes(state)
        size = self.config.chunk_bytes
        link.transfer = _Transfer(tick, [data[i:i + size] for i in range(0, len(data), size)] or [b""])
        link.acked = {s: tick - 1 for s in range(len(self.seats))}
        body: dict[str, Any] = {"tick": tick, "state_chunks": len(link.transfer.chunks)}
        if link.seat >= 0:
            resume = max(self.received[link.seat] + 1, w.tick + self.config.input_delay + self.config.rejoin_lead_ticks)
            self.source_from[link.seat] = resume
            self.fill_until[link.seat] = resume - 1
            body["resume"] = resume
            self.messages.append(f"{link.name} is back: its input from tick {resume}")
        link.start_body = body
        self._send_json(link, Kind.START, body)

    # -- the wire ------------------------------------------------------------------------------
    def _header(self, link: _Link, kind: Kind) -> Header:
        link.sequence += 1
        now = self.clock()
        tick = self.simulation.world.tick if self.sim is not None else 0
        return Header(kind, self.local_seat, self.session_id, link.sequence, tick, self._ms(), link.echo_ms,
                      int((now - link.echo_at) * 1000) if link.echo_at else 0)

    def _send(self, link: _Link, data: bytes) -> None:
        link.last_sent = self.clock()
        self.endpoint.send(data, link.address)

    def _send_json(self, link: _Link, kind: Kind, body: dict[str, Any]) -> None:
        self._send(link, wire.encode_json(self._header(link, kind), body))

    def _streams_for(self, link: _Link) -> list[int]:
        """The seats whose streams go to `link`: the host sends a peer every seat but its
        own, a joiner sends the host its own seat."""
        if self.role is not Role.HOST:
            return [self.local_seat] if self.local_seat >= 0 else []
        return [s for s in range(len(self.seats))
                if s != link.seat or link.acked.get(s, -1) < self.source_from[s] - 1]   # a returning peer's own, till it resumes

    def _send_all(self) -> None:
        now = self.clock()
        for link in self.links.values():
            if not link.connected:
                continue
            if link.transfer is not None:
                self._send_state(link, link.transfer, now)
                continue
            if self.role is Role.HOST and not link.started:
                if link.start_body is not None and now - link.last_sent > 0.1:
                    self._send_json(link, Kind.START, link.start_body)
                continue
            blocks = []
            for seat in self._streams_for(link):
                first = link.acked.get(seat, -1) + 1
                last = min(self.received[seat], first + self.config.max_packet_ticks - 1)
                if seat == link.seat:
                    last = min(last, self.source_from[seat] - 1)
                if last < first:
                    continue
                sent = link.sent_up_to.get(seat, -1)
                self.resends += max(0, min(sent, last) - first + 1)
                link.sent_up_to[seat] = max(sent, last)
                blocks.append(InputBlock(seat, first, tuple(self.stream[seat].get(t, ()) for t in range(first, last + 1))))
            if not blocks and now - link.last_sent < self.config.keepalive_seconds:
                continue
            acks = tuple((s, self.received[s]) for s in self._acked_seats(link))
            self._send(link, wire.encode_inputs(self._header(link, Kind.INPUTS), Inputs(acks, tuple(blocks))))

    def _acked_seats(self, link: _Link) -> list[int]:
        if self.role is Role.HOST:
            return [link.seat] if link.seat >= 0 else []
        return list(range(len(self.seats)))

    def _send_state(self, link: _Link, transfer: _Transfer, now: float) -> None:
        if now - transfer.last_sent < self.config.resend_seconds:
            return
        transfer.last_sent = now
        self._send_json(link, Kind.START, link.start_body or {})
        for i, chunk in enumerate(transfer.chunks):
            if i not in transfer.acked:
                self._send(link, wire.encode_chunk(self._header(link, Kind.STATE),
                                                   StateChunk(transfer.tick, i, len(transfer.chunks), chunk)))

    def _bad(self, reason: str) -> None:
        self.bad_packets[reason] = self.bad_packets.get(reason, 0) + 1

    def _poll(self) -> None:
        for data, address in self.endpoint.receive(self.config.max_datagrams):
            try:
                self._receive(data, address)
            except VersionError as exc:
                self._bad("wrong version")
                if self.role is Role.HOST and exc.kind == Kind.HELLO:
                    self._refuse(address, f"protocol version {exc.version}; this host speaks version {wire.VERSION}")
                elif exc.kind == Kind.REFUSE and address in self.links:
                    try:
                        self._refused = str(wire.json_after_header(data).get("reason", "no reason given"))
                    except PacketError:
                        pass
            except PacketError as exc:
                self._bad(exc.reason)

    def _receive(self, data: bytes, address: Address) -> None:
        h, reader = wire.decode_header(data)
        link = self.links.get(address)
        if h.kind is Kind.HELLO:
            if self.role is not Role.HOST:
                raise PacketError("unexpected message")
            self._welcome_peer(wire.decode_json(reader), address)
            return
        if link is None:
            raise PacketError("unknown peer")
        if h.kind is Kind.REFUSE:
            self._refused = str(wire.decode_json(reader).get("reason", "no reason given"))
            return
        if h.kind is Kind.WELCOME:
            if self.role is Role.HOST:
                raise PacketError("unexpected message")
            body = wire.decode_json(reader)
            if not _valid_welcome(body):
                raise PacketError("bad json")
            self._welcome = body   # the latest: the lobby's seats as they fill
            self._heard(link, h)
            return
        if h.session != self.session_id or (self.role is Role.HOST and h.seat != link.seat):
            raise PacketError("wrong session")
        if not link.connected:
            if h.kind is Kind.BYE:
                return   # its goodbye, repeated
            if self.role is Role.HOST:
                raise PacketError("dropped peer")   # it must say HELLO again
            link.connected = True
        self._heard(link, h)
        if h.kind is Kind.READY:
            wire.decode_json(reader)
            if self.role is Role.HOST and not link.ready:
                link.ready = True   # joining a match under way: advance sends the state, once its rollback is done
        elif h.kind is Kind.START:
            body = wire.decode_json(reader)
            self._on_start(body)
        elif h.kind is Kind.INPUTS:
            self._on_inputs(link, wire.decode_inputs(reader, self._sizes_or_none(), len(self.seats)))
        elif h.kind is Kind.STATE:
            self._on_chunk(link, wire.decode_chunk(reader))
        elif h.kind is Kind.STATE_ACK:
            tick, received = wire.decode_chunk_ack(reader)
            if link.transfer is not None and tick == link.transfer.tick:
                link.transfer.acked.update(i for i in received if i < len(link.transfer.chunks))
                if len(link.transfer.acked) == len(link.transfer.chunks):
                    link.transfer = None
        elif h.kind is Kind.HASH:
            tick, digest = wire.decode_hash(reader)
            if self.sim is None:
                raise PacketError("unexpected message")
            ahead = tick - self.simulation.world.tick
            if tick <= 0 or tick % self.config.hash_every or ahead > HASHES_AHEAD * self.config.hash_every:
                raise PacketError("bad tick")   # not a hashed tick, or beyond any peer's reach: kept, it would pile up
            self._remote_hash[tick] = (digest.hex(), link)
            self._check_hash(tick)
        elif h.kind is Kind.DESYNC:
            tick = wire.decode_tick(reader)
            if self.sim is None or tick not in self._confirmed_hash:
                raise PacketError("bad tick")   # only a hash this peer sent can be found to differ
            self.desyncs += 1
            path = self._write_desync_snapshot(tick)
            ours = self._confirmed_hash[tick]
            raise SessionDesync(f"desync at tick {tick}: {link.name} found its state differs from this peer's "
                                f"({ours}); this peer's snapshot of tick {tick} is {path}, the other peer wrote its own")
        elif h.kind is Kind.BYE:
            self._drop(link, f"{link.name} left", goodbye=True)

    def _sizes_or_none(self) -> tuple[int, ...]:
        if self.sim is None:
            raise PacketError("unexpected message")
        return self._sizes

    def _heard(self, link: _Link, h: Header) -> None:
        now = self.clock()
        link.last_heard = now
        if h.sequence <= link.last_sequence and link.last_sequence - h.sequence < 1 << 31:
            return   # late or repeated: its inputs are used, not its clock
        link.last_sequence = h.sequence
        link.remote_tick, link.remote_tick_at = h.tick, now
        link.echo_ms, link.echo_at = h.sent_ms, now
        if h.echo_ms:
            rtt = ((self._ms() - h.echo_ms) & 0xFFFFFFFF) - h.held_ms
            if 0 <= rtt < 60_000:
                link.rtt_ms = rtt if np.isnan(link.rtt_ms) else 0.8 * link.rtt_ms + 0.2 * rtt

    def _on_start(self, body: dict[str, Any]) -> None:
        if self.role is Role.HOST or self.started and self._resume_at is None:
            return
        try:
            tick = int(body.get("tick", 0))
            chunks = int(body.get("state_chunks", 0))
            resume = int(body.get("resume", 0))
        except (TypeError, ValueError):
            raise PacketError("bad json") from None
        if chunks == 0:
            self.started = True
            return
        if self.started:
            return
        self._resume_at = (tick, resume)
        self._expected_chunks = chunks

    def _on_chunk(self, link: _Link, chunk: StateChunk) -> None:
        if self._resume_at is None or chunk.tick != self._resume_at[0] or self.started:
            if self.started:   # the host missed our acknowledgement
                self._send(link, wire.encode_chunk_ack(self._header(link, Kind.STATE_ACK), chunk.tick,
                                                       list(range(chunk.count))))
            return
        if chunk.count != self._expected_chunks:
            raise PacketError("bad chunk")
        self._incoming[chunk.index] = chunk.data
        self._send(link, wire.encode_chunk_ack(self._header(link, Kind.STATE_ACK), chunk.tick, sorted(self._incoming)))
        if len(self._incoming) == chunk.count:
            data = b"".join(self._incoming[i] for i in range(chunk.count))
            self._incoming.clear()
            tick, resume = self._resume_at
            self.simulation.load_state_bytes(data)   # checked as a snapshot file is; SnapshotError if not ours
            self.received = [tick - 1] * len(self.seats)
            for stream in self.stream:
                stream.clear()
            self.recorded = tick - 1
            self._ring.clear()
            if self.local_seat >= 0:
                self.own_from = resume
                link.acked[self.local_seat] = resume - 1
            self.started = True
            self._resume_at = None

    def _on_inputs(self, link: _Link, inputs: Inputs) -> None:
        if self.role is Role.HOST and not link.started and link.ready and link.transfer is None:
            link.started = True
        elif self.role is not Role.HOST:
            link.started = True
        for seat, tick in inputs.acks:
            if tick > link.acked.get(seat, -1):
                link.acked[seat] = tick
        for block in inputs.blocks:
            if not self._accepts(link, block.seat):
                raise PacketError("not its seat")
            for k, records in enumerate(block.ticks):
                tick = block.first + k
                if self.role is Role.HOST and tick < self.source_from[block.seat] or \
                        self.role is not Role.HOST and block.seat == self.local_seat and tick >= self.own_from:
                    continue   # ticks the host writes / ticks this peer writes
                if any(not self._seat_is(number, raw, block.seat) for number, raw in records):
                    raise PacketError("not its seat")
                self._store(block.seat, tick, records)

    def _accepts(self, link: _Link, seat: int) -> bool:
        return self.started and (seat == link.seat if self.role is Role.HOST else True)

    def _seat_is(self, number: int, raw: bytes, seat: int) -> bool:
        record = np.frombuffer(raw, self._dtypes[number]).reshape(())
        return int(record[self.seat_field]) == seat

    def _others_have(self, tick: int) -> bool:
        """Every connected peer has acknowledged every stream this peer sends it up to `tick`."""
        return all(link.acked.get(seat, -1) >= min(tick, self.received[seat])
                   for link in self.links.values() if link.connected for seat in self._streams_for(link))

    # -- the report ------------------------------------------------------------------------------
    def report(self) -> dict[str, Any]:
        """What `simulate --json` reports as `net`, and the HUD shows."""
        peers = []
        for k, seat in enumerate(self.seats):
            link = next((lk for lk in reversed(list(self.links.values())) if lk.seat == k), None)
            here = k == self.local_seat
            if self.role is not Role.HOST and not here:
                link = self._host_link()
            peers.append({"seat": k, "name": seat.name, "player": seat.player, "here": here,
                          "connected": here or (link is not None and link.connected),
                          "rtt_ms": None if here or link is None or np.isnan(link.rtt_ms) else round(link.rtt_ms, 1)})
        rtts = [float(link.rtt_ms) for link in self.links.values() if link.connected and not np.isnan(link.rtt_ms)]
        seconds = max((self.simulation.world.tick if self.sim else 0) * self.dt, self.dt)
        return {"role": self.role.value, "seat": self.local_seat, "peers": peers,
                "spectators": sum(1 for lk in self.links.values() if lk.seat < 0 and lk.connected)
                if self.role is Role.HOST else 0,
                "rtt": None if not rtts else round(float(np.mean(rtts)), 1), "rollbacks": self.rollbacks,
                "rollbacks_per_second": round(self.rollbacks / seconds, 2), "max_rollback": self.max_rollback,
                "resimulated": self.resimulated, "waits": self.waits, "resends": self.resends,
                "desyncs": self.desyncs, "confirmed_tick": self.confirmed,
                "bad_packets": dict(sorted(self.bad_packets.items())), "messages": list(self.messages)}


def _valid_welcome(body: dict[str, Any]) -> bool:
    try:
        seats = body["seats"]
        return (isinstance(body["session"], int) and isinstance(body["seat"], int) and isinstance(body["full"], bool)
                and isinstance(seats, list) and -1 <= body["seat"] < len(seats)
                and all(isinstance(s, list) and len(s) == 2 and isinstance(s[0], int) for s in seats))
    except (KeyError, TypeError):
        return False
