"""Nested commitments in the runtime (issue 13, docs/protocol.md "Nested commitments").

behaviours/give_and_go.rb on the scripted world: an attack of two robots whose states
run two inner `pass` commitments. Each run has a tick cap; the faults (loss,
duplication, reordering, a crash) are runtime.radio's, as in the field.
"""

from __future__ import annotations

import pytest
from rt_fixtures import ROOT, ends_of, events_of, specs_for

from relbeh_dsl.compiler import compile_file, compile_source
from relbeh_dsl.nesting import MAX_DEPTH
from runtime.engine import Simulation
from runtime.radio import Crash, RadioConfig
from runtime.scripted import Plan, ScriptedWorld
from runtime.stack import MAX_LEVELS, OUTER_LEFT, Stack
from runtime.world import Status

FIXED = RadioConfig(latency=(0.1, 0.1))
MOD = compile_file(ROOT / "behaviours" / "give_and_go.rb").module
GG = MOD.commitment("give_and_go")
CAP = 400  # ticks (40 s simulated): every run below stops by then


def gg_world(intercept=Status.SUCCESS, values=None) -> ScriptedWorld:
    """a: a defender with the ball on its own half; b: an attacker on the other half.
    A kick takes 0.5 s and loses the ball; an interception 1.0 s and gains it."""
    vals = {
        "a": {"ball.controlled": True, "self.on_own_half": True},
        "b": {"ball.controlled": False, "self.on_own_half": False},
    }
    for r, v in (values or {}).items():
        vals[r].update(v)
    return ScriptedWorld(
        {"a": "defender", "b": "attacker"},
        values=vals,
        plans={
            "aimAndPass": Plan(
                0.5,
                on_start={"ball.kicked": False},
                on_end={"ball.kicked": True, "ball.controlled": False},
            ),
            "intercept": Plan(
                1.0, result=intercept, on_end={"ball.controlled": True, "ball.kicked": False}
            ),
        },
        heuristics={"pass_target": lambda w, r, bb: (1.0, 2.0)},
    )


def gg_sim(radio=None, seed=1, commitment=GG, **kw):
    w = gg_world(**kw)
    return Simulation(w, specs_for(w, [commitment], vocabulary=MOD.vocabulary), radio, seed=seed), w


def run_until_attack_ends(sim, cap=CAP):
    """Tick until both robots ended their first give_and_go (or the cap); the records."""
    recs = []
    for _ in range(cap):
        recs.append(sim.step())
        ended = {
            e.robot for r in recs for t in r.robots for e in t.ended if e.commitment == GG.name
        }
        if ended == {"a", "b"}:
            break
    return recs


def ends(recs, robot, name):
    return [e for e in ends_of(recs, robot) if e.commitment == name]


def test_the_one_two_runs_both_passes_and_ends_done_for_both():
    sim, _ = gg_sim(FIXED)
    assert isinstance(sim.relational("a"), Stack)
    recs = run_until_attack_ends(sim)
    for robot in "ab":
        (outer,) = ends(recs, robot, "give_and_go")
        assert (outer.outcome, outer.reason) == ("done", "both_ended")
        passes = ends(recs, robot, "pass")
        assert [p.outcome for p in passes] == ["done", "done"]
        # instance ids derived from the outer's: the same on both robots
        assert [p.instance for p in passes] == [
            f"{outer.instance}/out@0",
            f"{outer.instance}/back@0",
        ]
        assert all(p.t <= outer.t for p in passes)
        assert sim.relational(robot).depth() == 1
    # the binding turns round: a kicks first, b second
    roles = {
        (e.robot, e.instance.split("/")[-1]): e.role for r in "ab" for e in ends(recs, r, "pass")
    }
    assert roles == {
        ("a", "out@0"): "kicker",
        ("b", "out@0"): "receiver",
        ("a", "back@0"): "receiver",
        ("b", "back@0"): "kicker",
    }


def test_the_outer_keeps_contact_while_the_inner_runs():
    """No level loses contact on a clean radio, and the outer sends keep-alives while a
    pass runs (its messages carry the outer instance id)."""
    sim, _ = gg_sim(FIXED)
    sent = []
    orig = sim.radio.send

    def spy(sender, to, msg, nbytes):
        sent.append((sim.now, sender, getattr(msg, "instance", None), getattr(msg, "state", None)))
        return orig(sender, to, msg, nbytes)

    sim.radio.send = spy  # type: ignore[method-assign]
    recs = run_until_attack_ends(sim)
    assert not [e for r in recs for t in r.robots for e in t.ended if e.reason == "lost_contact"]
    (outer,) = ends(recs, "a", "give_and_go")
    (first, _) = ends(recs, "a", "pass")
    during = [
        s for s in sent if s[1] == "a" and s[2] == outer.instance and first.started < s[0] < first.t
    ]
    assert during and all(s[3] == "out" for s in during), during


