"""The three-robot attack on the field (behaviours/attack3.rb, scenarios/attack3.toml):
the role set's heuristics as pure functions, and whole runs under the scenario's own
duration cap (20 s simulated) with the opponent in either lane."""

from __future__ import annotations

from pathlib import Path

import pytest

from relbeh_cli.cmd_run import run_file
from runtime.field.team_play import assign_positions, lane_clearance, most_open

ROOT = Path(__file__).resolve().parents[2]


def test_members_get_the_assignment_of_least_total_distance_ties_to_the_lower_member():
    spots = [(3.0, 1.2), (3.0, -1.2)]
    assert assign_positions([(2.0, -1.0), (2.0, 1.0)], spots) == (1, 0)
    assert assign_positions([(2.0, 1.0), (2.0, -1.0)], spots) == (0, 1)
    assert assign_positions([(0.0, 0.0), (0.0, 0.0)], spots) == (0, 1)  # a tie


def test_the_open_receiver_is_the_one_whose_lane_is_furthest_from_an_opponent():
    kicker, receivers = (-1.5, 0.6), [(3.0, 1.2), (3.0, -1.2)]
    assert lane_clearance(kicker, receivers[0], [(0.9, 0.95)]) < 0.1
    assert most_open(kicker, receivers, [(0.9, 0.95)]) == 1
    assert most_open(kicker, receivers, [(0.9, -0.45)]) == 0
    assert most_open(kicker, receivers, []) == 0  # nobody in the way: the first member


@pytest.mark.parametrize("lane_y", [0.95, -0.3])
def test_the_attack_forms_with_both_receivers_and_passes_away_from_the_opponent(lane_y):
    res = run_file(ROOT / "scenarios" / "attack3.toml", 1, (f"robots.opponent.home.1={lane_y}",))
    ends = [e for e in res.ends if e["commitment"] == "attack3" and e["outcome"] != "none"]
    assert sorted(e["role"] for e in ends) == ["kicker", "receivers[1]", "receivers[2]"]
    assert {e["outcome"] for e in ends} == {"done"}
    assert res.t_end <= 20.0 + 1e-9  # the scenario's duration
    kick = next(e for e in res.events if e["kind"] == "kicked")
    caught = next(e for e in res.events if e["kind"] == "captured" and e["t"] > kick["t"])
    # the ball went to the receiver on the far side of the opponent's lane
    assert caught["robot"] in ("left", "right")
    assert (caught["y"] > 0) == (lane_y < 0.3), caught
