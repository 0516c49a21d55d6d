"""A non-blocking UDP socket for a session: at most `limit` datagrams read per poll, so a
flood delays nothing but itself; a send that fails (the peer's port closed) is counted."""

from __future__ import annotations

import socket

from engine.ecs.errors import EngineError
from engine.net.protocol import MAX_DATAGRAM

Address = tuple[str, int]


class NetError(EngineError):
    """A session cannot start or go on (no answer, refused, the port taken): its message says why."""


class Endpoint:
    def __init__(self, bind: Address):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind(bind)
        except OSError as exc:
            self.sock.close()
            raise NetError(f"cannot listen on UDP {bind[0] or '*'}:{bind[1]} ({exc.strerror})") from None
        self.sock.setblocking(False)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.send_errors = 0

    @property
    def address(self) -> Address:
        host, port = self.sock.getsockname()[:2]
        return host, port

    def receive(self, limit: int) -> list[tuple[bytes, Address]]:
        out = []
        for _ in range(limit):
            try:
                data, addr = self.sock.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:   # an ICMP port-unreachable from an earlier send, on Linux
                self.send_errors += 1
                continue
            out.append((data, (addr[0], addr[1])))
        return out

    def send(self, data: bytes, to: Address) -> None:
        try:
            self.sock.sendto(data, to)
        except OSError:
            self.send_errors += 1

    def close(self) -> None:
        self.sock.close()


def resolve(host: str, port: int) -> Address:
    """HOST:PORT as the address datagrams go to (a name looked up once)."""
    try:
        return socket.gethostbyname(host), port
    except OSError:
        raise NetError(f"--net: cannot resolve host {host!r}") from None
