"""Conformance (issue 6 §5): the real runtime, on randomized seeds with fault injection,
takes only transitions that are edges of the checker's joint model.

Each run: two robots in a scripted world whose sensed values flip at random every tick
and whose primitives end at random times with random results (the free world), a radio
that loses (any number of) and duplicates messages, latency one tick. After every tick
the runtime's relational state and the radio's in-flight sync messages are mapped to a
joint state of :mod:`relbeh_dsl.verify.model`; each observed step must be one of the
model's successors. The comparison covers one commitment instance (until a robot starts
a second one).
"""

from __future__ import annotations

import numpy as np
import pytest
from v_helpers import SHIPPED, commitment_of

from relbeh_dsl.compiler import compile_file
from relbeh_dsl.verify import CheckOptions, JointModel
from relbeh_dsl.verify.explore import all_successors
from runtime.commitment import SyncMsg
from runtime.engine import RobotSpec, Simulation
from runtime.radio import RadioConfig
from runtime.scripted import Plan, ScriptedWorld
from runtime.world import Status

DT = 0.1
TICKS = 70
KEYS = (
    "ball.controlled",
    "self.on_own_half",
    "ball.kicked",
    "ball.visible",
    "self.at_home",
    "game.started",
)


def _world(rng: np.random.Generator, robots: dict[str, str]) -> ScriptedWorld:
    def script(w: ScriptedWorld, t: float) -> None:
        for x, r in enumerate(w.robot_ids):
            for k in KEYS:
                w.set(r, k, bool(rng.random() < 0.5))
            if x:  # the model's initiator is the first robot: only it may request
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


class Observer:
    """Maps the runtime after a tick to a joint state of the model."""

    def __init__(self, model: JointModel, sim: Simulation, ids: tuple[str, str]) -> None:
        self.m, self.sim, self.ids = model, sim, ids
        self.left: list[int | None] = [None, None]
        self.instance: str | None = None
        self.alone = 0
        self.crashed = 0  # 1 + the robot the test crashed
        self.sent: dict[str, str] = {}
        send = sim.radio.send

        def recording_send(sender, to, payload, nbytes):  # what each robot put on the air
            if type(payload) is SyncMsg:
                self.sent[sender] = payload.state
            send(sender, to, payload, nbytes)

        sim.radio.send = recording_send

    def robot(self, x: int, now: float) -> tuple:
        m, T = self.m, self.m.timers
        if self.left[x] is not None:
            return (self.left[x], m.NONE, 0, 0, 0)
        rel, ctx = self.sim.relational(self.ids[x]), self.sim.ctx(self.ids[x])
        if self.crashed == x + 1:  # frozen where it stopped
            return (m.REQ if rel.requesting else m.index[ctx.state], m.NONE, 0, 0, 0)
        age = lambda t: round((now - t) / DT)  # noqa: E731
        if rel.cur is None:
            if x == 1 and rel.pending:
                (p,) = rel.pending.values()
                a = age(p.msg.stamp)
                if a <= T.request:
                    return (m.IDLE, m.REQ, a, 0, 0)
            return (m.IDLE, m.NONE, 0, 0, 0)
        sent = min(age(rel.last_sent_at), T.repeat)
        if rel.requesting:
            return (m.REQ, m.NONE, min(age(rel.started_at), m.heard_cap), sent, rel.repeat_count)
        partner = m.roles[1 - x]
        kn = m.index[ctx.known[partner]]
        heard = min(age(rel.heard[partner]), m.heard_cap)
        return (m.index[ctx.state], kn, heard, sent, rel.repeat_count)

    def channel(self, src: int, now: float) -> tuple:
        """In flight from ``src``: the sync message it sent this tick (the model's radio
        decides its fate on delivery, the runtime's at sending), and one sent last tick
        that was held back a tick and is not a stale copy (the model's late slot)."""
        st = self.sent.get(self.ids[src])
        inflight = self.m.index[st] if st is not None else -1
        sender, dst = self.ids[src], self.ids[1 - src]
        seen = self.sim.relational(dst).last_seq.get(sender, -1)
        late = -1
        for _, _, payload, _ in self.sim.radio._inbox[dst]:  # introspection: on the air
            if (
                type(payload) is SyncMsg
                and payload.sender == sender
                and abs(payload.stamp - (now - DT)) < 1e-6
                and payload.seq > seen
            ):
                late = self.m.index[payload.state]
        return (inflight, late, 0)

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
                if e.instance == self.instance and self.left[x] is None:
                    self.left[x] = {"done": m.Q_DONE, "failed": m.Q_FAILED}.get(e.outcome, m.Q_NONE)
        a, b = self.robot(0, now), self.robot(1, now)
        cr = self.crashed
        gone_a, gone_b = a[0] > m.N or cr == 1, b[0] > m.N or cr == 2
        if (gone_a and b[0] < m.N and cr != 2) or (gone_b and a[0] < m.N and cr != 1):
            self.alone = min(self.alone + 1, m.solitude_bound + 1)
        else:
            self.alone = 0
        out = a + b + self.channel(0, now) + self.channel(1, now) + (cr, self.alone)
        self.sent.clear()
        return out