def test_a_bound_request_heard_before_the_cell_is_kept_and_accepted_on_arrival():
    sim, _ = gg_sim(FIXED)
    recs = run_until_attack_ends(sim)
    nest = events_of(recs, "b", "nest:pass@")
    accept = events_of(recs, "b", "accept")
    # b hears a's 'out' and a's inner request in one tick: it follows, pushes the pass
    # and accepts the request it kept, all in that tick
    assert nest and accept
    first_nest_t = nest[0][0]
    assert any(t == first_nest_t for t, _ in accept), (nest, accept)


def test_a_failed_inner_pass_fails_the_attack_and_no_second_pass_starts():
    sim, _ = gg_sim(FIXED, intercept=Status.FAILURE)
    recs = run_until_attack_ends(sim)
    for robot in "ab":
        (outer,) = ends(recs, robot, "give_and_go")
        assert outer.outcome == "failed"
        assert [p.outcome for p in ends(recs, robot, "pass")] == ["failed"]
        assert not [e for _, e in events_of(recs, robot, "nest:pass@") if "back@" in e]


def test_an_outer_failure_ends_the_inner_one():
    # the outer fails from 'out' when the ball is seen moving: while the first pass runs
    text = (
        'import "give_and_go.rb"\nimport "pass.rb"\n'
        "behaviour gg2 extends give_and_go {\n"
        "  switch {\n    failed from out, back when failed or ball_moving\n  }\n}\n"
    )
    res = compile_source(text, "gg2.rb", base_dir=ROOT / "behaviours")
    assert res.ok, [d.message for d in res.diagnostics]
    gg2 = res.module.commitment("gg2")
    w = gg_world()
    sim = Simulation(w, specs_for(w, [gg2], vocabulary=res.module.vocabulary), FIXED, seed=1)
    w.at(0.9, "a", "ball.moving", True)
    recs = []
    for _ in range(80):
        recs.append(sim.step())
    for robot in "ab":
        outer = ends(recs, robot, "gg2")[0]  # the first attack (a second one may start)
        assert outer.outcome == "failed"
        inner = ends(recs, robot, "pass")[0]
        assert (inner.outcome, inner.reason) == ("none", OUTER_LEFT), inner
        assert inner.t <= outer.t + 0.2 and inner.instance.startswith(outer.instance + "/")


def test_a_crash_ends_both_levels_of_the_partner_within_contact_timeout():
    crash_at = 1.2
    sim, _ = gg_sim(RadioConfig(latency=(0.1, 0.1), crashes=(Crash("b", crash_at),)))
    recs = [sim.step() for _ in range(60)]
    outer = ends(recs, "a", "give_and_go")[0]
    assert outer.outcome == "failed"
    bound = crash_at + GG.params.contact_timeout + 0.2
    assert outer.t <= bound
    inner = [p for p in ends(recs, "a", "pass") if p.instance.startswith(outer.instance + "/")]
    assert len(inner) == 1 and inner[0].outcome in ("failed", "none") and inner[0].t <= bound


@pytest.mark.parametrize("seed", range(12))
def test_under_loss_duplication_and_reordering_each_level_agrees(seed):
    radio = RadioConfig(latency=(0.1, 0.2), loss=0.2, duplicate=0.2, reorder=0.2)
    sim, _ = gg_sim(radio, seed=seed)
    recs = run_until_attack_ends(sim)
    outer = {r: ends(recs, r, "give_and_go") for r in "ab"}
    assert all(len(v) == 1 for v in outer.values()), outer
    assert outer["a"][0].instance == outer["b"][0].instance
    # ends before the cap, and the stack is back to the bottom level
    assert len(recs) < CAP
    for r in "ab":
        # every inner instance belongs to this attack and ended once
        passes = ends(recs, r, "pass")
        assert all(p.instance.startswith(outer[r][0].instance + "/") for p in passes)
        assert len({p.instance for p in passes}) == len(passes)
    # the attack's outcome agrees, and a done attack means both passes were done: by
    # both robots, or by one while the other's outer followed on (docs/protocol.md:
    # leaving the cell's state abandons the inner, 'outer_left')
    assert outer["a"][0].outcome == outer["b"][0].outcome
    if outer["a"][0].outcome == "done":
        passes = [p for r in "ab" for p in ends(recs, r, "pass")]
        for cell in ("out@0", "back@0"):
            mine = [p for p in passes if p.instance.endswith(cell)]
            assert any(p.outcome == "done" for p in mine), mine
            assert all(p.outcome == "done" or p.reason == OUTER_LEFT for p in mine), mine
    # nobody is left running an inner level once the outer ended
    for _ in range(30):
        sim.step()
    for r in "ab":
        assert sim.relational(r).depth() == 1 or sim.relational(r).levels[0].cur is not None


