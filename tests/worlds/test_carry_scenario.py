"""scenarios/carry.toml runs behaviours/carry.rb (the everyday-language issue's carrying
behaviour: repeatable phase, barriers, priority) in the scripted world: lift, carry,
rest, carry again, put down, both done."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CARRY = ROOT / "behaviours" / "carry.rb"


def test_the_carry_scenario_rests_once_and_ends_done_for_both():
    from relbeh_cli.cmd_run import run_file

    j = run_file(ROOT / "scenarios" / "carry.toml").to_json()
    [c] = [c for c in j["commitments"] if c["commitment"] == "carry"]
    assert c["outcome"] == "done" and set(c["robots"]) == {"front", "back"}
    for robot in ("front", "back"):
        states = [s for _t, _c, s, _p in j["changes"][robot] if s]
        i = states.index("resting")
        assert "carrying" in states[:i] and "carrying" in states[i:]  # the phase again
        assert states.index("lowering") > i
