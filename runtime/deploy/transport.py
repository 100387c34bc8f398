"""How frames travel between robot processes: a small :class:`Transport` interface.

* :class:`LocalHub` / :class:`LocalTransport`: in one process (tests, a team of
  threads); frames are copied through a shared hub.
* :class:`ZenohTransport`: Eclipse Zenoh in peer mode (``eclipse-zenoh``), multicast
  scouting off, explicit ``listen``/``connect`` endpoints; each frame is one sample on
  ``relbeh/<team>/<channel>/<sender>`` (``channel``: ``radio`` for broadcasts,
  ``to/<robot>`` addressed).

The OS offers no loss injection on localhost, so :class:`Faults` does it at the
receiver, per copy and per link as the simulated radio does (:class:`runtime.radio.RadioConfig`:
``loss``, ``duplicate``, ``latency``, ``reorder``): each arriving copy is dropped,
doubled or held back before the robot sees it. Receive queues are bounded (the oldest
frame goes first, counted), so a flood cannot grow memory or stall a robot.
"""

from __future__ import annotations

import heapq
import json
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from runtime.radio import RadioConfig

MAX_QUEUE = 4096  # frames waiting per receiver


class Transport(Protocol):
    """Frames out and in. ``send(frame, to)`` (``to`` None: the whole team);
    ``receive(now)`` returns ``(sender, frame)`` pairs due at wall time ``now``."""

    name: str

    def send(self, frame: bytes, to: str | None = None) -> None: ...

    def receive(self, now: float) -> list[tuple[str, bytes]]: ...

    def close(self) -> None: ...