def test_the_stack_bound_is_the_compilers():
    assert MAX_LEVELS == MAX_DEPTH + 1


def test_a_plain_commitment_keeps_the_plain_layer():
    from runtime.commitment import Relational

    pass_c = GG.inner_commitment("pass")
    w = gg_world()
    sim = Simulation(w, specs_for(w, [pass_c], vocabulary=MOD.vocabulary), FIXED, seed=1)
    assert type(sim.relational("a")) is Relational


RALLY = """import "pass.rb"

behaviour rally {
  roles a, b
  initiator a
  setup {
    request when player_role == defender and has_ball and on_own_half
    accept when a.state == request and player_role == attacker and not on_own_half
  }
  loop {
    out after accept
    back after out
    out again after back
  }
  switch {
    out when me == a and b.state == accept
    back from out when succeeded(pass)
    out from back when succeeded(pass)
    done from back priority 1 when succeeded(pass) and at_home
    failed from out, back priority 2 when failed
  }
  tiebreak failed
  table {
    states: out,                                   back
    a:      commit pass(kicker = a, receiver = b), commit pass(kicker = b, receiver = a)
    b:      commit pass(kicker = a, receiver = b), commit pass(kicker = b, receiver = a)
  }
}
"""


def test_a_repeated_phase_runs_a_new_inner_instance_per_entry():
    """'out again after back': each round is a new phase, so each entry of out and back
    runs its own pass, with the phase in the derived id (docs/protocol.md)."""
    res = compile_source(RALLY, "rally.rb", base_dir=ROOT / "behaviours")
    assert res.ok, [d.message for d in res.diagnostics]
    rally = res.module.commitment("rally")
    w = gg_world()
    sim = Simulation(w, specs_for(w, [rally], vocabulary=res.module.vocabulary), FIXED, seed=1)
    for r in "ab":
        w.at(12.0, r, "self.at_home", True)
    recs = []
    for _ in range(CAP):
        recs.append(sim.step())
        if {
            e.robot for r in recs for t in r.robots for e in t.ended if e.commitment == "rally"
        } == {
            "a",
            "b",
        }:
            break
    for robot in "ab":
        (outer,) = ends(recs, robot, "rally")
        assert outer.outcome == "done"
        cells = [p.instance.split("/")[-1] for p in ends(recs, robot, "pass")]
        assert cells[:3] == ["out@0", "back@0", "out@1"], cells
        assert len(cells) == len(set(cells)) >= 4  # one instance per (phase, state)
        assert all(p.outcome == "done" for p in ends(recs, robot, "pass"))


def test_a_finished_cell_is_not_read_by_the_state_the_outer_follows_into():
    """docs/protocol.md: in the tick the outer follows away from the cell's state, the
    rules of the new state do not read the old cell's outcome. Here robot a's first pass
    ends done in the very tick it hears b already in 'back': a follows to 'back', and
    'done from back when succeeded(pass)' must not fire on the pass of 'out'."""
    from runtime.commitment import SyncMsg

    sim, _ = gg_sim(FIXED)
    stack = sim.relational("a")
    for _ in range(CAP):  # until a runs its first pass, committed
        sim.step()
        if stack.depth() == 2 and stack.levels[1].committed:
            break
    outer, inner = stack.levels
    assert outer.ctx.state == "out" and inner.ctx.state is not None
    now = sim.now
    inner._quit("both_ended", "done", now)  # the pass ends done for a, this tick
    b_msg = SyncMsg(
        "give_and_go", outer.instance, "b", "b", "back", tuple(outer.roles), None, 10**6, now
    )
    stack.receive(b_msg, now)  # ... as b's 'back' arrives
    stack.decide(now)
    assert outer.ctx.state == "back", outer.ctx.state  # followed, did not end
    assert "follow:back" in stack.events and not any(
        e.startswith("switch:give_and_go.done") for e in stack.events
    )


def test_the_outer_waits_in_a_cell_state_on_either_realisation_of_the_ir():
    """The states where the outer of a running cell has nothing to decide until a
    message or a timer is due (every rule needs succeeded/failed): the same whether the
    runtime is handed the pydantic IR or the compiler's plain IR (relbeh run's)."""
    from runtime.compiled import CompiledCommitment
    from runtime.conditions import ConditionCompiler

    path = ROOT / "behaviours" / "give_and_go.rb"
    plain = compile_file(path, to_ir=False).checked.commitment("give_and_go")
    got = {
        kind: CompiledCommitment(c, ConditionCompiler(MOD.vocabulary)).quiet_while_running
        for kind, c in (("pydantic", GG), ("plain", plain))
    }
    # out and back: each rule needs succeeded(pass) or failed; accept's rule does not
    assert got["pydantic"] == got["plain"] and {"out", "back"} <= got["plain"]
    assert "accept" not in got["plain"]
