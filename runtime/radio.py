"""The team radio: a lossy, delaying, duplicating, reordering channel between robots.

The thesis' robots talk over a wireless network whose messages arrive 0.1-0.2 s later
(§8.1) or not at all (§5.4). :class:`Radio` models that per link (sender -> receiver):
each copy of a message draws its own fate (latency from a range, independent loss, an
occasional duplicate, an occasional extra delay that makes it overtake-able), on top of
three correlated failures: burst loss (a two-state Gilbert-Elliott channel), timed
partitions (robots in different groups cannot hear each other) and robots that crash
(stop deciding, sending and receiving) or go silent (keep deciding, transmit nothing).

The radio is payload-agnostic: it moves any object and counts messages and bytes per
robot, so broadcast intensity is a measured output (:meth:`Radio.stats`). It owns one
``numpy.random.Generator`` handed to it by its simulation; nothing here is global.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from typing import Any

import numpy as np

_EPS = 1e-9


@dataclass(frozen=True)
class BurstLoss:
    """A Gilbert-Elliott channel shared by the whole team.

    The channel is *good* or *bad*; it stays good for ``mean_good`` seconds and bad for
    ``mean_bad`` seconds on average (geometric sojourns, stepped once per tick). While
    bad, every copy is lost with probability ``loss`` (on top of the base loss).
    """

    mean_good: float = 10.0
    mean_bad: float = 1.0
    loss: float = 1.0


@dataclass(frozen=True)
class Partition:
    """From ``start`` to ``end`` (seconds), robots in different ``groups`` cannot hear
    each other. A robot named in no group is alone in its own group."""

    start: float
    end: float
    groups: tuple[tuple[str, ...], ...]

    def splits(self, a: str, b: str, now: float) -> bool:
        if not (self.start <= now < self.end):
            return False
        ga = next((i for i, g in enumerate(self.groups) if a in g), ("alone", a))
        gb = next((i for i, g in enumerate(self.groups) if b in g), ("alone", b))
        return ga != gb


@dataclass(frozen=True)
class Crash:
    """Robot ``robot`` fails at ``at`` until ``until`` (None: for good).

    By default a crash: the robot stops deciding, sending and receiving (the engine
    terminates its primitive). ``silent=True``: it goes on deciding but its transmitter
    is dead (everything it sends is lost); it still receives. ``deaf=True``: it goes on
    deciding and sending but hears nothing (a one-way link failure).
    """

    robot: str
    at: float
    until: float | None = None
    silent: bool = False
    deaf: bool = False

    @property
    def crash(self) -> bool:
        return not (self.silent or self.deaf)

    def active(self, now: float) -> bool:
        return self.at <= now + _EPS and (self.until is None or now + _EPS < self.until)


@dataclass(frozen=True)
class RadioConfig:
    """Channel parameters. Probabilities are per copy (per sender -> receiver link).

    ``latency`` is drawn uniformly from the range (default 0.1-0.2 s, §8.1).
    ``reorder`` is the probability that a copy is held back a further
    ``reorder_delay`` (uniform range), so later messages overtake it.
    """

    latency: tuple[float, float] = (0.1, 0.2)
    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    reorder_delay: tuple[float, float] = (0.2, 0.6)
    burst: BurstLoss | None = None
    partitions: tuple[Partition, ...] = ()
    crashes: tuple[Crash, ...] = ()

    def __post_init__(self) -> None:
        lo, hi = self.latency
        if lo < 0 or hi < lo:
            raise ValueError(f"latency range must satisfy 0 <= lo <= hi, got {self.latency}")
        for name in ("loss", "duplicate", "reorder"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{name} must be a probability in [0, 1], got {p}")


@dataclass
class LinkCounts:
    """Cumulative counts for one robot. ``sent``/``sent_bytes`` count transmissions
    (a broadcast is one); ``lost`` counts copies of its transmissions that never
    arrived; ``delivered``/``received_bytes`` count copies it received."""

    sent: int = 0
    sent_bytes: int = 0
    lost: int = 0
    delivered: int = 0
    received_bytes: int = 0
    duplicated: int = 0

    def per_second(self, duration: float) -> dict[str, float]:
        d = duration if duration > 0 else float("nan")
        return {
            "messages_per_s": self.sent / d,
            "bytes_per_s": self.sent_bytes / d,
            "lost_per_s": self.lost / d,
            "delivered_per_s": self.delivered / d,
        }


@dataclass
class _Uniforms:
    """Buffered uniform draws: one numpy call per 256 numbers instead of per draw
    (small, so that refilling never shows as a memory peak)."""

    rng: np.random.Generator
    buf: list[float] = field(default_factory=list)
    i: int = 0

    def next(self) -> float:
        if self.i >= len(self.buf):
            self.buf = []
            self.buf = self.rng.random(256).tolist()
            self.i = 0
        u = self.buf[self.i]
        self.i += 1
        return u


class Radio:
    """One team radio. Per tick: :meth:`begin_tick`, then per robot :meth:`deliver` and
    :meth:`send`, then :meth:`flush` (so nothing sent in a tick arrives in that tick).

    ``teams`` maps robot id -> team; a broadcast (``to=None``) reaches every other robot
    of the sender's team; an addressed message reaches ``to`` only.
    """

    def __init__(self, config: RadioConfig, teams: dict[str, str], rng: np.random.Generator):
        self.config = config
        self._ids = tuple(teams)
        named = {c.robot for c in config.crashes} | {
            r for p in config.partitions for g in p.groups for r in g
        }
        unknown = sorted(named - set(self._ids))
        if unknown:
            raise ValueError(f"radio faults name robots that are not in the run: {unknown}")
        self._mates = {
            r: tuple(o for o in self._ids if o != r and teams[o] == teams[r]) for r in self._ids
        }
        self._u = _Uniforms(rng)
        self._outbox: list[tuple[str, str | None, Any, int]] = []
        self._inbox: dict[str, list[tuple[float, int, Any, int]]] = {r: [] for r in self._ids}
        self._order = 0
        self._bad = False
        self.counts: dict[str, LinkCounts] = {r: LinkCounts() for r in self._ids}
        # per-tick deltas, reset by begin_tick: robot -> [sent, lost, delivered]
        self.tick_counts: dict[str, list[int]] = {r: [0, 0, 0] for r in self._ids}
        self._crashes = {r: tuple(c for c in config.crashes if c.robot == r) for r in self._ids}
        self._down: dict[str, bool] = dict.fromkeys(self._ids, False)
        self._silent: dict[str, bool] = dict.fromkeys(self._ids, False)
        self._deaf: dict[str, bool] = dict.fromkeys(self._ids, False)
        self._lo, self._hi = config.latency
        self._faulty = bool(
            config.loss or config.duplicate or config.reorder or config.burst or config.partitions
        )

    # ------------------------------------------------------------------ tick phases

    def begin_tick(self, now: float, dt: float) -> None:
        """Step the burst channel and the crash schedule; reset per-tick counts."""
        for c in self.tick_counts.values():
            c[0] = c[1] = c[2] = 0
        b = self.config.burst
        if b is not None:
            u = self._u.next()
            if self._bad:
                self._bad = u >= dt / max(b.mean_bad, _EPS)
            else:
                self._bad = u < dt / max(b.mean_good, _EPS)
        if self.config.crashes:
            for r, cs in self._crashes.items():
                live = [c for c in cs if c.active(now)]
                self._down[r] = any(c.crash for c in live)
                self._silent[r] = any(c.silent for c in live)
                self._deaf[r] = any(c.deaf for c in live)

    def is_down(self, robot: str) -> bool:
        """True while ``robot`` is crashed (it must not decide)."""
        return self._down[robot]

    def send(self, sender: str, to: str | None, payload: Any, nbytes: int) -> None:
        """Queue ``payload`` from ``sender`` (to one robot, or broadcast if None)."""
        self._outbox.append((sender, to, payload, nbytes))

    def deliver(self, receiver: str, now: float) -> list[Any]:
        """Pop and return the payloads due for ``receiver`` at or before ``now``, in
        arrival order. A crashed or deaf receiver loses them."""
        box = self._inbox[receiver]
        if not box or box[0][0] > now + _EPS:
            return []
        out = []
        down = self._down[receiver] or self._deaf[receiver]
        tc = self.tick_counts
        while box and box[0][0] <= now + _EPS:
            _, _, payload, nbytes = heapq.heappop(box)
            sender = payload.sender
            if down:
                self.counts[sender].lost += 1
                tc[sender][1] += 1
                continue
            out.append(payload)
            cnt = self.counts[receiver]
            cnt.delivered += 1
            cnt.received_bytes += nbytes
            tc[receiver][2] += 1
        return out

    def flush(self, now: float) -> None:
        """Put every message sent this tick on the air, drawing each copy's fate."""
        if not self._outbox:
            return
        tc = self.tick_counts
        inbox = self._inbox
        arrivals = self.arrivals
        for sender, to, payload, nbytes in self._outbox:
            cnt = self.counts[sender]
            cnt.sent += 1
            cnt.sent_bytes += nbytes
            tc[sender][0] += 1
            targets = self._mates[sender] if to is None else (to,)
            dead = self._down[sender] or self._silent[sender]
            for dst in targets:
                if dst not in inbox:
                    continue
                dues = () if dead else arrivals(sender, dst, payload, now)
                if not dues:
                    cnt.lost += 1
                    tc[sender][1] += 1
                    continue
                if len(dues) > 1:
                    cnt.duplicated += len(dues) - 1
                for due in dues:
                    self._order += 1
                    heapq.heappush(inbox[dst], (due, self._order, payload, nbytes))
        self._outbox.clear()

    def arrivals(self, sender: str, dst: str, payload: Any, now: float) -> tuple[float, ...]:
        """When the copies of ``payload`` sent by ``sender`` at ``now`` reach ``dst``
        (empty: lost). The configured random channel; override it to script one (a
        replay of a verifier counterexample). Crashed and silent senders never get here."""
        cfg = self.config
        u = self._u.next
        if self._faulty and self._lost(sender, dst, now, u):
            return ()
        copies = 2 if cfg.duplicate and u() < cfg.duplicate else 1
        lo, span = self._lo, self._hi - self._lo
        out = []
        for _ in range(copies):
            due = now + lo + span * u() if span else now + lo
            if cfg.reorder and u() < cfg.reorder:
                rlo, rhi = cfg.reorder_delay
                due += rlo + (rhi - rlo) * u()
            out.append(due)
        return tuple(out)

    def _lost(self, a: str, b: str, now: float, u) -> bool:
        cfg = self.config
        if cfg.partitions and any(p.splits(a, b, now) for p in cfg.partitions):
            return True
        if self._bad and u() < cfg.burst.loss:  # type: ignore[union-attr]
            return True
        return bool(cfg.loss) and u() < cfg.loss

    # ------------------------------------------------------------------ measures

    def in_flight(self) -> int:
        """Copies on the air (bounded: memory stays flat however long the run)."""
        return sum(len(b) for b in self._inbox.values())

    def stats(self, duration: float) -> dict[str, dict[str, float]]:
        """Per robot: cumulative counts and rates per second over ``duration``."""
        out: dict[str, dict[str, float]] = {}
        for r, c in self.counts.items():
            d: dict[str, float] = {
                "sent": c.sent,
                "sent_bytes": c.sent_bytes,
                "lost": c.lost,
                "delivered": c.delivered,
                "received_bytes": c.received_bytes,
                "duplicated": c.duplicated,
            }
            d.update(c.per_second(duration))
            out[r] = d
        return out
