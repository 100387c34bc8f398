"""Repeatable phases, barriers and rule priority in ``relbeh check`` (issue 12).

The shipped carry example is proved; seeded bugs, one per feature, are refuted with the
property they break; SPIN, on the exported model, gives the checker's verdicts, trail
lengths and state counts for all of them (at loss 0 and 1); and the real runtime, on
randomized seeds with loss, duplication, reordering and a crash, takes only transitions
that are edges of the N-robot model extended with phases and latches (test_v_conformance's
``run_conformance`` maps each tick to a joint state). Every run has a tick cap.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from test_v_conformance import run_conformance
from v_helpers import ROOT, checked, commitment_of

from relbeh_dsl.compiler import compile_file
from relbeh_dsl.verify import CheckOptions
from relbeh_dsl.verify.explore import Stepper
from relbeh_dsl.verify.team import TeamModel
from runtime.scripted import Plan, ScriptedWorld
from runtime.world import Status

HERE = Path(__file__).resolve().parent
CARRY = ROOT / "behaviours" / "carry.rb"
DT = 0.1
TICKS = 80
IDS = ("F", "B")
#: sensed key -> probability it is true on a tick (the goal rarely: runs go round)
KEYS = {"self.tired": 0.3, "self.rested": 0.6, "load.at_goal": 0.03}


def _commitment(path: Path):
    res = compile_file(path)
    assert res.ok, [d.message for d in res.diagnostics]
    return res.module.commitments[0], res.module.vocabulary


def test_carry_is_proved_with_phases_barriers_and_priority():
    res = checked(CARRY, CheckOptions(loss=0))
    assert res.complete and len(res.properties) == 10  # with late (issue 11) and progress
    assert {p.name: p.status for p in res.properties} == dict.fromkeys(
        (p.name for p in res.properties), "proved"
    )


#: seeded bug -> (the property it breaks, a phrase of the verdict)
BUGS = {
    "carry_no_priority": ("completeness", "conflict"),
    "carry_parallel": ("completeness", "missing reaction"),
    "carry_barrier_never": ("reachability", "done"),
}


@pytest.mark.parametrize("bug", sorted(BUGS))
def test_seeded_bugs_are_refuted(bug):
    path = HERE / "phases" / f"{bug}.rb"
    res = checked(path, CheckOptions(loss=0))
    verdicts = {p.name: p for p in res.properties}
    prop, phrase = BUGS[bug]
    assert verdicts[prop].status == "violated", verdicts[prop]
    assert phrase in verdicts[prop].message
    assert [p.name for p in res.properties if p.status == "violated"] == [prop]


def test_the_model_keeps_phases_modulo_four_and_refuses_a_gap_of_two():
    c, _ = _commitment(CARRY)
    m = TeamModel(c, CheckOptions(loss=0))
    carrying, resting = m.index["carrying"], m.index["resting"]
    assert m.pos_ahead(carrying, 1, resting, 0) and m.pos_ahead(carrying, 0, resting, 3)
    assert m.pos_ahead(resting, 0, carrying, 0) and not m.pos_ahead(carrying, 0, resting, 0)
    assert m.pos_ahead(m.DONE, 0, resting, 2)  # an end state is ahead in any phase
    with pytest.raises(ValueError, match="two phases apart"):
        m.pos_ahead(carrying, 2, resting, 0)


# ------------------------------------------------------------------ SPIN

needs_spin = pytest.mark.skipif(
    shutil.which("spin") is None or shutil.which("gcc") is None, reason="no spin"
)
#: (case, fixture, loss): SPIN's verdicts, trail lengths and state counts are the checker's
SPIN_CASES = [
    ("carry-L0", CARRY, 0),
    ("carry-L1", CARRY, 1),
    ("pass_barrier-L1", HERE / "phases" / "pass_barrier.rb", 1),  # latches without phases
    ("pass_priority-L1", HERE / "phases" / "pass_priority.rb", 1),
    ("pass_priority_tie-L1", HERE / "phases" / "pass_priority_tie.rb", 1),
]
#: the asserted properties each case breaks (the rest SPIN must prove)
SPIN_REFUTES = {"pass_priority_tie-L1": ("completeness",)}


@pytest.mark.parametrize("name,path,loss", SPIN_CASES, ids=[c[0] for c in SPIN_CASES])
@pytest.mark.spin
@needs_spin
def test_spin_agrees_on_phases_barriers_and_priority(name, path, loss):
    """The exported model with phases (the phase in the message, the phase-shift
    canonical form) and barriers (latch masks) is the checker's: the same states, the
    same verdicts, the same shortest counterexamples (test_v_spin's comparison)."""
    from test_v_spin import test_spin_agrees_with_the_checker

    from relbeh_dsl.export.promela import ASSERTED

    opts = CheckOptions(loss=loss)
    res = checked(path, opts)
    assert tuple(p.name for p in res.violated if p.name in ASSERTED) == SPIN_REFUTES.get(name, ())
    test_spin_agrees_with_the_checker(name, path, opts)


@pytest.mark.parametrize("bug", sorted(b for b in BUGS if BUGS[b][0] == "completeness"))
@pytest.mark.spin
@needs_spin
def test_spin_refutes_the_seeded_bugs(bug):
    """SPIN finds the seeded bug's violation at the checker's shortest length (the
    checker's other verdicts on carry's model are cross-checked above)."""
    from test_v_spin import _spin

    from relbeh_dsl.export.promela import to_promela

    path, opts = HERE / "phases" / f"{bug}.rb", CheckOptions(loss=0)
    res = checked(path, opts)
    run = _spin(to_promela(commitment_of(path), opts), ("completeness",))
    assert run.violated and run.ticks == res.prop("completeness").length


@pytest.mark.parametrize(
    "path,entered",
    [(ROOT / "behaviours" / "pass.rb", True), (HERE / "phases" / "carry_barrier_never.rb", False)],
    ids=["pass", "carry_barrier_never"],
)
@pytest.mark.spin
@needs_spin
def test_spin_agrees_on_whether_done_is_entered(path, entered):
    """Reachability is a graph property of the checker; SPIN judges it for one state
    with the optional assertion "nobody is ever in done" (CHK_unreached_<s>): refuted
    for the pass, proved (on the checker's states) for the barrier nobody completes,
    the seeded bug the checker refutes with RB603."""
    from test_v_spin import _spin

    from relbeh_dsl.export.promela import to_promela

    opts = CheckOptions(loss=0)
    c = commitment_of(path)
    res = checked(path, opts)
    assert (res.prop("reachability").status == "proved") is entered
    done = TeamModel(c, opts).DONE
    run = _spin(to_promela(c, opts), (f"unreached_{done}",))
    assert run.complete and run.violated is entered
    if not entered:
        assert run.states == res.states


def test_compile_promela_exports_phases_and_barriers(capsys):
    """`relbeh compile --format promela` writes carry's model (it was refused, exit 2):
    the phase and latch fields, the positional "ahead", the phase shift at each tick."""
    from test_v_spin import _exported

    text = _exported(capsys, CARRY, "--loss", "1")
    for part in ("byte ph[2], kph[4]; byte lat[2], kb[4];", "#define POSAHEAD(", "cd = 255;"):
        assert part in text, part
    assert "kph" not in _exported(capsys, ROOT / "behaviours" / "pass.rb", "--loss", "1")


# ------------------------------------------------------------------ conformance


def _world(rng: np.random.Generator) -> ScriptedWorld:
    def script(w: ScriptedWorld, t: float) -> None:
        for r in w.robot_ids:
            for k, p in KEYS.items():
                w.set(r, k, bool(rng.random() < p))

    plans = {
        name: Plan(
            float(rng.integers(1, 6)) * DT, Status.SUCCESS if rng.random() < 0.9 else Status.FAILURE
        )
        for name in ("lift", "carryTo", "putDown", "hold")
    }
    w = ScriptedWorld(
        {"F": "defender", "B": "defender"},
        values={"F": {"self.leads": True}, "B": {"self.leads": False}},
        plans=plans,
        script=script,
    )
    script(w, 0.0)
    return w


def _run(c, vocabulary, stepper, seed: int, loss: float, delay: bool, crash: bool):
    rng = np.random.default_rng(seed)
    phases: set[int] = set()

    def observe(sim, _ns) -> None:
        phases.update(sim.ctx(r).phase for r in IDS)

    steps, bad, _ = run_conformance(
        c, vocabulary, stepper, _world(rng), IDS, seed, loss, delay, crash,
        crash_p=0.04, crash_seed=30_000, ticks=TICKS, observe=observe,
    )  # fmt: skip
    return steps, bad, phases


@pytest.mark.parametrize(
    "delay,crash", [(False, False), (True, False), (False, True)], ids=["plain", "delayed", "crash"]
)
def test_runtime_transitions_are_edges_of_the_extended_model(delay, crash):
    c, vocabulary = _commitment(CARRY)
    stepper = Stepper(TeamModel(c, CheckOptions(loss=None, reorder=delay, crash=crash)))
    total, problems, phases = 0, [], set()
    for seed in range(10):
        steps, bad, seen = _run(
            c, vocabulary, stepper, seed, 0.25 if seed % 2 else 0.0, delay, crash
        )
        total += steps
        problems += bad
        phases |= seen
    assert not problems, problems[:2]
    assert total > 300 and max(phases) >= 3, (total, phases)  # rests repeated: new phases
