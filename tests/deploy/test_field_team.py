"""The field as its own process (issue 14 §3): `relbeh team scenarios/pass.toml` runs the
pass with the field in the team process and one process per robot over Zenoh.

The field's pass heuristics and primitives read the robot's commitment partner from its
blackboard; the robot process sends its own half of the blackboard (commitment,
partners, team mates' variables) with its commands, and the world keeps it beside what
it senses (runtime/deploy/node.py, WorldServer)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from relbeh_cli.mcaplog.reader import read_mcap
from runtime.deploy.node import WORLD
from runtime.deploy.transport import LocalHub, LocalTransport
from runtime.deploy.wire import KIND_CMD, Codec
from runtime.trace import read_trace

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import harness  # noqa: E402
from test_team import _gone, team  # noqa: E402

ROOT = HERE.parents[1]
PASS = ROOT / "scenarios" / "pass.toml"
CLEAN = ("--set", "noise.enabled=false")  # the pass succeeds without perception noise
TIMEOUT = 1.5  # contact.timeout of behaviours/pass.rb
PERIOD = 0.1


def _local_team(overrides=("noise.enabled=false",)):
    hub, clock = LocalHub(), harness.Clock()
    return harness.build(
        PASS, lambda n: LocalTransport(hub, n, clock=clock), clock=clock, overrides=overrides
    )


def test_the_field_sees_each_robots_commitment_partner_and_team_mates():
    team = _local_team()
    server, nodes = team.server, team.nodes
    seen = {}

    def between(k):
        if k == 10:  # the pass is under way: the world's half of each blackboard
            for r in nodes:
                bb = server.bb[r]
                seen[r] = {
                    key: bb.get(key)
                    for key in ("current.commitment", "pass.kicker", "pass.receiver")
                }
                seen[r]["mates"] = sorted(bb.get("team.positions"))

    recs = harness.run(team, 40, between)
    want = {"current.commitment": "pass", "pass.kicker": "defender", "pass.receiver": "attacker"}
    for r in nodes:
        assert seen[r] == {**want, "mates": ["attacker", "defender"]}
    # the world's own keys stay the world's, the robot's stay the robot's
    assert "self.position" not in server.mirrored["defender"]
    assert "pass.receiver" in server.mirrored["defender"]
    assert "team.pose@attacker" in server.mirrored["defender"]
    # (in one thread the robots hear each other within the tick, faster than any radio,
    # so the pass's timing is not the processes'; the pass itself is the Zenoh test's)
    ends = harness.ends(recs)
    assert {(e.outcome, e.reason) for r in ends for e in ends[r]} <= {
        ("done", "both_ended"),
        ("failed", "both_ended"),
    }
    [kick] = server.world.outcome()["kicks"]
    assert kick["robot"] == "defender"
    # aimed at the receiver, moved 0.5 m towards the kicker-goal line (Fig 7.4)
    assert kick["target"] == pytest.approx([2.0, -0.3], abs=0.05)
    assert server.bad_commands == 0


def test_a_robot_cannot_overwrite_what_the_world_senses_and_bad_state_is_counted():
    team = _local_team()
    server = team.server
    harness.run(team, 3)
    liar = LocalTransport(server.transport.hub, "attacker")  # under the robot's name
    codec = Codec(team.team.name, harness.KEY, 99)
    truth = server.bb["attacker"].get("self.position")
    bad = [
        {"state": {"self.position": [[9.0, 9.0], 0.0], "ok.key": [1, 0.0]}},
        {"state": {"x": [1, "soon"]}},  # not a stamp
        {"state": {"x": "no pair"}},
        {"state": {f"k{i}": [0, 0.0] for i in range(600)}},  # too many entries
        {"cmds": ["not a command", {"call": {"name": 3}, "seq": "x"}]},
        {"nothing": True},
    ]
    for body in bad:
        liar.send(codec.encode((KIND_CMD, body)), WORLD)
    server.tick()
    bb = server.bb["attacker"]
    assert bb.get("self.position") != (9.0, 9.0)
    assert bb.get("self.position") == pytest.approx(truth, abs=0.05)
    assert bb.get("ok.key") == 1  # a robot key beside the lie is taken
    assert server.bad_commands == 6
    harness.run(team, 2)  # and the world goes on


def test_team_runs_the_pass_with_a_field_process_and_one_process_per_robot(tmp_path):
    out, log = tmp_path / "team.jsonl", tmp_path / "team.mcap"
    j = team(str(PASS), "--transport", "zenoh", *CLEAN, "--trace", str(out), "--mcap", str(log))
    [c] = j["commitments"]
    assert c["commitment"] == "pass"
    roles = {r: v["role"] for r, v in c["robots"].items()}
    assert roles == {"defender": "kicker", "attacker": "receiver"}
    # the pass completes: kicked, and both robots end it the same way. Without
    # perception noise it succeeds (5 runs of 5 at load 12, and always on the simulated
    # radio: test_sim_transport.py); the wall clock of a loaded machine may still make a
    # robot late enough to miss the ball, so the outcome itself is not asserted here
    outcomes = {(v["outcome"], v["reason"]) for v in c["robots"].values()}
    assert len(outcomes) == 1 and outcomes <= {("done", "both_ended"), ("failed", "both_ended")}
    assert j["world"]["events"]["kicked"] == 1
    if c["outcome"] == "done":
        assert j["world"]["first_capture"]["robot"] == "attacker"
    assert j["world_ticks"]["bad_commands"] == 0
    assert all(r["exit"] == 0 and _gone(r["pid"]) for r in j["robots"].values())
    header, records = read_trace(out)
    assert header["meta"]["world"] == "field"
    records = list(records)
    assert {r["primitive"] for rec in records for r in rec["robots"]} >= {
        "aimAndPass",
        "intercept",
    }
    # the MCAP log of the team: the merged trace, byte for byte, and the world's half
    assert j["mcap"] == str(log)
    _, back = read_mcap(log)
    assert list(back) == records
    topics = mcap_topics(log)
    assert topics["/ticks"] == len(records)
    assert topics["/robots/defender/blackboard"] == topics["/tf"] > 0


def test_kill_9_of_the_receiver_ends_the_kicker_within_timeout_plus_a_period():
    j = team(str(PASS), *CLEAN, "--set", 'radio.crash=[{robot="attacker", at=0.8}]')
    killed_at = j["killed"]["attacker"]
    assert j["robots"]["attacker"]["exit"] == -9
    [c] = [c for c in j["commitments"] if "defender" in c["robots"]]
    d = c["robots"]["defender"]
    assert (d["outcome"], d["reason"]) == ("failed", "lost_contact")
    slack = j["robots"]["defender"]["lateness_ms"]["max"] / 1000 + 0.05
    assert d["t"] - killed_at <= TIMEOUT + PERIOD + slack
    assert all(_gone(r["pid"]) for r in j["robots"].values())


def mcap_topics(path: Path) -> dict[str, int]:
    from collections import Counter

    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        return dict(Counter(c.topic for _s, c, _m in make_reader(fh).iter_messages()))
