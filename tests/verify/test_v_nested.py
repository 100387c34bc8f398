"""Compositional checking of nested commitments (issue 13; docs/verification.md,
"Nested commitments"): the inner commitment on its own as a bound instance, the outer
with the cell read as a primitive of free status; seeded bugs at each level; SPIN on
the bound inner model (the outer is a shipped behaviour, so test_v_spin covers it)."""

from __future__ import annotations

import shutil
import time

import pytest
from test_v_conformance import TeamObserver
from v_helpers import HERE, ROOT

from relbeh_dsl.compiler import compile_file
from relbeh_dsl.export.promela import ASSERTED, to_promela
from relbeh_dsl.verify import CheckOptions, check_commitment
from relbeh_dsl.verify.compose import (
    BOUND_ATOM,
    bound_variant,
    check_nested,
    inner_commitments,
    outcomes,
)
from runtime.commitment import SyncMsg
from runtime.stack import Stack
from runtime.trace import TickRecord

GG = ROOT / "behaviours" / "give_and_go.rb"
NESTED = HERE / "nested"


def _module(path):
    res = compile_file(path)
    assert res.ok, [d.message for d in res.diagnostics]
    return res.module


def test_the_give_and_go_proves_compositionally_at_l1_within_ten_seconds():
    mod = _module(GG)
    (c,) = mod.commitments
    opts = CheckOptions(loss=1)
    t0 = time.process_time()
    outer = check_commitment(c, opts, str(GG), None, mod.vocabulary)
    inner = check_nested(c, opts, str(GG), mod.vocabulary)
    cpu = time.process_time() - t0
    assert outer.complete and outer.ok, [(p.name, p.status) for p in outer.properties]
    ((res, out),) = inner
    assert res.commitment == "give_and_go/pass" and res.complete and res.ok
    # what the outer may rely on: both ends reachable, time unbounded (the world may wait)
    assert out.done is not None and out.failed is not None and out.longest is None
    # the two robots' ends of one pass come at most the solitude bound apart
    solitude = res.prop("solitude")
    assert out.apart > 0 and f"{out.apart * 0.1:.1f}s" in solitude.message
    assert cpu < 10.0, f"{cpu:.1f} s CPU"


def test_the_bound_variant_replaces_only_the_setup_and_leaves_its_input_alone():
    (c,) = _module(GG).commitments
    ((outer, inner),) = list(inner_commitments(c))
    before = inner.model_copy(deep=True)
    bound = bound_variant(inner, outer)
    assert inner == before
    assert bound.name == "give_and_go/pass"
    assert [s.kind for s in bound.setup] == ["request", "accept"]
    assert all(s.condition.name == BOUND_ATOM for s in bound.setup)  # type: ignore[union-attr]
    same = ("roles", "initiator", "params", "states", "rules", "table", "tiebreak")
    assert all(getattr(bound, f) == getattr(inner, f) for f in same)


def test_without_the_tiebreak_the_outer_disagrees_on_free_cell_outcomes():
    mod = _module(NESTED / "gg_no_tiebreak.rb")
    c = mod.commitment("gg_no_tiebreak")
    res = check_commitment(c, CheckOptions(loss=0), "x", None, mod.vocabulary)
    assert [p.name for p in res.violated] == ["agreement"]
    ((inner, _),) = check_nested(c, CheckOptions(loss=0), "x", mod.vocabulary)
    assert inner.ok  # the bug is the outer's, not the pass's


def test_a_bug_in_the_inner_commitment_is_found_by_its_own_check():
    mod = _module(NESTED / "gg_inner_bug.rb")
    c = mod.commitment("gg_inner_bug")
    opts = CheckOptions(loss=0)
    assert check_commitment(c, opts, "x", None, mod.vocabulary).ok
    ((inner, _),) = check_nested(c, opts, "x", mod.vocabulary)
    assert inner.commitment == "gg_inner_bug/no_tiebreak"
    assert [p.name for p in inner.violated] == ["agreement"]
    assert inner.diagnostics and inner.diagnostics[0].code == "RB605"


def test_a_commitment_without_nested_cells_has_nothing_to_compose():
    mod = _module(ROOT / "behaviours" / "pass.rb")
    assert check_nested(mod.commitments[0], CheckOptions(loss=0), "x", mod.vocabulary) == []


