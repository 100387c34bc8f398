"""``relbeh run --mcap`` and ``relbeh trace convert``: every channel read back with the
``mcap`` reader and checked against the run's own JSON Lines trace."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import jsonschema
import pytest
from mcap.reader import make_reader

from relbeh_cli.mcaplog import schemas as S
from relbeh_cli.mcaplog.writer import _encode, finite
from runtime.trace import read_trace

ROOT = Path(__file__).resolve().parents[2]


def _relbeh(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "relbeh_cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )


@pytest.fixture(scope="module")
def run_logs(tmp_path_factory) -> tuple[Path, Path]:
    """pass_dropout (messages lost) with both a trace and an MCAP log."""
    d = tmp_path_factory.mktemp("mcap")
    trace, log = d / "run.jsonl", d / "run.mcap"
    done = _relbeh("run", "scenarios/pass_dropout.toml", "--trace", trace, "--mcap", log)
    assert done.returncode == 0, done.stderr
    return trace, log


def _messages(log: Path) -> tuple[dict, dict, list]:
    with open(log, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        meta = [m for m in reader.iter_metadata() if m.name == "relbeh"]
        by_topic = defaultdict(list)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            by_topic[channel.topic].append((schema, channel, message, json.loads(message.data)))
    return summary, by_topic, meta


def test_every_channel_holds_what_the_trace_says(run_logs):
    trace, log = run_logs
    header, records = read_trace(trace)
    records = list(records)
    robots = [r["id"] for r in records[0]["robots"]]
    summary, by_topic, meta = _messages(log)

    assert len(meta) == 1 and meta[0].metadata["format"] == S.LOG_FORMAT
    assert meta[0].metadata["version"] == S.LOG_VERSION
    assert json.loads(meta[0].metadata["robots"]) == robots
    assert json.loads(meta[0].metadata["meta"]) == header["meta"]
    assert summary.statistics.channel_count == 4 + 2 * len(robots)
    # every channel is there and carries its versioned JSON schema
    topics = {c.topic: c for c in summary.channels.values()}
    expected = {"/ticks", "/radio", "/field/scene", "/tf"} | {
        f"/robots/{r}/{k}" for r in robots for k in ("state", "blackboard")
    }
    assert set(topics) == expected
    for c in topics.values():
        schema = summary.schemas[c.schema_id]
        assert schema.encoding == "jsonschema" and c.message_encoding == "json"
        body = json.loads(schema.data)
        assert body["title"] == schema.name
        if schema.name.startswith("relbeh."):
            version = {n: b for n, b in S.SCHEMAS.values()}[schema.name]["$id"].rsplit("/")[-1]
            assert body["$id"] == f"relbeh/{schema.name}/{version}" and version.isdigit()

    times = [r["t"] for r in records]
    radio = {m[3]["t"]: m[3] for m in by_topic["/radio"]}
    for msg in radio.values():
        jsonschema.validate(msg, S.RADIO_SCHEMA)
        assert [r["id"] for r in msg["robots"]] == robots
    assert [m[3]["t"] for m in by_topic["/ticks"]] == times
    assert [m[3]["tick"] for m in by_topic["/ticks"]] == list(range(len(times)))
    for i, rid in enumerate(robots):
        ticks = [r["robots"][i] for r in records]
        # state: a message where anything changed or something happened; it holds
        states = {m[3]["t"]: m[3] for m in by_topic[f"/robots/{rid}/state"]}
        assert times[0] in states
        held = None
        for t, tick in zip(times, ticks, strict=True):
            if t in states:
                held = states[t]
                assert held["events"] == tick["events"]
                assert held["ended"] == tick.get("ended", [])
            else:
                assert tick["events"] == [] and "ended" not in tick
            for k in ("commitment", "instance", "role", "state", "primitive", "status"):
                assert held[k] == tick[k], (rid, t, k)
            assert held["up"] == tick.get("up", True)
        # radio: a message on each tick with traffic (of any robot); totals add up
        totals = [0, 0, 0]
        for k, (t, tick) in enumerate(zip(times, ticks, strict=True)):
            counts = [tick["sent"], tick["lost"], tick["delivered"]]
            quiet = not any(
                x for r in records[k]["robots"] for x in (r["sent"], r["lost"], r["delivered"])
            )
            if quiet:
                assert t not in radio
                continue
            totals = [a + b for a, b in zip(totals, counts, strict=True)]
            msg = radio[t]["robots"][i]
            assert [msg["sent"], msg["lost"], msg["delivered"]] == counts
            assert [msg["total_sent"], msg["total_lost"], msg["total_delivered"]] == totals
        assert totals[1] > 0  # the dropout scenario loses messages: the channel shows it
        # blackboard: every tick, the robot's own entries
        bb = by_topic[f"/robots/{rid}/blackboard"]
        assert [m[3]["t"] for m in bb] == times
        jsonschema.validate(bb[-1][3], S.BLACKBOARD_SCHEMA)
        pose, stamp = bb[-1][3]["entries"]["self.pose"]
        assert len(pose) == 3 and 0 <= stamp <= times[-1]
    # the scene: a Foxglove SceneUpdate with the field, every robot and the ball first,
    # then one whenever a robot's label changes (with that robot only); every entity but
    # the field is locked to its own frame, which /tf moves every tick
    scenes = by_topic["/field/scene"]
    first = scenes[0][3]
    assert [e["id"] for e in first["entities"]] == ["field"] + [f"robot/{r}" for r in robots] + [
        "ball"
    ]
    labels = {}
    for _s, _c, message, body in scenes:
        jsonschema.validate(body, S.SCENE_UPDATE)
        for e in body["entities"]:
            stamp = e["timestamp"]
            assert stamp["sec"] * 10**9 + stamp["nsec"] == message.log_time
            if e["id"].startswith("robot/"):
                assert e["frame_id"] == e["id"] and e["frame_locked"] is True
                label = (e["texts"][0]["text"], e["metadata"])
                assert labels.get(e["id"]) != label  # sent because it changed
                labels[e["id"]] = label
    assert 1 < len(scenes) < len(times)  # states changed, but not every tick
    tfs = by_topic["/tf"]
    assert len(tfs) == len(times)
    for _s, _c, message, body in tfs:
        jsonschema.validate(body, S.FRAME_TRANSFORMS)
        assert [x["child_frame_id"] for x in body["transforms"]] == [
            f"robot/{r}" for r in robots
        ] + ["ball"]
        assert {x["parent_frame_id"] for x in body["transforms"]} == {"field"}
        stamp = body["transforms"][0]["timestamp"]
        assert stamp["sec"] * 10**9 + stamp["nsec"] == message.log_time
        q = body["transforms"][0]["rotation"]
        assert q["z"] ** 2 + q["w"] ** 2 == pytest.approx(1.0)


def test_logs_convert_to_the_trace_they_were_written_from(run_logs, tmp_path):
    trace, log = run_logs
    back = tmp_path / "back.jsonl"
    done = _relbeh("trace", "convert", log, back)
    assert done.returncode == 0, done.stderr
    assert back.read_bytes() == trace.read_bytes()
    # and JSON Lines -> MCAP -> JSON Lines is the identity too
    again, twice = tmp_path / "again.mcap", tmp_path / "twice.jsonl"
    assert _relbeh("trace", "convert", trace, again).returncode == 0
    done = _relbeh("trace", "convert", again, twice, "--output-format", "json")
    assert json.loads(done.stdout) == {
        "ok": True,
        "source": str(again),
        "target": str(twice),
        "to": "jsonl",
        "ticks": len(trace.read_text().splitlines()) - 1,
    }
    assert twice.read_bytes() == trace.read_bytes()
    # a diff reads either format
    assert _relbeh("diff", log, trace).returncode == 0


def test_bad_logs_are_refused_with_exit_2(run_logs, tmp_path):
    trace, log = run_logs
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(log.read_bytes()[: len(log.read_bytes()) // 2])
    foreign = tmp_path / "foreign.mcap"
    from mcap.writer import Writer

    with open(foreign, "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2")
        w.finish()
    for bad in (cut, foreign):
        done = _relbeh("trace", "convert", bad, tmp_path / "x.jsonl", "--output-format", "json")
        assert done.returncode == 2, done
        assert str(bad) in json.loads(done.stdout)["error"]["message"]
        assert not (tmp_path / "x.jsonl").exists()
    done = _relbeh("trace", "convert", trace, trace)
    assert done.returncode == 2 and "it is an input of this command" in done.stderr


def _field(ids: list[str]) -> dict:
    """The drawing meta of a small field with the robots ``ids``."""
    return {
        "field": {"length": 9, "width": 6, "margin": 0.5, "goal_width": 2, "goal_depth": 0.5},
        "robots": ids,
        "robot_radius": 0.25,
        "ball_radius": 0.11,
    }


def test_messages_are_json_without_nan_and_with_any_value():
    import numpy as np

    body = json.loads(_encode({"a": float("nan"), "b": (1.0, float("inf")), "c": np.float32(2)}))
    assert body == {"a": None, "b": [1.0, None], "c": 2.0}
    assert finite({"x": object}) == {"x": str(object)}
    assert json.loads(_encode({"s": {1, 2}}))["s"] in ("{1, 2}", "{2, 1}")


def test_hostile_robot_ids_stay_names(tmp_path):
    from relbeh_cli.mcaplog.reader import read_mcap
    from relbeh_cli.mcaplog.writer import McapLog

    ids = ['a/b"c', "<img src=x>", "ü%s%d"]
    field = _field(ids)
    log = McapLog.open(tmp_path / "h.mcap", {"scenario": "%s"}, ids, field)
    robots = [
        {
            "id": r,
            "commitment": "c%",
            "instance": None,
            "role": None,
            "state": "%d",
            "primitive": None,
            "status": "idle",
            "events": [],
            "sent": 0,
            "lost": 0,
            "delivered": 0,
        }
        for r in ids
    ]
    log.write({"t": 0.0, "robots": robots})
    log.write_scene(
        {
            "t": 0.0,
            "ball": [0.0, 0.0],
            "holder": None,
            "robots": [[r, 1.0, 2.0, 0.5, "c%", None, "%d", None, "idle"] for r in ids],
        }
    )
    log.commit()
    header, records = read_mcap(tmp_path / "h.mcap")
    assert header["meta"] == {"scenario": "%s"}
    assert [r["id"] for r in next(records)["robots"]] == ids
    _summary, by_topic, _ = _messages(tmp_path / "h.mcap")
    scene = by_topic["/field/scene"][0][3]
    texts = [e["texts"][0]["text"] for e in scene["entities"] if e["id"].startswith("robot/")]
    assert texts == [f"{r} %d" for r in ids]


def test_bodies_out_of_the_world_leave_tf_and_never_write_nan(tmp_path):
    """A robot or the ball thrown out of the world (a NaN or infinite pose) is left out
    of that tick's ``/tf``; the other frames keep their numbers, in full precision."""
    from relbeh_cli.mcaplog.writer import McapLog

    ids = ["r1", "r2", "r3"]
    field = _field(ids)
    log = McapLog.open(tmp_path / "o.mcap", {}, ids, field)
    nan, inf = float("nan"), float("inf")
    frames = [  # (t, poses, ball)
        (0.0, [(1.0, 2.0, 0.5), (-1.25, 0.123456789012, -3.0), (0.0, 0.0, 0.0)], (0.5, 0.25)),
        (0.1, [(1.0, 2.0, 0.5), (nan, 0.0, 0.0), (0.0, 0.0, inf)], (0.5, 0.25)),
        (0.2, [(1.0, 2.0, 0.5), (0.0, 1.0, 0.0), (0.0, 0.0, 0.0)], (inf, 0.0)),
    ]
    for t, poses, ball in frames:
        log.write_scene(
            {
                "t": t,
                "ball": list(ball),
                "robots": [
                    [r, *p, None, None, None, None, "idle"] for r, p in zip(ids, poses, strict=True)
                ],
            }
        )
    log.commit()
    _summary, by_topic, _ = _messages(tmp_path / "o.mcap")
    tfs = [body for *_, body in by_topic["/tf"]]
    assert [[x["child_frame_id"] for x in b["transforms"]] for b in tfs] == [
        ["robot/r1", "robot/r2", "robot/r3", "ball"],
        ["robot/r1", "ball"],
        ["robot/r1", "robot/r2", "robot/r3"],
    ]
    first = tfs[0]["transforms"]
    assert first[1]["translation"] == {"x": -1.25, "y": 0.123456789012, "z": 0.0}
    assert first[1]["rotation"]["z"] == pytest.approx(math.sin(-1.5))
    assert first[1]["timestamp"] == {"sec": 0, "nsec": 0}
    assert tfs[2]["transforms"][0]["timestamp"] == {"sec": 0, "nsec": 200_000_000}
    for *_, message, _body in by_topic["/tf"]:
        assert b"NaN" not in message.data and b"null" not in message.data
        assert b"Infinity" not in message.data
