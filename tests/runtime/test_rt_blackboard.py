"""The blackboard: timestamps, ages, global variables queued for the radio."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.blackboard import Blackboard, peer_key
from runtime.radio import Crash, Radio, RadioConfig


def test_values_carry_their_stamp_and_age():
    bb = Blackboard("r1")
    bb.set("ball.distance", 1.5, 2.0)
    assert bb.get("ball.distance") == 1.5
    assert bb.entry("ball.distance").stamp == 2.0
    assert bb.age("ball.distance", 2.5) == pytest.approx(0.5)
    assert math.isinf(bb.age("ball.speed", 2.5))
    assert bb.get("ball.speed", "none") == "none"
    assert "ball.distance" in bb and "ball.speed" not in bb


def test_only_global_variables_are_queued_and_set_many_agrees_with_set():
    a, b = Blackboard("a"), Blackboard("b")
    for bb in (a, b):
        bb.declare_global("self.position")
    a.set("self.position", (1.0, 0.0), 1.0)
    a.set("ball.visible", True, 1.0)
    b.set_many({"self.position": (1.0, 0.0), "ball.visible": True}, 1.0)
    assert a.snapshot() == b.snapshot()
    assert a.drain_outbox() == b.drain_outbox() == [("self.position", (1.0, 0.0), 1.0)]
    assert a.drain_outbox() == []


def test_update_agrees_with_set_in_values_stamps_key_order_and_outbox():
    entries = {"a.x": (1, 0.5), "g.one": ((1.0, 2.0), 0.6), "b.y": (True, 0.7), "g.two": (3, 0.8)}
    a, b = Blackboard("a"), Blackboard("b")
    for bb in (a, b):
        bb.set("b.y", False, 0.1)  # an existing key keeps its place
        bb.declare_global("g.two")
        bb.declare_global("g.one")
    for key, (value, stamp) in entries.items():
        a.set(key, value, stamp)
    b.update(entries)
    assert list(a._data.items()) == list(b._data.items())
    assert a.drain_outbox() == b.drain_outbox() == [("g.one", (1.0, 2.0), 0.6), ("g.two", 3, 0.8)]
    b.update({"a.x": (2, 1.0)})  # no global key among them: nothing queued
    assert b.drain_outbox() == []


def test_peer_keys_name_the_sender():
    assert peer_key("r2", "self.position") == "self.position@r2"


def test_radio_rejects_faults_on_unknown_robots():
    with pytest.raises(ValueError, match="not in the run"):
        Radio(RadioConfig(crashes=(Crash("ghost", 1.0),)), {"a": "blue"}, np.random.default_rng(0))
