"""A UDP proxy for the network tests: every datagram between the peers in front of it and
the one behind it is delayed (mean `delay` seconds, uniform `jitter` either side: later
datagrams overtake earlier ones), and a fraction `loss` is dropped (all of them during a
`blackout`). Its random draws come
from `seed`, so a run's losses are the same every time it is given the same datagrams.

    with UdpProxy(target=("127.0.0.1", host_port), delay=0.05, jitter=0.02, loss=0.05) as proxy:
        ... peers join 127.0.0.1:proxy.port ...
"""

from __future__ import annotations

import heapq
import random
import select
import socket
import threading
import time


class UdpProxy:
    def __init__(self, target: tuple[str, int], delay: float, jitter: float, loss: float, seed: int = 0):
        self.target, self.delay, self.jitter, self.loss = target, delay, jitter, loss
        self.random = random.Random(seed)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.port = self.front.getsockname()[1]
        self._upstream: dict[tuple[str, int], socket.socket] = {}   # a client's own socket to the target
        self._client_of: dict[socket.socket, tuple[str, int]] = {}
        self._due: list[tuple[float, int, socket.socket, bytes, tuple[str, int]]] = []
        self._count = 0
        self.forwarded = self.dropped = 0
        self._dark_until = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> UdpProxy:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(5)
        for s in [self.front, *self._upstream.values()]:
            s.close()

    def blackout(self, seconds: float) -> None:
        """From now on, for `seconds`, every datagram is lost (a cable pulled and put back)."""
        self._dark_until = time.monotonic() + seconds

    def _later(self, out: socket.socket, data: bytes, to: tuple[str, int]) -> None:
        if self.random.random() < self.loss or time.monotonic() < self._dark_until:
            self.dropped += 1
            return
        at = time.monotonic() + max(0.0, self.delay + self.random.uniform(-self.jitter, self.jitter))
        self._count += 1
        heapq.heappush(self._due, (at, self._count, out, data, to))

    def _run(self) -> None:
        while not self._stop.is_set():
            wait = 0.005 if not self._due else max(0.0, min(0.005, self._due[0][0] - time.monotonic()))
            readable, _, _ = select.select([self.front, *self._upstream.values()], [], [], wait)
            for s in readable:
                try:
                    data, addr = s.recvfrom(65535)
                except OSError:
                    continue
                if s is self.front:
                    up = self._upstream.get(addr)
                    if up is None:
                        up = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                        up.bind(("127.0.0.1", 0))
                        self._upstream[addr] = up
                        self._client_of[up] = addr
                    self._later(up, data, self.target)
                else:
                    self._later(self.front, data, self._client_of[s])
            now = time.monotonic()
            while self._due and self._due[0][0] <= now:
                _, _, out, data, to = heapq.heappop(self._due)
                try:
                    out.sendto(data, to)
                    self.forwarded += 1
                except OSError:
                    pass
