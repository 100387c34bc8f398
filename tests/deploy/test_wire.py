"""The wire (issue 14 §4): compact versioned frames, authenticated per team; bad input
from the network gets nothing (dropped and counted, never raised into a robot), and
neither another team's robot, a replayed frame nor a forged `failed` joins, advances or
ends a commitment. Fuzzed over the same transport the robots use."""

from __future__ import annotations

import random
import struct
from pathlib import Path

import pytest
from harness import KEY, Clock, build, ends, run, warm_up
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime.commitment import SyncMsg
from runtime.deploy.transport import LocalHub, LocalTransport
from runtime.deploy.wire import (
    HEADER_SIZE,
    MAX_FRAME,
    Codec,
    Verifier,
    WireError,
    decode_body,
    encode_body,
    read_key,
)
from runtime.engine import VarMsg

HERE = Path(__file__).resolve().parent
FAST = HERE / "firsthome_fast.toml"
MEMBERS = frozenset({"a", "b"})

name = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=12).filter(
    lambda s: len(s.encode()) <= 64
)
finite = st.floats(-1e6, 1e6, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(
    name, name, name, name, name,
    st.lists(st.none() | name, max_size=5), st.none() | name,
    st.integers(0, 2**32 - 1), finite,
)  # fmt: skip
def test_sync_messages_survive_the_wire(c, i, s, r, state, roles, to, seq, stamp):
    m = SyncMsg(c, i, s, r, state, tuple(roles), to, seq, stamp)
    kind, body = encode_body(m)
    assert decode_body(kind, body) == m


@settings(max_examples=200, deadline=None)
@given(
    name,
    name,
    st.none() | st.booleans() | st.integers(-(2**63), 2**63 - 1) | finite | name
    | st.tuples(finite, finite) | st.tuples(finite, finite, finite),
    finite,
)  # fmt: skip
def test_global_variables_survive_the_wire(sender, key, value, stamp):
    m = VarMsg(sender, key, value, stamp)
    assert decode_body(*encode_body(m)) == m


def _frame(codec: Codec, state: str = "failed", sender: str = "a") -> bytes:
    return codec.encode(
        SyncMsg("firsthome", "a#1", sender, "agent1", state, ("a", "b"), None, 1, 1.0)
    )


def test_every_tampered_byte_is_refused_and_counted():
    codec = Codec("blue", KEY, boot=5)
    frame = _frame(codec)
    v = Verifier("blue", KEY, MEMBERS)
    for i in range(len(frame)):
        bad = bytearray(frame)
        bad[i] ^= 0x41
        with pytest.raises(WireError):
            v.open(bytes(bad), "a")
    assert v.accepted == 0 and sum(v.dropped.values()) == len(frame)
    assert v.dropped["auth"] > 0 and v.dropped["version"] == 1 and v.dropped["malformed"] >= 2


def test_truncated_oversized_wrong_version_and_strangers_are_counted_by_reason():
    codec = Codec("blue", KEY, boot=5)
    v = Verifier("blue", KEY, MEMBERS)
    frame = _frame(codec)
    cases = {
        "truncated": frame[: HEADER_SIZE + 3],
        "oversized": frame + b"\0" * 70000,
        "version": frame[:2] + bytes([9]) + frame[3:],
        "malformed": b"XX" + frame[2:],
    }
    for reason, bad in cases.items():
        with pytest.raises(WireError) as exc:
            v.open(bad, "a")
        assert exc.value.reason == reason
    with pytest.raises(WireError, match="stranger"):
        v.open(Codec("blue", KEY, 5).encode(VarMsg("z", "k", 1, 0.0)), "z")
    with pytest.raises(WireError, match="stranger"):  # a member's frame re-sent as another
        v.open(_frame(Codec("blue", KEY, 6)), "b")
    with pytest.raises(ValueError):  # nothing unsendable leaves a robot
        codec.encode(VarMsg("a", "k", float("nan"), 0.0))
    big = SyncMsg("c" * 64, "i" * 64, "a", "r" * 64, "s" * 64, ("x" * 64,) * 6, None, 1, 0.0)
    with pytest.raises(ValueError, match="too large"):
        codec.encode(big)
    assert len(_frame(codec)) < MAX_FRAME // 4  # compact: a sync frame is ~80 bytes


def test_another_teams_key_or_name_gets_nothing():
    v = Verifier("blue", KEY, MEMBERS)
    for codec in (Codec("blue", b"x" * 32, 1), Codec("red", KEY, 1)):
        with pytest.raises(WireError, match="auth"):
            v.open(_frame(codec), "a")


def test_replays_and_duplicates_are_refused_reordering_within_the_window_is_not():
    codec = Codec("blue", KEY, boot=100)
    v = Verifier("blue", KEY, MEMBERS)
    frames = [_frame(codec) for _ in range(70)]
    v.open(frames[5], "a")
    with pytest.raises(WireError, match="replay"):
        v.open(frames[5], "a")  # the same frame again (a duplicate or a replay)
    v.open(frames[2], "a")  # late, never seen, within the window: accepted
    v.open(frames[69], "a")
    with pytest.raises(WireError, match="replay"):
        v.open(frames[3], "a")  # more than 64 behind the newest
    older = Codec("blue", KEY, boot=99)  # a frame of the robot's previous life
    with pytest.raises(WireError, match="replay"):
        v.open(_frame(older), "a")
    v.open(_frame(Codec("blue", KEY, boot=101)), "a")  # the robot restarted: a new life
    assert v.dropped["replay"] == 3


def test_the_key_comes_from_a_file_or_the_environment(tmp_path):
    p = tmp_path / "k"
    p.write_bytes(b"0123456789abcdef0123\n")
    assert read_key(str(p), {}) == b"0123456789abcdef0123"
    assert read_key(None, {"RELBEH_TEAM_KEY": "ab" * 16}) == bytes([0xAB]) * 16
    with pytest.raises(ValueError, match="at least 16 bytes"):
        read_key(None, {})


def _local_team(overrides=()):
    hub = LocalHub()
    clock = Clock()
    team = build(
        FAST, lambda n: LocalTransport(hub, n, clock=clock), clock=clock, overrides=overrides
    )
    return hub, team


def test_a_forged_failed_a_replayed_frame_and_another_team_change_nothing():
    # the same run twice: once clean, once with an attacker injecting frames every tick
    hub, team = _local_team()
    clean = run(team, 40)

    hub, team = _local_team()
    nodes = team.nodes
    captured: list[bytes] = []
    real_send = nodes["agent2"].transport.send

    def tap(frame, to=None):
        captured.append(frame)
        real_send(frame, to)

    nodes["agent2"].transport.send = tap
    intruder = Codec(team.team.name, b"not the team key!", 1)
    other_team = Codec("red", b"r" * 32, 1)

    def attack(k: int) -> None:
        inbox = hub.members["agent1"].inbox
        for state in ("failed", "done", "accept"):
            msg = SyncMsg("firsthome", "agent1#1", "agent2", "agent2", state,
                          ("agent1", "agent2"), None, 99, k * 0.1)  # fmt: skip
            inbox.put("agent2", intruder.encode(msg))
            inbox.put("agent2", other_team.encode(msg))
        for old in captured[:3]:
            inbox.put("agent2", old)  # replays of agent2's own frames

    attacked = run(team, 40, between=attack)
    key = lambda recs: [(r.robots[0].state, r.robots[0].primitive) for r in recs]  # noqa: E731
    assert key(attacked["agent1"]) == key(clean["agent1"])
    outcome = {r: [(e.outcome, e.reason) for e in es] for r, es in ends(attacked).items()}
    assert outcome["agent1"][0] == ("done", "both_ended")
    d = nodes["agent1"].verifier.dropped
    assert d["auth"] >= 40 * 6 and d["replay"] > 0


def test_a_fuzzing_sender_on_the_zenoh_transport_never_stalls_a_robot(tmp_path):
    pytest.importorskip("zenoh")
    import socket
    import time

    from runtime.deploy.transport import ZenohTransport

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    hub_ep = f"tcp/127.0.0.1:{port}"
    made = []

    def transport(n: str):
        listen = [hub_ep] if n == "world" else ["tcp/127.0.0.1:0"]
        t = ZenohTransport("blue", n, listen, [] if n == "world" else [hub_ep], clock=time.time)
        made.append(t)
        return t

    team = build(FAST, transport)
    nodes = team.nodes
    fuzzer = ZenohTransport("blue", "fuzz", ["tcp/127.0.0.1:0"], [hub_ep], clock=time.time)
    made.append(fuzzer)
    rng = random.Random(14)
    good = _frame(Codec("blue", KEY, 7), sender="agent2")
    sent = [0]

    def fuzz(k: int) -> None:
        for _ in range(30):
            kind = rng.randrange(5)
            if kind == 0:
                f = rng.randbytes(rng.randrange(0, 200))
            elif kind == 1:
                f = good[: rng.randrange(len(good))]
            elif kind == 2:
                b = bytearray(good)
                b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
                f = bytes(b)
            elif kind == 3:
                f = good[:2] + bytes([rng.randrange(256)]) + good[3:]
            else:
                f = rng.randbytes(70000)
            fuzzer.send_as(rng.choice(["agent1", "agent2", "world", "x"]), f)
            sent[0] += 1

    try:
        warm_up(team, time.sleep)
        recs = run(team, 40, between=fuzz)
    finally:
        for t in made:
            t.close()
    outcome = {r: [(e.outcome, e.reason) for e in es] for r, es in ends(recs).items()}
    assert outcome["agent1"][:1] == [("done", "both_ended")], outcome
    assert outcome["agent2"][:1] == [("done", "both_ended")], outcome
    dropped = sum(sum(n.verifier.dropped.values()) for n in nodes.values())
    assert dropped > 100 and sent[0] > 0
    # the ticks kept running despite the flood (a loaded machine may skip a few)
    assert all(n.times.skipped <= 10 for n in nodes.values())


def test_frame_cost_is_small():
    import time

    codec, v = Codec("blue", KEY, 1), Verifier("blue", KEY, MEMBERS)
    msgs = [SyncMsg("firsthome", "a#1", "a", "agent1", "gohome", ("a", "b"), None, i, i * 0.1) for i in range(2000)]  # fmt: skip
    t0 = time.perf_counter()
    frames = [codec.encode(m) for m in msgs]
    t1 = time.perf_counter()
    for f in frames:
        v.open(f, "a")
    t2 = time.perf_counter()
    assert (t1 - t0) / 2000 < 200e-6 and (t2 - t1) / 2000 < 200e-6  # generous: a loaded CI
    assert struct.calcsize("!2sBBQQ") == HEADER_SIZE
