"""Organisational and individual layers, the primitive lifecycle, the blackboard's
global and synchronisation variables, and flat memory over long runs."""

from __future__ import annotations

import itertools
import os
import tracemalloc

from rt_fixtures import (
    VOCAB,
    module,
    pass_commitment,
    pass_sim,
    pass_world,
    policy,
    pred,
    run_records,
)

from runtime.blackboard import peer_key
from runtime.engine import RobotSpec, Simulation
from runtime.individual import RoleRule
from runtime.radio import Crash, RadioConfig
from runtime.scripted import Plan, ScriptedWorld
from runtime.trace import TraceWriter

FIXED = RadioConfig(latency=(0.1, 0.1))


def _lifecycle(world, robot):
    return [(t, what, name) for t, r, what, name in world.events if r == robot]


def test_lifecycle_initialise_update_terminate_in_order():
    sim, world = pass_sim(radio=FIXED, log=True)
    run_records(sim, 4.0)
    k = _lifecycle(world, "k")
    # aimAndPass selected in preparing, ends with success (the kick), then standBy
    assert k[0][1:] == ("initialise", "aimAndPass")
    assert ("terminate:success", "aimAndPass") in [e[1:] for e in k]
    i_stand = [e[1:] for e in k].index(("initialise", "standBy"))
    assert [e[1:] for e in k][:i_stand].count(("terminate:success", "aimAndPass")) == 1
    # the kicker's standBy is deselected when the commitment ends: terminate(INVALID)
    assert ("terminate:invalid", "standBy") in [e[1:] for e in k]


def test_a_primitive_that_ended_and_stays_selected_is_restarted():
    world = ScriptedWorld({"a": "attacker"}, plans={"wander": Plan(0.2)}, log=True)
    pol = policy("attacker", ("wander", None))
    sim = Simulation(world, [RobotSpec("a", "blue", "", (), pol, VOCAB)], FIXED, seed=0)
    recs = run_records(sim, 1.0)
    inits = [t for t, r, what, n in world.events if what == "initialise"]
    assert inits == [0.0, 0.3, 0.6, 0.9]
    assert [rec.robot("a").status for rec in recs[:4]] == [
        "running",
        "running",
        "success",
        "running",
    ]


def test_policy_first_entry_whose_condition_holds_and_dash_cells_fall_back():
    pols = {p.player_role: p for p in module("soccer_policies").policies}
    world = ScriptedWorld(
        {"a": "attacker"},
        values={"a": {"ball.visible": True}},
        heuristics={"receive_position": lambda w, r, bb: (1.2, 3.0)},
    )
    sim = Simulation(
        world, [RobotSpec("a", "blue", "", (), pols["attacker"], VOCAB)], FIXED, seed=0
    )
    assert sim.step().robot("a").primitive == "goTo"  # ball visible, not closest
    world.set("a", "team.closest_to_ball", True)
    assert sim.step().robot("a").primitive == "getClose2Ball"
    world.set("a", "ball.controlled", True)
    assert sim.step().robot("a").primitive == "dribble"
    world.set("a", "ball.visible", False)
    world.set("a", "ball.controlled", False)
    assert sim.step().robot("a").primitive == "wander"


def test_loop_phase_uses_the_table_other_phases_the_policy():
    world = pass_world()
    c = pass_commitment()
    pol_k = policy("defender", ("goHome", None))
    pol_r = policy("attacker", ("wander", None))
    specs = [
        RobotSpec("k", "blue", "", (c,), pol_k, VOCAB),
        RobotSpec("r", "blue", "", (c,), pol_r, VOCAB),
    ]
    sim = Simulation(world, specs, FIXED, seed=0)
    recs = run_records(sim, 5.0)
    for rec in recs:
        for rt in rec.robots:
            if rt.state in ("preparing", "intercept"):
                assert rt.primitive in ("aimAndPass", "standBy", "intercept")
            else:
                assert rt.primitive == ("goHome" if rt.id == "k" else "wander")


def test_organisational_rules_choose_the_player_role_and_its_policy():
    world = ScriptedWorld({"a": "attacker"})
    rules = (RoleRule("defender", pred("on_own_half")),)
    specs = [
        RobotSpec(
            "a",
            "blue",
            "",
            (),
            policy("attacker", ("wander", None)),
            VOCAB,
            policies=(policy("defender", ("goHome", None)),),
            role_rules=rules,
        )
    ]
    sim = Simulation(world, specs, FIXED, seed=0)
    assert sim.step().robot("a").primitive == "wander"
    world.set("a", "self.on_own_half", True)
    assert sim.step().robot("a").primitive == "goHome"
    assert sim.ctx("a").player_role == "defender"