def test_outcomes_agree_with_the_bound_checks_state_count():
    mod = _module(GG)
    ((outer, inner),) = list(inner_commitments(mod.commitments[0]))
    bound = bound_variant(inner, outer)
    for loss in (0, 1):
        opts = CheckOptions(loss=loss)
        res = check_commitment(bound, opts, "x", None, mod.vocabulary)
        out = outcomes(bound, opts, mod.vocabulary)
        assert out.states == res.states
        assert 0 < out.failed <= out.done  # type: ignore[operator]


@pytest.mark.spin
@pytest.mark.skipif(shutil.which("spin") is None or shutil.which("gcc") is None, reason="no spin")
def test_spin_agrees_on_the_bound_inner_model():
    from relbeh_dsl.verify.spin import run_spin

    mod = _module(GG)
    ((outer, inner),) = list(inner_commitments(mod.commitments[0]))
    bound = bound_variant(inner, outer)
    opts = CheckOptions(loss=1)
    res = check_commitment(bound, opts, "x", None, mod.vocabulary)
    run = run_spin(to_promela(bound, opts), tuple(ASSERTED), opt="-O0", hash_bits=20)
    assert not run.violated and run.complete
    assert run.states == res.states


def test_relbeh_check_reports_the_inner_result_and_its_outcomes(tmp_path):
    import json
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "relbeh_cli", "check", str(GG), "--loss", "0"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert "give_and_go/pass" in out.stdout and "as its outer's cell: done" in out.stdout
    js = subprocess.run(
        [
            sys.executable,
            "-m",
            "relbeh_cli",
            "check",
            str(GG),
            "--loss",
            "0",
            "--output-format",
            "json",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    doc = json.loads(js.stdout)
    assert doc["ok"] is True
    assert [r["commitment"] for r in doc["results"]] == ["give_and_go", "give_and_go/pass"]
    assert doc["nested"][0]["commitment"] == "give_and_go/pass"


# ---------------------------------------------------------------- conformance, outer level


class _LevelRadio:
    """The radio as one level sees it: only the sync messages whose instance ``keep``
    accepts are recorded as sent and counted as on the air."""

    def __init__(self, radio, keep) -> None:
        self._radio, self._keep = radio, keep

    def _other(self, payload) -> bool:
        return type(payload) is SyncMsg and not self._keep(payload.instance)

    @property
    def send(self):
        return self._radio.send

    @send.setter
    def send(self, record) -> None:
        real = self._radio.send

        def send(sender, to, payload, nbytes):
            if self._other(payload):
                return real(sender, to, payload, nbytes)
            return record(sender, to, payload, nbytes)

        self._radio.send = send

    @property
    def _inbox(self):
        return {
            r: [e for e in box if not self._other(e[2])] for r, box in self._radio._inbox.items()
        }


class _OuterSim:
    """A simulation as seen from the bottom level of every robot's stack."""

    def __init__(self, sim) -> None:
        self._sim = sim
        self.radio = _LevelRadio(sim.radio, lambda inst: "/" not in inst)

    def relational(self, robot):
        rel = self._sim.relational(robot)
        return rel.levels[0] if isinstance(rel, Stack) else rel

    def ctx(self, robot):
        return self.relational(robot).ctx


def _outer_view(sim, rec):
    """The tick record with each robot's bottom-level instance and ends only."""
    rows = []
    for row in rec.robots:
        base = sim.relational(row.id).levels[0]
        ended = tuple(e for e in row.ended if "/" not in e.instance)
        rows.append(row._replace(instance=base.instance, ended=ended))
    return TickRecord(rec.t, tuple(rows))


@pytest.mark.parametrize("delay,crash", [(False, False), (True, False), (False, True)])
def test_the_outer_level_of_the_runtime_takes_only_edges_of_the_outer_model(delay, crash):
    """The real runtime's stack, random sensed values and primitive outcomes (so random
    inner outcomes), loss, duplication, reordering, crashes: every tick of the bottom
    level maps to a successor in the outer model, the one the compositional proof
    checks (the nested cell read as a primitive of free status)."""
    import numpy as np
    from test_v_conformance import _world, run_conformance

    from relbeh_dsl.verify.explore import Stepper
    from relbeh_dsl.verify.team import TeamModel

    mod = _module(GG)
    (c,) = mod.commitments
    stepper = Stepper(TeamModel(c, CheckOptions(loss=None, reorder=delay, crash=crash)))
    robots = {"k": "defender", "r": "attacker"}
    total, problems, nested = 0, [], 0
    for seed in range(12):
        rng = np.random.default_rng(seed)

        def observe(sim, _ns):
            nonlocal nested
            nested += any(sim.relational(r).depth() > 1 for r in robots)

        steps, bad, _ = run_conformance(
            c, mod.vocabulary, stepper, _world(rng, robots), tuple(robots), seed,
            0.25 if seed % 2 else 0.0, delay, crash, crash_p=0.03, crash_seed=30_000,
            ticks=80, observe=observe, make_observer=lambda m, sim, ids: TeamObserver(
                m, _OuterSim(sim), ids
            ),
            view=_outer_view,
        )  # fmt: skip
        total += steps
        problems += bad
    assert not problems, problems[:2]
    assert total > 200 and nested > 50  # the inner passes ran in many conforming ticks


# ---------------------------------------------------------------- conformance, inner level

INNER = "a#1/out@0"  # the pass out of the first attack: a kicks (robot A of the model)


class _Idle:
    """A robot with no level for the inner instance yet: idle, with the bound request
    it kept, if any (what the model has as a pending request)."""

    cur = None
    ctx = None
    last_end_at = -1e18

    def __init__(self, kept, cc) -> None:
        from runtime.commitment import _Pending

        self.pending = {INNER: _Pending(cc, kept)} if kept is not None else {}
        # a copy of the kept request still on the air is stale, as the seq filter says
        self.last_seq = {kept.sender: kept.seq} if kept is not None else {}


class _InnerSim:
    """A simulation as seen from one inner instance (INNER) of every robot's stack."""

    def __init__(self, sim, cc) -> None:
        self._sim, self._cc = sim, cc
        self.radio = _LevelRadio(sim.radio, lambda inst: inst == INNER)

    def relational(self, robot):
        stack = self._sim.relational(robot)
        for k, rel in enumerate(stack.levels):
            b = stack.bound[k]
            if b is not None and b.instance == INNER:
                return rel if rel.cur is not None else _Idle(b.request, self._cc)
        return _Idle(stack.kept.get(INNER), self._cc)

    def ctx(self, robot):
        return self.relational(robot).ctx


def _inner_view(sim, rec):
    """Rows with the inner instance while a robot runs it; a level abandoned by its
    outer ends the comparison (the bound model has no such end: the outer's proof
    covers it)."""
    rows = []
    for row in rec.robots:
        stack = sim.relational(row.id)
        mine = any(b is not None and b.instance == INNER for b in stack.bound)
        ended = tuple(e for e in row.ended if e.instance == INNER)
        inst = INNER if mine or ended else None
        if any(e.reason == "outer_left" for e in ended):
            inst = "abandoned"
        rows.append(row._replace(instance=inst, ended=ended))
    return TickRecord(rec.t, tuple(rows))


@pytest.mark.parametrize("delay", [False, True])
def test_the_inner_level_of_the_runtime_takes_only_edges_of_the_bound_model(delay):
    """The first pass of each run, as every robot's stack runs it (bound setup, kept
    requests, random primitive outcomes, loss, duplication, hold-back), maps to the
    bound variant's model after every tick, until an outer abandons it."""
    import numpy as np
    from test_v_conformance import _world, run_conformance

    from relbeh_dsl.verify.explore import Stepper
    from relbeh_dsl.verify.team import TeamModel
    from runtime.compiled import CompiledCommitment
    from runtime.conditions import ConditionCompiler

    mod = _module(GG)
    (c,) = mod.commitments
    ((outer, inner),) = list(inner_commitments(c))
    bound = bound_variant(inner, outer)
    stepper = Stepper(TeamModel(bound, CheckOptions(loss=None, reorder=delay)))
    icc = CompiledCommitment(inner, ConditionCompiler(mod.vocabulary))
    robots = {"a": "defender", "b": "attacker"}
    total, problems, inner_ticks = 0, [], 0
    for seed in range(12):
        rng = np.random.default_rng(seed)

        def observe(sim, ns):
            nonlocal inner_ticks
            inner_ticks += any(loc[0] < stepper.graph.model.N for loc in ns[0])

        steps, bad, _ = run_conformance(
            c, mod.vocabulary, stepper, _world(rng, robots), tuple(robots), seed,
            0.25 if seed % 2 else 0.0, delay, False, crash_p=0.0, crash_seed=0,
            ticks=80, observe=observe,
            make_observer=lambda m, sim, ids: TeamObserver(m, _InnerSim(sim, icc), ids),
            view=_inner_view,
        )  # fmt: skip
        total += steps
        problems += bad
    assert not problems, problems[:2]
    assert total > 200 and inner_ticks > 50


# ---------------------------------------------------------------- a role set's row nests


def test_a_fixed_set_binds_the_inner_set_member_by_member_and_both_levels_prove():
    """tests/verify/rolesets/nested_squad.rb: ``runners = mates`` binds runners[k] to
    mates[k]; the outer (the cell a primitive of free status) and the bound inner (its
    set's members the acceptors) each prove at L=0 (and at L=1, 60 s of CPU: not here;
    docs/verification.md)."""
    mod = _module(HERE / "rolesets" / "nested_squad.rb")
    c = mod.commitment("squad")
    cell = next(t.commit for t in c.table if t.role == "mates[2]" and t.commit)
    assert cell.binding == (
        ("leader", "lead"),
        ("runners[1]", "mates[1]"),
        ("runners[2]", "mates[2]"),
    )
    opts = CheckOptions(loss=0)
    outer = check_commitment(c, opts, "x", None, mod.vocabulary)
    assert outer.complete and outer.ok, [(p.name, p.status) for p in outer.violated]
    ((res, out),) = check_nested(c, opts, "x", mod.vocabulary)
    assert res.commitment == "squad/spread" and res.complete and res.ok
    assert out.done is not None and out.failed is not None


# ---------------------------------------------------------------- --tolerance, both levels


@pytest.mark.slow  # two tolerance searches: about 6 s of CPU
def test_tolerance_searches_the_outer_and_each_bound_inner_and_reports_both(capsys):
    """gg_inner_bug's pass has no tiebreak: the outer survives loss, the bound inner's
    agreement fails even without it, and the nested commitment as a whole is only as
    tolerant as its weakest level."""
    import json

    from test_v_cli import cli

    code, out, _ = cli(
        capsys, "check", str(NESTED / "gg_inner_bug.rb"), "--tolerance", "--loss", "0",
        "--output-format", "json",
    )  # fmt: skip
    doc = json.loads(out)
    assert code == 0 and doc["ok"]
    outer, inner = doc["tolerance"]
    assert (outer["commitment"], inner["commitment"]) == (
        "gg_inner_bug",
        "gg_inner_bug/no_tiebreak",
    )
    assert outer["largest_loss"]["agreement"] not in (-1, 0)
    assert inner["largest_loss"]["agreement"] == -1
    (nested,) = doc["nested"]
    assert nested["levels"] == ["gg_inner_bug", "gg_inner_bug/no_tiebreak"]
    for prop, val in nested["largest_loss"].items():
        vals = [outer["largest_loss"][prop], inner["largest_loss"][prop]]
        nums = [v for v in vals if v != "any"]
        assert val == (min(nums) if nums else "any"), prop


def test_the_nested_tolerance_is_the_smallest_level_and_any_only_if_all_are():
    from relbeh_cli.cmd_check import _nested_tolerance_text
    from relbeh_dsl.verify.tolerance import Tolerance, nested_tolerance

    a = Tolerance("gg", CheckOptions(loss=1), {"agreement": "any", "inform": 2, "late": "any"})
    b = Tolerance("gg/pass", CheckOptions(loss=1), {"agreement": 1, "inform": -1, "late": "any"})
    got = nested_tolerance([a, b])
    assert (got["agreement"], got["inform"], got["late"]) == (1, -1, "any")
    assert got["trap"] == -1  # a property no level reported is not claimed
    text = _nested_tolerance_text("gg", [a, b])
    assert "gg with its inner commitments (gg, gg/pass)" in text
    assert "inform        largest loss: fails even without loss" in text
    assert "late          largest loss: any loss" in text
