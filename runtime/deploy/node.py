"""One robot's decision layers on the wall clock, and the world they act in, over a
:class:`~runtime.deploy.transport.Transport`.

* :class:`RobotNode`: one robot, its own process. Its engine is an ordinary
  :class:`~runtime.engine.Simulation` of that one robot whose radio is a
  :class:`NetRadio` (frames through the transport, authenticated by
  :mod:`runtime.deploy.wire`) and whose world is a :class:`RemoteWorld` (what the world
  process last said it senses; primitives run there). Tick ``k`` runs at wall time
  ``epoch + k * period``; a late tick is run late, a missed one is skipped (counted).
* :class:`WorldServer`: the world (scripted, a plug-in's, the field) in its own process
  on the same tick grid: each tick it observes for every robot, updates the primitive the
  robot last commanded, sends each robot what it senses and its primitive's status, and
  advances.

Clocks: every robot's ``now`` is ``wall - epoch`` (the epoch given by whoever starts
the team); message stamps are the sender's ``now``, so robots on one host share a clock
and robots on several need their wall clocks synchronised (docs/deploy.md, "Clocks").
"""

from __future__ import annotations

import contextlib
import math
import time
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from relbeh_dsl import ir
from relbeh_dsl.ir_common import node_data
from runtime.blackboard import Blackboard
from runtime.deploy.transport import Transport
from runtime.deploy.wire import KIND_CMD, KIND_OBS, Codec, Verifier, WireError
from runtime.engine import RobotSpec, RuleBook, Simulation
from runtime.radio import LinkCounts, RadioConfig
from runtime.trace import TickRecord
from runtime.world import Status

WORLD = "world"  # the world process's name on the transport
KEYFRAME = 10  # ticks between full copies of a robot's own blackboard to its world
MAX_STATE_KEYS = 512  # entries of a robot's blackboard its world takes per frame
MAX_CMDS = 16  # primitive commands its world takes per frame


def _tupled(v: Any) -> Any:
    """JSON lists back to the tuples the engine and worlds use for points."""
    if isinstance(v, list):
        return tuple(_tupled(x) for x in v)
    if isinstance(v, dict):
        return {str(k): _tupled(x) for k, x in v.items()}
    return v


