"""Conformance: the real runtime, on randomized seeds with fault injection, takes only
transitions that are edges of the joint model (:mod:`.team`), for two and three roles.

A scripted world whose sensed values flip at random every tick and whose primitives end at random times with random results,
a one-tick radio that loses (any number of), duplicates and holds back messages, and
sometimes a crash. After every tick the robots' relational layers and the radio's
in-flight sync messages are mapped to a joint state of the model (roles taken, role
bindings, known states in the order heard, pending requests, the superseded robot's
wait); each observed step must be one of the model's successors. One instance is
compared (until the initiator starts a second one). Each run has a tick cap.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from v_helpers import SHIPPED, commitment_of

from relbeh_dsl.compiler import compile_file
from relbeh_dsl.verify import CheckOptions
from relbeh_dsl.verify.explore import Stepper
from relbeh_dsl.verify.team import Local, TeamModel
from runtime.commitment import SyncMsg
from runtime.engine import RobotSpec, Simulation
from runtime.radio import RadioConfig
from runtime.scripted import Plan, ScriptedWorld
from runtime.world import Status

HERE = Path(__file__).resolve().parent
DT = 0.1
TICKS = 60  # the tick cap of one run
KEYS = (
    "ball.controlled",
    "ball.visible",
    "self.on_own_half",
    "ball.kicked",
    "self.at_home",
    "game.started",
)


def _world(rng: np.random.Generator, robots: dict[str, str]) -> ScriptedWorld:
    ids = tuple(robots)

    def script(w: ScriptedWorld, t: float) -> None:
        for r in w.robot_ids:
            for k in KEYS:
                w.set(r, k, bool(rng.random() < 0.5))
            if r != ids[0]:  # only the model's initiator (robot A) may request
                w.set(r, "ball.controlled", False)

    plans = {
        name: Plan(
            float(rng.integers(1, 8)) * DT, Status.SUCCESS if rng.random() < 0.6 else Status.FAILURE
        )
        for name in ("aimAndPass", "intercept", "standBy", "goHome", "goTo")
    }
    others = {r: [o for o in robots if o != r] for r in robots}
    w = ScriptedWorld(
        robots,
        plans=plans,
        heuristics={
            "pass_partner": lambda w, r, bb: others[r][0],
            "pass_target": lambda w, r, bb: (1.0, 0.0),
            "receive_position": lambda w, r, bb: (1.2, 3.0),
        },
        script=script,
    )
    script(w, 0.0)
    return w


class TeamObserver:
    """Maps the runtime after a tick to a joint state of the N-robot model."""

    def __init__(self, model: TeamModel, sim: Simulation, ids: tuple[str, ...]) -> None:
        self.m, self.sim, self.ids = model, sim, ids
        IDS = ids
        self.idx = {r: i for i, r in enumerate(IDS)}
        self.left: list[tuple | None] = [None] * len(IDS)
        self.instance: str | None = None
        self.alone = [0] * len(ids)
        self.crashed = 0  # 1 + the robot the test crashed
        self.frozen: tuple | None = None
        self.sent: dict[str, SyncMsg] = {}
        send = sim.radio.send

        def recording_send(sender, to, payload, nbytes):  # what each robot put on the air
            if type(payload) is SyncMsg:
                self.sent[sender] = payload
            send(sender, to, payload, nbytes)

        sim.radio.send = recording_send

    def _robot_ids(self, roles) -> tuple[int, ...]:
        return tuple(self.idx[r] if r is not None else -1 for r in roles)

    def msg(self, p: SyncMsg) -> int:
        m = self.m
        role = m.role_index[p.sender_role]
        roles = self._robot_ids(p.roles) if role == 0 else None
        st = m.index[p.state]
        since = round((p.stamp - p.opened) / DT) if p.opened is not None else -1
        if not m.ext:
            return m.msg(st, role, roles, since=since)
        ph = 0 if st in m.END else (p.phase or 0) % 4  # the model's canonical form
        return m.msg(st, role, roles, ph, p.bits or 0, since=since)

    def robot(self, x: int, now: float) -> tuple:
        m, T = self.m, self.m.timers
        if self.left[x] is not None:
            return self.left[x]
        rel, ctx = self.sim.relational(self.ids[x]), self.sim.ctx(self.ids[x])
        if self.crashed == x + 1:
            return self.frozen  # type: ignore[return-value]
        age = lambda t: round((now - t) / DT)  # noqa: E731
        if rel.cur is None:
            loc = list(m.idle_loc(x))
            if x != 0:
                loc[11] = (
                    min(age(rel.last_end_at), T.min_gap) if rel.last_end_at > -1e17 else T.min_gap
                )
                if rel.pending:
                    (p,) = rel.pending.values()
                    opened = p.msg.stamp if p.msg.opened is None else p.msg.opened
                    if age(opened) <= T.request:  # the window runs from the first request
                        loc[6], loc[10] = age(p.msg.stamp), self._robot_ids(p.msg.roles)
                        loc[-1] = round((p.msg.stamp - opened) / DT)  # since
            return Local(*loc)
        role = m.role_index[ctx.role]
        kn = [m.NONE] * m.R
        hd = [0] * m.R
        kph, kb = [0] * m.R, [0] * m.R  # phases and latches heard (IR 1.2)
        for r, st in ctx.known.items():
            i = m.role_index[r]
            kn[i] = m.index[st]
            kph[i] = 0 if kn[i] in m.END else ctx.known_phase.get(r, 0) % 4
            kb[i] = ctx.known_bits.get(r, 0)
        for r, t in rel.heard.items():
            hd[m.role_index[r]] = min(age(t), m.heard_cap)
        order = tuple(m.role_index[r] for r in ctx.known)
        bind = self._robot_ids(rel.roles)
        sent = min(age(rel.last_sent_at), T.repeat)
        xt = (0, (), 0, ())  # a commitment without phases or barriers: the defaults
        if m.ext:
            xt = (ctx.phase % 4, tuple(kph), ctx.latched, tuple(kb))
        if rel.requesting:
            aux = min(age(rel.started_at), m.heard_cap)
            to = self.idx[rel.request_to] if rel.request_to is not None else -1
            return Local(
                m.REQ,
                0,
                tuple(kn),
                tuple(hd),
                sent,
                rel.repeat_count,
                aux,
                bind,
                order,
                to,
                None,
                0,
                *xt,
            )
        st = m.index[ctx.state]
        rep = rel.repeat_count
        if m.ext:
            ph = 0 if st in m.END else xt[0]
            xt = (ph, xt[1], xt[2], m.heard_latches(kn, kph, kb, st, ph))  # canonical
            if rep and not any(m.pos_behind(kn[i], kph[i], st, ph) for i in order):
                rep = 0
        elif rep and not any(m.behind(kn[i], st) for i in order):
            rep = 0  # the model's canonical counter (nobody behind)
        return Local(st, role, tuple(kn), tuple(hd), sent, rep, 0, bind, order, -1, None, 0, *xt)

    def channels(self, locs: tuple, now: float) -> tuple:
        """Per channel (sender, receiver) of the model: the sync message sent this tick
        that was meant for the receiver (the model draws its fate on delivery), and one
        sent last tick that is held back and not a stale copy; empty into a robot that
        left or crashed."""
        m, out, IDS = self.m, [], self.ids
        for y, x in m.channels:
            if locs[x][0] > m.N or self.crashed == x + 1:
                out.append((-1, -1, 0))
                continue
            p = self.sent.get(IDS[y])
            inflight = self.msg(p) if p is not None and (p.to is None or p.to == IDS[x]) else -1
            seen = self.sim.relational(IDS[x]).last_seq.get(IDS[y], -1)
            late = -1
            for _, _, payload, _ in self.sim.radio._inbox[IDS[x]]:  # introspection: on the air
                if (
                    type(payload) is SyncMsg
                    and payload.sender == IDS[y]
                    and abs(payload.stamp - (now - DT)) < 1e-6
                    and payload.seq > seen
                ):
                    late = self.msg(payload)
            out.append((inflight, late, 0))
        return tuple(out)

    def after(self, rec) -> tuple | None:
        """The joint state after tick ``rec``, or None once the instance is over."""
        m, now = self.m, rec.t
        for x, row in enumerate(rec.robots):
            if row.instance is not None:
                if self.instance is None:
                    self.instance = row.instance
                elif row.instance != self.instance:
                    return None  # a second instance: outside the one-instance model
            for e in row.ended:
                if e.instance != self.instance or self.left[x] is not None:
                    continue
                if e.reason == "superseded":
                    continue  # back to idle, may accept again
                q = {"done": m.Q_DONE, "failed": m.Q_FAILED}.get(e.outcome, m.Q_NONE)
                self.left[x] = m.left_loc(q, m.role_index[e.role])
        locs = tuple(self.robot(x, now) for x in range(m.R))
        gone = [loc[0] > m.N or self.crashed == x + 1 for x, loc in enumerate(locs)]
        for x, loc in enumerate(locs):
            live = loc[0] < m.N and self.crashed != x + 1
            others = any(g for y, g in enumerate(gone) if y != x)
            self.alone[x] = min(self.alone[x] + 1, m.solitude_bound + 1) if live and others else 0
        out = (locs, self.channels(locs, now), self.crashed, tuple(self.alone))
        self.sent.clear()
        return out


def run_conformance(
    c,
    vocabulary,
    stepper,
    world,
    ids,
    seed: int,
    loss: float,
    delay: bool,
    crash: bool,
    *,
    crash_p: float,
    crash_seed: int,
    ticks: int = TICKS,
    observe=None,
    make_observer=None,
    view=None,
) -> tuple[int, list[str], tuple]:
    """One seeded run of the real runtime on ``world`` against the model of
    ``stepper``: after every tick the observed joint state (phases made relative, as the
    model keeps them) must be a successor of the last. A robot still committed crashes
    with probability ``crash_p`` per tick (``crash``; its own generator, seeded
    ``crash_seed + seed``). ``observe(sim, state)`` sees every conforming state.
    ``make_observer`` (default :class:`TeamObserver`) and ``view(sim, record)`` (the
    record the observer sees) let a caller watch one level of a stack of nested
    commitments (tests/verify/test_v_nested.py). Returns (ticks that conformed, the
    first step that did not, if any, the last state)."""
    model = stepper.graph.model
    crash_rng = np.random.default_rng(crash_seed + seed)
    sim = Simulation(
        world,
        [RobotSpec(r, "blue", "", (c,), None, vocabulary) for r in ids],
        RadioConfig(
            latency=(DT, DT),
            loss=loss,
            duplicate=0.2,
            reorder=0.3 if delay else 0.0,
            reorder_delay=(DT, DT),
        ),
        seed=seed,
        decision_period=DT,
    )
    obs = (make_observer or TeamObserver)(model, sim, ids)
    lay = stepper.graph.layout
    s = model.initial()
    bad, steps = [], 0
    for _ in range(ticks):
        if crash and not obs.crashed and crash_rng.random() < crash_p:
            cands = [x for x in range(model.R) if s[0][x][0] < model.N]
            if cands:
                x = cands[int(crash_rng.integers(len(cands)))]
                sim.radio._down[ids[x]] = True  # introspection: the radio's crash switch
                obs.crashed = x + 1
                obs.frozen = model.frozen_loc(s[0][x])
        rec = sim.step()
        ns = obs.after(view(sim, rec) if view is not None else rec)
        if ns is None:
            break
        ns = lay.decode(lay.canon(lay.encode(ns)))  # phases relative, as the model keeps them
        if ns not in stepper.successors(s):
            bad.append(f"seed {seed} t={sim.now:.1f}: {_show(model, s)}\n  -> {_show(model, ns)}")
            break
        if observe is not None:
            observe(sim, ns)
        s, steps = ns, steps + 1
    return steps, bad, s


def _run(c, vocabulary, stepper, seed, robots, loss: float, delay: bool, crash: bool):
    model = stepper.graph.model
    rng = np.random.default_rng(seed)
    roles_seen: set[int] = set()

    def observe(_sim, ns) -> None:
        roles_seen.update(loc[1] for loc in ns[0] if loc[0] < model.N)

    steps, bad, s = run_conformance(
        c, vocabulary, stepper, _world(rng, robots), tuple(robots), seed, loss, delay, crash,
        crash_p=0.06, crash_seed=20_000, observe=observe,
    )  # fmt: skip
    return steps, bad, roles_seen, any(loc[0] in (model.Q_DONE, model.Q_FAILED) for loc in s[0])


def _show(m: TeamModel, s: tuple) -> str:
    locs, chans, cr, al = s
    rob = "; ".join(f"{m.label(x)}={m.state_name(loc[0])}/{loc}" for x, loc in enumerate(locs))
    return f"{rob} ch={chans} crashed={cr} alone={al}"


TRIO = {"L": "defender", "x": "attacker", "y": "attacker"}
CASES = {
    "pass": (SHIPPED["pass"], {"k": "defender", "r": "attacker"}, 25),
    "integrated_pass": (SHIPPED["integrated_pass"], {"k": "defender", "r": "attacker"}, 25),
    "firsthome": (SHIPPED["firsthome"], {"a": "attacker", "b": "attacker"}, 25),
    "trio_tiebreak": (HERE / "trio" / "trio_tiebreak.rb", TRIO, 16),
    "trio_hesitant": (HERE / "trio" / "trio_hesitant.rb", TRIO, 16),
}


@pytest.mark.parametrize(
    "delay,crash",
    [(False, False), (True, False), (False, True)],
    ids=["latency1", "delayed", "crash"],
)
@pytest.mark.parametrize("name", sorted(CASES))
def test_runtime_transitions_are_edges_of_the_model(name, delay, crash):
    path, robots, seeds = CASES[name]
    c = commitment_of(path)
    vocabulary = compile_file(path).module.vocabulary
    stepper = Stepper(TeamModel(c, CheckOptions(loss=None, reorder=delay, crash=crash)))
    total, problems, roles, ended = 0, [], set(), 0
    for seed in range(seeds):
        steps, bad, seen, did_end = _run(
            c, vocabulary, stepper, seed, robots, 0.25 if seed % 2 else 0.0, delay, crash
        )
        total += steps
        problems += bad
        roles |= seen
        ended += did_end
    assert not problems, problems[:2]
    # the protocol was exercised: every role taken, instances ended
    assert total > 250 and roles == set(range(len(robots))) and ended >= 3
