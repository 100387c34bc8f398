"""The behaviours beyond the thesis are variants, not copies (issue 16, review of issue
12): each is its thesis behaviour with only the lookup-table cells and the rules that
name a primitive changed, and ``pass_beyond`` keeps the commitment name ``pass`` that
the field trial kinds, the scenarios and the experiments know it by. (That the field
plays them exactly as the copies did was checked with bench/identity.py's recorders on
the beyond experiments and the pass_beyond scenario: the same rows, reports and trace
bytes for the same seeds.)"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from relbeh_dsl.compiler import compile_file
from relbeh_dsl.export.json_ir import module_json

ROOT = Path(__file__).resolve().parents[2]


def _ir(name: str) -> dict:
    res = compile_file(ROOT / "behaviours" / f"{name}.rb")
    assert res.ok, [d.message for d in res.diagnostics]
    (c,) = json.loads(module_json(res.module, spans=False))["commitments"]
    # rule ids start with the commitment's name: compare them without it
    for r in (*c["setup"], *c["rules"]):
        r["id"] = r["id"].removeprefix(c["name"] + ".")
    return c


def _cells(c: dict) -> dict:
    return {(t["role"], t["state"]): t["primitive"] for t in c["table"]}


@pytest.mark.parametrize(
    "beyond,thesis,name",
    [("pass_beyond", "pass", "pass"), ("integrated_pass_beyond", "integrated_pass_received", None)],
)
def test_a_behaviour_beyond_the_thesis_changes_only_primitives(beyond, thesis, name):
    new, old = _ir(beyond), _ir(thesis)
    assert new["base"] == old["name"]
    assert new["name"] == (name or beyond)
    for key in ("roles", "initiator", "params", "setup", "states", "tiebreak"):
        assert new[key] == old[key], key
    changed = {k for k, v in _cells(new).items() if _cells(old)[k] != v}
    assert changed == {("kicker", "preparing"), ("receiver", "intercept")}
    assert _cells(new).keys() == _cells(old).keys()
    # the rules into intercept and done name the primitives; every other rule is the base's
    rules = {r["id"]: r for r in old["rules"]}
    for r in new["rules"]:
        if r["target"] in ("intercept", "done"):
            assert r != rules.get(r["id"]), r["id"]
        else:
            assert r == rules[r["id"]], r["id"]
    assert sorted(r["id"] for r in new["rules"]) == sorted(rules)
