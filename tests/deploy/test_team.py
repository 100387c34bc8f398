"""One process per robot over Zenoh on localhost (issue 14 §5): two and three robot
processes complete their commitments; at 30 % injected loss they agree wherever
`relbeh check` proves agreement for that radio; after kill -9 of one robot every partner
ends within contact.timeout plus one decision period; no process outlives the team."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from runtime.trace import read_trace

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
FAST = HERE / "firsthome_fast.toml"
TRIO = HERE / "trio_fast.toml"
#: `relbeh check behaviours/firsthome.rb -L 2 --dup --crash` proves agreement for at most
#: two consecutive losses per direction (docs/verification.md); beyond that it makes no
#: claim, so the loss test asserts agreement only where the longest run stayed within it
PROVED_LOSS_RUN = 2
TIMEOUT = 1.5  # contact.timeout of firsthome.rb (the default)
PERIOD = 0.1

pytestmark = pytest.mark.skipif(
    __import__("importlib").util.find_spec("zenoh") is None, reason="eclipse-zenoh not installed"
)


def team(*args: str, timeout: float = 120) -> dict:
    r = subprocess.run(
        [sys.executable, "-m", "relbeh_cli", "team", *args, "--output-format", "json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=timeout,
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return json.loads(r.stdout)


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def _outcomes(j: dict) -> dict[str, tuple[str, str]]:
    [c] = [c for c in j["commitments"] if c["outcome"] != "none"] or j["commitments"]
    return {r: (v["outcome"], v["reason"]) for r, v in c["robots"].items()}


def test_two_robot_processes_complete_firsthome_and_leave_no_process(tmp_path):
    out = tmp_path / "team.jsonl"
    j = team(str(FAST), "--trace", str(out))
    assert _outcomes(j) == {"agent1": ("done", "both_ended"), "agent2": ("done", "both_ended")}
    assert all(r["exit"] == 0 for r in j["robots"].values())
    assert all(_gone(r["pid"]) for r in j["robots"].values())
    assert all(sum(r["dropped"].values()) == 0 for r in j["robots"].values())
    header, records = read_trace(out)
    assert header["meta"]["transport"] == "zenoh"
    assert header["meta"]["robots"] == ["agent1", "agent2"]
    rows = list(records)
    assert {r["id"] for rec in rows for r in rec["robots"]} == {"agent1", "agent2"}
    ts = [rec["t"] for rec in rows]
    assert ts == sorted(ts)


def test_three_robot_processes_complete_the_three_role_commitment():
    # on the wall clock, beside the rest of the suite, a late tick can make the trio's
    # formation time out (an outcome the protocol allows); every attempt must agree,
    # and one of three must complete
    for _ in range(3):
        j = team(str(TRIO))
        for c in j["commitments"]:
            if c["outcome"] == "none":
                continue  # never formed
            assert len({v["outcome"] for v in c["robots"].values()}) == 1, c
        done = [c for c in j["commitments"] if c["outcome"] == "done"]
        if done:
            break
    assert done and set(done[0]["robots"]) == {"lead", "a", "b"}


def test_at_30_percent_loss_they_agree_where_check_proves_agreement():
    j = team(str(FAST), "--set", "radio.loss=0.3", "--set", "stop.after=2.0")
    runs = [n for r in j["robots"].values() for n in r["max_loss_run"].values()]
    assert sum(r["injected_lost"] for r in j["robots"].values()) > 0  # loss was injected
    ended = [c for c in j["commitments"] if c["outcome"] != "none"]
    assert ended, j["commitments"]
    for c in ended:  # a commitment that failed under loss may be followed by another
        outcomes = {v["outcome"] for v in c["robots"].values()}
        if "none" in outcomes:  # cut short by the stop rule: a robot had not ended it yet
            continue
        if max(runs, default=0) <= PROVED_LOSS_RUN:
            assert len(outcomes) == 1, j["commitments"]
        else:  # beyond the proof: still both ended, and the protocol said how
            assert outcomes <= {"done", "failed"}


def test_after_kill_9_of_one_robot_its_partner_ends_within_timeout_plus_a_period(tmp_path):
    out = tmp_path / "team.jsonl"
    j = team(str(FAST), "--set", 'radio.crash=[{robot="agent2", at=0.7}]', "--trace", str(out))
    assert "agent2" in j["killed"] and j["robots"]["agent2"]["exit"] == -signal.SIGKILL
    killed_at = j["killed"]["agent2"]
    outcome, reason = _outcomes(j)["agent1"]
    assert (outcome, reason) == ("failed", "lost_contact")
    [c] = [c for c in j["commitments"] if "agent1" in c["robots"] and c["outcome"] != "none"]
    ended = c["robots"]["agent1"]["t"]
    # the partner's last stamp is at most the kill time; the wall clock adds scheduling
    # jitter on a loaded machine (the node's measured lateness bounds it)
    slack = j["robots"]["agent1"]["lateness_ms"]["max"] / 1000 + 0.05
    assert ended - killed_at <= TIMEOUT + PERIOD + slack
    assert all(_gone(r["pid"]) for r in j["robots"].values())


def test_killing_the_team_process_takes_its_robots_with_it():
    p = subprocess.Popen(
        [sys.executable, "-m", "relbeh_cli", "team", str(FAST), "--set", "duration=60",
         "--set", "stop.on=[]"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    pids = []
    deadline = time.monotonic() + 90
    while len(pids) < 2 and time.monotonic() < deadline:
        line = p.stderr.readline()
        if not line:
            break
        if " pid " in line:
            pids.append(int(line.rsplit(" ", 1)[1]))
    assert len(pids) == 2, "the team never started its robots"
    time.sleep(0.5)
    p.kill()  # kill -9: the team cannot clean up; the robots notice their parent is gone
    p.wait()
    deadline = time.monotonic() + 10
    while not all(_gone(pid) or _zombie(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert all(_gone(pid) or _zombie(pid) for pid in pids)


def _zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z"
    except OSError:
        return True
