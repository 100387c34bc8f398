"""Defined predicates (``predicate lost_grip = not has_ball``) are evaluated by the
checker, not free atoms: a counterexample never has ``has_ball`` and ``lost_grip``
both true, and its world atoms (printed per tick, text and JSON) are ones a replay can
script."""

from __future__ import annotations

from relbeh_dsl.compiler import compile_source
from relbeh_dsl.verify import CheckOptions, check_commitment
from relbeh_dsl.verify.trace import render_text

SOURCE = """
vocabulary v extends soccer {
  predicate lost_grip = not has_ball
}

behaviour grip {
  roles a, b
  initiator a

  setup {
    request when has_ball
    accept when a.state == request and not has_ball
  }

  loop {
    go after accept
  }

  switch {
    go when me == a and b.state == accept
    done from go when me == a and has_ball
    failed from go when me == a and lost_grip
  }

  tiebreak done

  table {
    states: go
    a: standBy
    b: standBy
  }
}
"""


def _compiled():
    res = compile_source(SOURCE, "grip.rb")
    assert res.ok, [d.message for d in res.diagnostics]
    (c,) = res.module.commitments
    return c, res.module.vocabulary


def test_a_defined_predicate_is_its_definition():
    c, vocab = _compiled()
    res = check_commitment(c, CheckOptions(loss=0), "grip.rb", vocabulary=vocab)
    assert res.prop("completeness").status == "proved"  # done and failed never both hold


def test_as_a_free_atom_it_gives_a_conflict_no_run_can_have():
    c, _ = _compiled()
    res = check_commitment(c, CheckOptions(loss=0), "grip.rb")  # no vocabulary: free atom
    p = res.prop("completeness")
    assert p.status == "violated" and "conflict" in p.message
    atoms = {tuple(a["atom"][:2]) for a in p.trace[-1]["robots"]["a"]["world"]}
    assert ("pred", "lost_grip") in atoms and ("pred", "has_ball") in atoms


def test_world_atoms_are_printed_per_tick():
    """Either robot may lose its grip here (no tiebreak): a done/failed split whose
    trace names the world atoms of every decision, in the definition's terms."""
    split = SOURCE.replace("  tiebreak done\n", "").replace(
        "failed from go when me == a and lost_grip", "failed from go when lost_grip"
    )
    res = compile_source(split, "grip.rb")
    (c,) = res.module.commitments
    p = check_commitment(c, CheckOptions(loss=0), "grip.rb", vocabulary=res.module.vocabulary)
    ticks = p.prop("agreement").trace
    assert ticks, p.prop("agreement").message
    text = render_text(ticks)
    assert "world: has_ball" in text and "world: not has_ball" in text
    worlds = [r["world"] for t in ticks for r in t["robots"].values() if r.get("world")]
    assert worlds and all("lost_grip" not in str(w) for w in worlds)  # atoms a replay sets