class Faults:
    """Receive-side loss, duplication and delay per copy, drawn from ``rng``.

    ``extra`` is the injected delay range (the radio's ``latency``; on localhost the
    network adds well under a millisecond)."""

    def __init__(self, config: RadioConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        self._held: list[tuple[float, int, str, bytes]] = []
        self._n = 0
        self.lost = 0
        self.duplicated = 0
        self._run: dict[str, int] = {}
        #: per sender, the longest run of consecutive copies lost (what `relbeh check -L`
        #: bounds)
        self.max_run: dict[str, int] = {}

    def admit(self, sender: str, frame: bytes, now: float) -> None:
        cfg, u = self.config, self.rng.random
        if cfg.loss and u() < cfg.loss:
            self.lost += 1
            run = self._run[sender] = self._run.get(sender, 0) + 1
            self.max_run[sender] = max(self.max_run.get(sender, 0), run)
            return
        self._run[sender] = 0
        copies = 2 if cfg.duplicate and u() < cfg.duplicate else 1
        self.duplicated += copies - 1
        lo, hi = cfg.latency
        for _ in range(copies):
            due = now + lo + (hi - lo) * u()
            if cfg.reorder and u() < cfg.reorder:
                rlo, rhi = cfg.reorder_delay
                due += rlo + (rhi - rlo) * u()
            self._n += 1
            heapq.heappush(self._held, (due, self._n, sender, frame))
        if len(self._held) > MAX_QUEUE:  # bounded: the latest-due copy goes
            self._held.remove(max(self._held))
            heapq.heapify(self._held)
            self.lost += 1

    def due(self, now: float) -> list[tuple[str, bytes]]:
        out = []
        held = self._held
        while held and held[0][0] <= now:
            _, _, sender, frame = heapq.heappop(held)
            out.append((sender, frame))
        return out


class _Inbox:
    """A bounded, thread-safe queue of (sender, frame, arrival)."""

    def __init__(self, clock: Callable[[], float]) -> None:
        self._q: deque[tuple[str, bytes, float]] = deque()
        self._lock = threading.Lock()
        self.clock = clock
        self.overflow = 0

    def put(self, sender: str, frame: bytes) -> None:
        with self._lock:
            if len(self._q) >= MAX_QUEUE:
                self._q.popleft()
                self.overflow += 1
            self._q.append((sender, frame, self.clock()))

    def drain(self) -> list[tuple[str, bytes, float]]:
        with self._lock:
            out = list(self._q)
            self._q.clear()
        return out


class _Receiving:
    """Receive side shared by the transports: the inbox, then the injected faults."""

    def __init__(self, faults: Faults | None, clock: Callable[[], float]) -> None:
        self.inbox = _Inbox(clock)
        self.faults = faults

    def receive(self, now: float) -> list[tuple[str, bytes]]:
        got = self.inbox.drain()
        if self.faults is None:
            return [(s, f) for s, f, _ in got]
        direct = []
        for s, f, at in got:
            if s == "world":  # the robot's body, not its radio: no radio faults
                direct.append((s, f))
            else:
                self.faults.admit(s, f, at)
        return direct + self.faults.due(now)


class LocalHub:
    """The in-process medium: every :class:`LocalTransport` attached to it."""

    def __init__(self) -> None:
        self.members: dict[str, LocalTransport] = {}

    def attach(self, t: LocalTransport) -> None:
        self.members[t.name] = t


class LocalTransport(_Receiving):
    """A robot's transport over a :class:`LocalHub` (one process)."""

    def __init__(
        self,
        hub: LocalHub,
        name: str,
        faults: Faults | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        super().__init__(faults, clock)
        self.hub, self.name = hub, name
        hub.attach(self)

    def send(self, frame: bytes, to: str | None = None) -> None:
        for n, t in list(self.hub.members.items()):
            if n != self.name and (to is None or n == to):
                t.inbox.put(self.name, bytes(frame))

    def close(self) -> None:
        self.hub.members.pop(self.name, None)


def zenoh_config(listen: list[str], connect: list[str]) -> str:
    """The JSON5 config of a peer on explicit endpoints with multicast scouting off."""
    return json.dumps(
        {
            "mode": "peer",
            "listen": {"endpoints": list(listen)},
            "connect": {"endpoints": list(connect)},
            "scouting": {"multicast": {"enabled": False}},
        }
    )


class ZenohTransport(_Receiving):
    """A robot's (or the world's) Zenoh peer for its team.

    ``listen``/``connect``: Zenoh endpoints such as ``tcp/127.0.0.1:7447``."""

    def __init__(
        self,
        team: str,
        name: str,
        listen: list[str],
        connect: list[str],
        faults: Faults | None = None,
        clock: Callable[[], float] = time.monotonic,
        open_session: Callable[[Any], Any] | None = None,
    ) -> None:
        import zenoh

        super().__init__(faults, clock)
        self.team, self.name = team, name
        self._session = (open_session or zenoh.open)(
            zenoh.Config.from_json5(zenoh_config(listen, connect))
        )
        base = f"relbeh/{team}"
        self._base = base
        self._pubs: dict[str, Any] = {}
        self._subs = [
            self._session.declare_subscriber(f"{base}/radio/*", self._on_sample),
            self._session.declare_subscriber(f"{base}/to/{name}/*", self._on_sample),
        ]

    def _on_sample(self, sample: Any) -> None:
        sender = str(sample.key_expr).rsplit("/", 1)[-1]
        if sender == self.name:
            return  # our own broadcast
        try:
            frame = sample.payload.to_bytes()
        except Exception:  # a payload zenoh cannot give as bytes: nothing to verify
            return
        self.inbox.put(sender, frame)

    def _pub(self, channel: str) -> Any:
        p = self._pubs.get(channel)
        if p is None:
            p = self._pubs[channel] = self._session.declare_publisher(
                f"{self._base}/{channel}/{self.name}"
            )
        return p

    def send(self, frame: bytes, to: str | None = None) -> None:
        self._pub("radio" if to is None else f"to/{to}").put(frame)

    def send_as(self, sender: str, frame: bytes, to: str | None = None) -> None:
        """Put ``frame`` on the air under another sender's name (the fuzzing tests)."""
        channel = "radio" if to is None else f"to/{to}"
        self._session.put(f"{self._base}/{channel}/{sender}", frame)

    def close(self) -> None:
        for s in self._subs:
            s.undeclare()
        self._session.close()