def _jsonable(v: Any) -> Any:
    if isinstance(v, (tuple, list)):
        return [_jsonable(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return str(v)


# --------------------------------------------------------------------------- robot side


class NetRadio:
    """The engine's radio for one robot process: what the engine sends goes out as
    frames; what arrived (verified) is delivered at the next tick. Duck-types
    :class:`runtime.radio.Radio` for :class:`~runtime.engine.Simulation`."""

    def __init__(self, robot: str, transport: Transport, codec: Codec) -> None:
        self.robot = robot
        self.transport = transport
        self.codec = codec
        self.config = RadioConfig()
        self.counts = {robot: LinkCounts()}
        self.tick_counts = {robot: [0, 0, 0]}
        self._pending: list[Any] = []
        self.unsendable = 0

    def begin_tick(self, now: float, dt: float) -> None:
        c = self.tick_counts[self.robot]
        c[0] = c[1] = c[2] = 0

    def is_down(self, robot: str) -> bool:
        return False

    def offer(self, msg: Any, nbytes: int) -> None:
        """A verified message for the engine (from :meth:`RobotNode.pump`)."""
        self._pending.append(msg)
        c = self.counts[self.robot]
        c.delivered += 1
        c.received_bytes += nbytes
        self.tick_counts[self.robot][2] += 1

    def deliver(self, robot: str, now: float) -> list[Any]:
        out, self._pending = self._pending, []
        return out

    def send(self, sender: str, to: str | None, payload: Any, nbytes: int) -> None:
        try:
            frame = self.codec.encode(payload)
        except ValueError:
            self.unsendable += 1
            return
        self.transport.send(frame, to)
        c = self.counts[sender]
        c.sent += 1
        c.sent_bytes += len(frame)
        self.tick_counts[sender][0] += 1

    def flush(self, now: float) -> None:
        pass

    def stats(self, duration: float) -> dict[str, dict[str, float]]:
        c = self.counts[self.robot]
        d: dict[str, float] = {
            "sent": c.sent,
            "sent_bytes": c.sent_bytes,
            "lost": c.lost,
            "delivered": c.delivered,
            "received_bytes": c.received_bytes,
            "duplicated": c.duplicated,
        }
        d.update(c.per_second(duration))
        return {self.robot: d}


class RemotePrimitive:
    """A primitive running in the world process: started and stopped by commands; its
    status is what the world last reported for this start (``seq``)."""

    def __init__(self, world: RemoteWorld, call: ir.PrimitiveCall) -> None:
        self.world, self.call, self.name = world, call, call.name
        self.seq = 0

    def initialise(self) -> None:
        # node_data, not model_dump: the call may be the plain IR (relbeh run's)
        self.seq = self.world.command({"call": node_data(self.call)})

    def update(self, now: float) -> Status:
        return self.world.status_of(self.seq)

    def terminate(self, status: Status) -> None:
        self.world.command({"stop": self.seq})


class RemoteWorld:
    """The robot side of a world in another process (the World protocol for one robot).

    What the world says the robot senses is written into the robot's blackboard with
    the world's stamps, and only when it changed (so a global variable the world
    writes, such as the field's ``team.pose``, goes on the radio as often as the world
    writes it, not every tick). Commands to the world are collected during a tick and
    sent after it (:meth:`RobotNode.step`), in one frame with the robot's half of the
    blackboard (:meth:`state_delta`)."""

    def __init__(self, robot: str, player_role: str) -> None:
        self.robot_ids: tuple[str, ...] = (robot,)
        self._role = player_role
        self.values: dict[str, Any] = {}
        self.stamps: dict[str, float] = {}
        self.t = 0.0
        #: every key the world has ever written: the rest of the blackboard is the
        #: robot's own (its commitment, partners, team mates' variables)
        self.sensed: set[str] = set()
        self.heuristics: dict[str, Any] = {}
        self.natives: dict[str, bool] = {}
        self.pending: list[dict] = []
        self._sent: dict[str, tuple[Any, float]] = {}
        self._seq = 0
        self._status: tuple[int, Status] = (0, Status.RUNNING)
        self.last_obs = -math.inf

    def command(self, body: dict) -> int:
        if "call" in body:
            self._seq += 1
            body = {**body, "seq": self._seq}
        self.pending.append(body)
        return self._seq

    def status_of(self, seq: int) -> Status:
        s, st = self._status
        return st if s == seq else Status.RUNNING

    def on_obs(self, obj: dict[str, Any], now: float) -> None:
        """What the world says this robot senses (a verified frame, still checked)."""
        values = obj.get("values")
        if isinstance(values, dict):
            self.values = {str(k): _tupled(v) for k, v in values.items()}
            self.sensed.update(self.values)
            t = obj.get("t")
            self.t = float(t) if isinstance(t, (int, float)) and math.isfinite(t) else now
            st = obj.get("stamps")
            self.stamps = (
                {
                    str(k): float(v)
                    for k, v in st.items()
                    if isinstance(v, (int, float)) and math.isfinite(v)
                }
                if isinstance(st, dict)
                else {}
            )
        h = obj.get("heuristics")
        if isinstance(h, dict):
            self.heuristics = {str(k): _tupled(v) for k, v in h.items()}
        n = obj.get("natives")
        if isinstance(n, dict):
            self.natives = {str(k): bool(v) for k, v in n.items()}
        seq, status = obj.get("seq"), obj.get("status")
        if isinstance(seq, int) and status in ("running", "success", "failure"):
            self._status = (seq, Status(status))
        self.last_obs = now

    def state_delta(self, blackboard: Blackboard, full: bool) -> dict[str, list]:
        """The robot's own blackboard entries (not the world's) that changed since the
        last call, or all of them when ``full``: ``{key: [value, stamp]}``."""
        out: dict[str, list] = {}
        sent, sensed = self._sent, self.sensed
        for k, e in blackboard._data.items():
            if k in sensed or (not full and sent.get(k) == e):
                continue
            sent[k] = e
            out[k] = [_jsonable(e[0]), e[1]]
        return out

    # the World protocol
    def player_role(self, robot: str) -> str:
        return self._role

    def observe(self, robot: str, blackboard: Blackboard, now: float) -> None:
        data, stamps, t = blackboard._data, self.stamps, self.t
        for k, v in self.values.items():
            s = stamps.get(k, t)
            old = data.get(k)
            if old is None or old[1] != s or old[0] != v:
                blackboard.set(k, v, s)

    def make_primitive(self, robot: str, call: ir.PrimitiveCall, blackboard: Blackboard) -> Any:
        return RemotePrimitive(self, call)

    def heuristic(self, robot: str, name: str, blackboard: Blackboard) -> Any:
        return self.heuristics.get(name)

    def predicate(self, robot: str, name: str, args: tuple, blackboard: Blackboard) -> bool:
        return self.natives.get(name, False)

    def advance(self, dt: float) -> None:
        pass


@dataclass
class TickTimes:
    """How the node kept its ticks: lateness per tick (s), ticks skipped."""

    lateness: list[float] = field(default_factory=list)
    skipped: int = 0
    LIMIT = 100_000

    def add(self, late: float) -> None:
        if len(self.lateness) < self.LIMIT:
            self.lateness.append(late)


class RobotNode:
    """One robot of a team, in this process, on the wall clock."""

    def __init__(
        self,
        spec: RobotSpec,
        transport: Transport,
        codec: Codec,
        verifier: Verifier,
        period: float,
        epoch: float,
        *,
        clock: Callable[[], float] = time.time,
        sleep: Callable[[float], None] = time.sleep,
        rulebook: RuleBook | None = None,
    ) -> None:
        self.id = spec.id
        self.transport, self.codec, self.verifier = transport, codec, verifier
        self.period, self.epoch = float(period), float(epoch)
        self.clock, self.sleep = clock, sleep
        self.world = RemoteWorld(spec.id, spec.player_role)
        self.sim = Simulation(self.world, [spec], None, 0, self.period, rulebook=rulebook)
        self.radio = NetRadio(spec.id, transport, codec)
        self.sim.radio = self.radio  # type: ignore[assignment]
        self.times = TickTimes()
        # the first tick sends all; then every KEYFRAME ticks, the robots of a team at
        # different ticks (by name), so their full frames do not all go at once
        self._ticks = 0
        self._key_phase = zlib.crc32(spec.id.encode()) % KEYFRAME
        self.dropped = verifier.dropped
        #: called with every frame's message as it is accepted (latency measures)
        self.on_message: Callable[[Any, float], None] | None = None

    def _to_world(self) -> None:
        """After a tick: the commands of the tick and what changed of the robot's own
        blackboard (all of it every :data:`KEYFRAME` ticks), in one frame."""
        w = self.world
        full = self._ticks == 0 or self._ticks % KEYFRAME == self._key_phase
        self._ticks += 1
        state = w.state_delta(self.sim.blackboard(self.id), full)
        if not state and not w.pending:
            return
        body: dict[str, Any] = {"state": state}
        if w.pending:
            body["cmds"], w.pending = w.pending, []
        try:
            self.transport.send(self.codec.encode((KIND_CMD, body)), WORLD)
        except ValueError:
            self.radio.unsendable += 1

    def pump(self) -> None:
        """Take every frame that has arrived: verified messages to the engine or the
        world proxy; anything else is dropped and counted, never raised."""
        now = self.clock()
        for sender, frame in self.transport.receive(now):
            try:
                msg = self.verifier.open(frame, sender)
            except WireError:
                continue
            if isinstance(msg, dict):
                if sender == WORLD:
                    self.world.on_obs(msg, now - self.epoch)
                continue
            if sender == WORLD:
                continue
            if self.on_message is not None:
                self.on_message(msg, now)
            self.radio.offer(msg, len(frame))

    def tick_due(self) -> int:
        return max(0, math.floor((self.clock() - self.epoch) / self.period + 1e-9))

    def step(self) -> TickRecord:
        """Run the tick that is due now (the engine's clock set to it)."""
        k = max(self.tick_due(), self.sim._k)
        if self.sim.summary.ticks and k > self.sim._k:
            self.times.skipped += k - self.sim._k
        self.sim.align(k)
        self.times.add(self.clock() - (self.epoch + k * self.period))  # how late it starts
        self.pump()
        rec = self.sim.step()
        self._to_world()
        return rec

    def wait_next(self) -> None:
        """Sleep until the next tick is due (pumping nothing: frames wait in the inbox)."""
        nxt = self.epoch + self.sim._k * self.period
        d = nxt - self.clock()
        if d > 0:
            self.sleep(d)

    def run(
        self,
        until: float,
        sink: Callable[[TickRecord], Any] | None = None,
        stop: Callable[[TickRecord], bool] | None = None,
        running: Callable[[], bool] = lambda: True,
    ) -> None:
        """Tick until team time ``until``, ``stop(record)``, or ``running()`` is false."""
        while running():
            self.wait_next()
            if self.clock() - self.epoch >= until:
                break
            rec = self.step()
            if sink is not None:
                sink(rec)
            if stop is not None and stop(rec):
                break


# --------------------------------------------------------------------------- world side


class WorldServer:
    """A world in its own process, serving the robots of a team over a transport.

    Each robot's blackboard here is the world's half of it: what the world writes
    (sensing), plus the robot's own entries as the robot last sent them (its current
    commitment and partners, its team mates' variables; :meth:`RemoteWorld.state_delta`),
    so a world whose heuristics or primitives read those (the field's pass heuristics
    read the commitment partner) sees them as it would in one process, one tick late.

    ``lead``: the world steps that many seconds before the team's tick instants (half a
    period in ``relbeh team``; :meth:`tick`), so a robot's tick ``k`` finds the world's
    observation of tick ``k`` waiting and the world's next step finds the robot's
    commands of tick ``k``: a fixed pipeline rather than a race between processes."""

    def __init__(
        self,
        world: Any,
        transport: Transport,
        codec: Codec,
        verifier: Verifier,
        period: float,
        epoch: float,
        *,
        heuristics: Sequence[str] = (),
        natives: Sequence[str] = (),
        clock: Callable[[], float] = time.time,
        sleep: Callable[[float], None] = time.sleep,
        lead: float = 0.0,
    ) -> None:
        self.world = world
        self.transport, self.codec, self.verifier = transport, codec, verifier
        self.period, self.epoch = float(period), float(epoch) - float(lead)
        self.clock, self.sleep = clock, sleep
        self.heuristic_names, self.native_names = tuple(heuristics), tuple(natives)
        self.bb = {r: Blackboard(r) for r in world.robot_ids}
        #: per robot, the keys of its blackboard that the robot sent (not the world's)
        self.mirrored: dict[str, set[str]] = {r: set() for r in world.robot_ids}
        self.prims: dict[str, tuple[int, Any, Status]] = {}
        self.k = 0
        self.bad_commands = 0
        #: world ticks run late (their lateness) and ticks skipped to catch up
        self.times = TickTimes()
        #: called with the tick's time after each tick is sensed (a log of the world's
        #: half of the blackboards: relbeh_cli/mcaplog/team.py)
        self.on_sensed: Callable[[float], None] | None = None

    def _commands(self, now: float) -> None:
        for sender, frame in self.transport.receive(self.clock()):
            if sender not in self.bb:
                continue
            try:
                msg = self.verifier.open(frame, sender)
            except WireError:
                continue
            if isinstance(msg, dict):
                self._frame(sender, msg)

    def _frame(self, robot: str, msg: dict) -> None:
        """One robot frame: its state first, then its commands, in order; a bad part
        stops nothing but itself (counted)."""
        parts: list[dict] = []
        if "state" in msg:
            parts.append({"state": msg["state"]})
        cmds = msg.get("cmds")
        if isinstance(cmds, list):
            parts += cmds[:MAX_CMDS]
            self.bad_commands += max(0, len(cmds) - MAX_CMDS)
        elif "call" in msg or "stop" in msg:
            parts.append(msg)
        elif "state" not in msg:
            self.bad_commands += 1
        for part in parts:
            try:
                if not isinstance(part, dict):
                    raise ValueError("not a command")
                if "state" in part:
                    self._mirror(robot, part["state"])
                else:
                    self._command(robot, part)
            except Exception:  # a bad command stops nothing but itself
                self.bad_commands += 1

    def _mirror(self, robot: str, state: Any) -> None:
        if not isinstance(state, dict) or len(state) > MAX_STATE_KEYS:
            raise ValueError("not a robot state")
        bb, mine = self.bb[robot], self.mirrored[robot]
        for k, pair in state.items():
            if not isinstance(k, str) or len(k) > 256 or (k in bb and k not in mine):
                continue  # the world's own keys are the world's
            if not isinstance(pair, list) or len(pair) != 2:
                raise ValueError("not a [value, stamp] pair")
            stamp = pair[1]
            if not isinstance(stamp, (int, float)) or not math.isfinite(stamp):
                raise ValueError("not a stamp")
            bb.set(k, _tupled(pair[0]), float(stamp))
            mine.add(k)

    def _command(self, robot: str, msg: dict) -> None:
        cur = self.prims.get(robot)
        if "stop" in msg:
            if cur is not None and cur[0] == msg["stop"]:
                cur[1].terminate(Status.INVALID if cur[2] is Status.RUNNING else cur[2])
                del self.prims[robot]
            return
        seq = msg.get("seq")
        if not isinstance(seq, int) or "call" not in msg:
            raise ValueError("not a command")
        call = ir.PrimitiveCall.model_validate(msg["call"])
        if cur is not None:
            cur[1].terminate(Status.INVALID)
        prim = self.world.make_primitive(robot, call, self.bb[robot])
        prim.initialise()
        self.prims[robot] = (seq, prim, Status.RUNNING)

    def tick(self) -> None:
        """One world step, at the instant between the robots' ticks ``k - 1`` and ``k``:
        act on tick ``k - 1`` (the robots' commands of that tick in, every running
        primitive updated on what was sensed for it, ``advance``), then sense tick ``k``
        (observe each robot, tell it what it senses and its primitive's status). So a
        robot's tick ``k`` decides on what the world sensed at ``k``, and its primitive
        acts in that same tick, as in one process (engine.py's order)."""
        w = self.world
        if self.k > 0:
            prev = round((self.k - 1) * self.period, 9)
            self._commands(prev)
            for r, (seq, prim, st) in list(self.prims.items()):
                if st is Status.RUNNING:
                    self.prims[r] = (seq, prim, prim.update(prev))
            w.advance(self.period)
        now = round(self.k * self.period, 9)
        for r in w.robot_ids:
            bb = self.bb[r]
            w.observe(r, bb, now)
            cur = self.prims.get(r)
            seq, status = (cur[0], cur[2].value) if cur is not None else (0, "running")
            mine = self.mirrored[r]
            values, stamps = {}, {}
            for k, (v, s) in bb._data.items():
                if k not in mine:
                    values[k] = _jsonable(v)
                    if s != now and math.isfinite(s):
                        stamps[k] = s
            body = {
                "t": now,
                "values": values,
                "stamps": stamps,
                "seq": seq,
                "status": status,
                "heuristics": {h: _jsonable(w.heuristic(r, h, bb)) for h in self.heuristic_names},
                "natives": {n: bool(w.predicate(r, n, (), bb)) for n in self.native_names},
            }
            with contextlib.suppress(ValueError):
                self.transport.send(self.codec.encode((KIND_OBS, body)), r)
        if self.on_sensed is not None:
            self.on_sensed(now)
        self.k += 1

    def run(self, until: float, running: Callable[[], bool] = lambda: True) -> None:
        while running():
            due = max(self.k, math.floor((self.clock() - self.epoch) / self.period + 1e-9))
            if due > self.k:  # late: catch the world up without telling robots twice
                self.times.skipped += due - self.k
                # before step k the world is at tick k - 1 (at 0 before the first step)
                for _ in range(due - max(self.k, 1)):
                    self.world.advance(self.period)
                self.k = due
            if self.k * self.period >= until:
                break
            d = self.epoch + self.k * self.period - self.clock()
            if d > 0:
                self.sleep(d)
            self.times.add(self.clock() - (self.epoch + self.k * self.period))
            self.tick()