def test_crash_terminates_the_primitive_and_the_robot_stops_deciding():
    radio = RadioConfig(latency=(0.1, 0.1), crashes=(Crash("k", 1.0, 2.0),))
    sim, world = pass_sim(radio=radio, log=True, kick_after=5.0)
    recs = run_records(sim, 2.0)
    assert ("terminate:invalid", "aimAndPass") in [
        e[1:] for e in _lifecycle(world, "k") if e[0] == 1.0
    ]
    down = [rec.robot("k") for rec in recs if 1.0 <= rec.t < 2.0]
    assert all(not rt.up and rt.sent == 0 and rt.primitive is None for rt in down)
    assert "down" in down[0].events


def test_global_variables_are_broadcast_and_land_at_peer_keys():
    world = ScriptedWorld(
        {"a": "attacker", "b": "attacker"}, values={"a": {"self.position": (1.0, 2.0)}}
    )
    specs = [
        RobotSpec("a", "blue", "", (), None, VOCAB, global_keys=("self.position",)),
        RobotSpec("b", "blue", "", (), None, VOCAB),
    ]
    sim = Simulation(world, specs, FIXED, seed=0)
    recs = run_records(sim, 0.5)
    got = sim.blackboard("b").entry(peer_key("a", "self.position"))
    assert got is not None and got.value == (1.0, 2.0) and got.stamp == 0.3
    assert all(rec.robot("a").sent == 1 for rec in recs)
    assert sim.blackboard("a").entry(peer_key("b", "self.position")) is None


def test_reordered_global_variables_never_overwrite_a_newer_value():
    world = ScriptedWorld({"a": "attacker", "b": "attacker"})
    world.script = lambda w, t: w.set("a", "self.position", (round(t, 1), 0.0))
    specs = [
        RobotSpec("a", "blue", "", (), None, VOCAB, global_keys=("self.position",)),
        RobotSpec("b", "blue", "", (), None, VOCAB),
    ]
    sim = Simulation(world, specs, RadioConfig(reorder=0.5, duplicate=0.3), seed=4)
    key = peer_key("a", "self.position")
    last = -1.0
    for _ in range(200):
        sim.step()
        e = sim.blackboard("b").entry(key)
        if e is not None:
            assert e.stamp >= last and e.value == (e.stamp, 0.0)
            last = e.stamp
    assert last > 15.0


def test_synchronisation_variables_are_written_to_the_blackboard():
    sim, _ = pass_sim(radio=FIXED, kick_after=5.0)
    run_records(sim, 1.5)
    bb = sim.blackboard("r")
    assert bb.get("current.commitment") == "pass"
    assert bb.get("current.commitment.role") == "receiver"
    assert bb.get("current.commitment.state") == "preparing"
    assert bb.get("pass.kicker") == "k" and bb.get("pass.receiver") == "r"
    assert bb.get("pass.kicker.state") == "preparing"
    stamp = bb.entry("current.commitment.state").stamp
    run_records(sim, 0.5)
    assert bb.entry("current.commitment.state").stamp == stamp  # written only on change


def test_sync_messages_only_on_change_plus_keep_alive():
    sim, _ = pass_sim(radio=FIXED, kick_after=1000.0)
    recs = run_records(sim, 30.0)
    steady = [rec.t for rec in recs if rec.t > 5.0 and rec.robot("r").sent]
    gaps = {round(b - a, 6) for a, b in itertools.pairwise(steady)}
    assert gaps == {round(pass_commitment().params.contact_repeat, 6)}
    rate = sim.radio.stats(30.0)["r"]["messages_per_s"]
    assert 2.0 < rate < 3.0  # one keep-alive per 0.4 s, plus the few state changes


def _peak(seconds: float) -> int:
    def script(w, t):
        if round(t * 10) % 80 == 0:
            w.set("k", "ball.controlled", True)
            w.set("k", "ball.kicked", False)

    world = pass_world()
    world.script = script
    sim = Simulation(
        world,
        [RobotSpec(r, "blue", "", (pass_commitment(),), None, VOCAB) for r in ("k", "r")],
        RadioConfig(loss=0.1, duplicate=0.05, reorder=0.05),
        seed=9,
    )
    tracemalloc.start()
    with open(os.devnull, "w") as fh:
        summary = sim.run(seconds, sink=TraceWriter(fh))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert sum(summary.ends.values()) > seconds / 10  # passes keep happening
    return peak


def test_memory_stays_flat_over_a_long_run():
    _peak(10.0)  # warm-up
    short, long = _peak(30.0), _peak(300.0)
    assert long <= short * 1.10


def test_scripted_world_schedules_sensed_values():
    world = ScriptedWorld({"a": "attacker"}, values={"a": {"ball.visible": False}})
    world.at(0.3, "a", "ball.visible", True)
    pol = policy("attacker", ("getClose2Ball", pred("ball_visible")), ("wander", None))
    sim = Simulation(world, [RobotSpec("a", "blue", "", (), pol, VOCAB)], FIXED, seed=0)
    prims = [rec.robot("a").primitive for rec in run_records(sim, 0.6)]
    assert prims == ["wander"] * 3 + ["getClose2Ball"] * 3
    assert sim.blackboard("a").entry("ball.visible").stamp == 0.5