def _run(
    c, vocabulary, seed: int, robots: dict[str, str], loss: float, delay: bool, crash: bool = False
) -> tuple[int, list[str], bool]:
    model = JointModel(c, CheckOptions(loss=None, reorder=delay, crash=crash))
    crash_rng = np.random.default_rng(10_000 + seed)
    rng = np.random.default_rng(seed)
    world = _world(rng, robots)
    specs = [RobotSpec(r, "blue", "", (c,), None, vocabulary) for r in robots]
    sim = Simulation(
        world,
        specs,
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
    ids = tuple(robots)
    obs = Observer(model, sim, ids)
    s = model.initial()
    bad, steps = [], 0
    for _ in range(TICKS):
        if crash and not obs.crashed and crash_rng.random() < 0.08:
            # a committed robot stops for good from this tick on (the model's crash)
            cands = [x for x in (0, 1) if s[5 * x] < model.N]
            if cands:
                x = cands[int(crash_rng.integers(len(cands)))]
                sim.radio._down[ids[x]] = True  # introspection: the radio's crash switch
                obs.crashed = x + 1
        ns = obs.after(sim.step())
        if ns is None:
            break
        if ns not in all_successors(model, s):
            bad.append(
                f"seed {seed} t={sim.now:.1f}: {model_state(model, s)} -> {model_state(model, ns)}"
            )
            break
        s, steps = ns, steps + 1
    return steps, bad, bool(obs.crashed)


def model_state(m: JointModel, s: tuple) -> str:
    return f"A={m.state_name(s[0])}/{s[0:5]} B={m.state_name(s[5])}/{s[5:10]} ch={s[10:16]}"


CASES = [
    ("pass", SHIPPED["pass"], {"k": "defender", "r": "attacker"}),
    ("integrated_pass", SHIPPED["integrated_pass"], {"k": "defender", "r": "attacker"}),
    ("firsthome", SHIPPED["firsthome"], {"a": "attacker", "b": "attacker"}),
]


@pytest.mark.parametrize(
    "delay,crash",
    [(False, False), (True, False), (False, True)],
    ids=["latency1", "delayed", "crash"],
)
@pytest.mark.parametrize("name,path,robots", CASES, ids=[c[0] for c in CASES])
def test_runtime_transitions_are_edges_of_the_model(name, path, robots, delay, crash):
    c = commitment_of(path)
    vocabulary = compile_file(path).module.vocabulary
    total, problems, committed, crashed = 0, [], 0, 0
    for seed in range(25):
        steps, bad, did_crash = _run(
            c, vocabulary, seed, robots, 0.25 if seed % 2 else 0.0, delay, crash
        )
        crashed += did_crash
        total += steps
        committed += steps > 5
        problems += bad
    assert not problems, problems[:3]
    assert total > 250 and committed > 10  # the runs did exercise the protocol
    assert crashed >= 5 if crash else crashed == 0
