"""The organisational layer (§3.2) in the language: `organisation { ... }` blocks choose
a robot's player role each tick, and with it its individual policy."""

from __future__ import annotations

from pathlib import Path

from relbeh_dsl.compiler import compile_file, compile_source
from runtime.engine import RobotSpec, Simulation
from runtime.field.run import build_specs
from runtime.field.scenario import load_scenario
from runtime.individual import RoleRule
from runtime.radio import RadioConfig
from runtime.scripted import ScriptedWorld

ROOT = Path(__file__).resolve().parents[2]

SOURCE = """
organisation {
  defender when on_own_half
  attacker
}

individual defender {
  goHome
}

individual attacker {
  wander
}
"""


def test_rules_compile_in_order_with_their_conditions() -> None:
    res = compile_source(SOURCE, "org.rb")
    assert res.ok, res.diagnostics
    org = res.module.organisation
    assert [c.player_role for c in org] == ["defender", "attacker"]
    assert org[0].condition.kind == "predicate" and org[0].condition.name == "on_own_half"
    assert org[1].condition.kind == "const" and org[1].condition.value is True


def test_unknown_player_role_and_second_block_are_reported() -> None:
    res = compile_source("organisation { defnder }\norganisation { attacker }", "org.rb")
    codes = sorted(d.code for d in res.diagnostics)
    assert codes == ["RB105", "RB120"]
    assert any("did you mean 'defender'" in n for d in res.diagnostics for n in d.notes)


def test_the_engine_follows_the_compiled_rules() -> None:
    module = compile_source(SOURCE, "org.rb").module
    rules = tuple(RoleRule(c.player_role, c.condition) for c in module.organisation)
    spec = RobotSpec(
        "a",
        "blue",
        "goalkeeper",
        (),
        None,
        module.vocabulary,
        policies=module.policies,
        role_rules=rules,
    )
    world = ScriptedWorld({"a": "goalkeeper"})
    sim = Simulation(world, [spec], RadioConfig(latency=(0.1, 0.1)), seed=0)
    world.set("a", "self.on_own_half", False)
    assert sim.step().robot("a").primitive == "wander"
    assert sim.ctx("a").player_role == "attacker"
    world.set("a", "self.on_own_half", True)
    assert sim.step().robot("a").primitive == "goHome"
    assert sim.ctx("a").player_role == "defender"


def test_scenario_robots_get_the_shipped_organisation() -> None:
    scenario = load_scenario(ROOT / "scenarios" / "pass.toml")
    modules = [
        compile_file(ROOT / "behaviours" / n).module
        for n in ("pass.rb", "soccer_policies.rb", "soccer_organisation.rb")
    ]
    specs = build_specs(scenario, modules)
    for spec in specs:
        assert [r.player_role for r in spec.role_rules] == ["goalkeeper", "defender", "attacker"]
        assert {p.player_role for p in spec.policies} == {"defender", "attacker", "goalkeeper"}
    # without an organisation block nothing changes: the scenario's roles stay fixed
    plain = build_specs(scenario, modules[:2])
    assert all(spec.role_rules == () for spec in plain)
