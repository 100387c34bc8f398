"""The radio on its own: latency, loss, duplication, reordering, bursts, partitions,
crashes, addressing, counts. Statistical checks use many messages and wide bounds."""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np
import pytest

from runtime.radio import BurstLoss, Crash, Partition, Radio, RadioConfig

DT = 0.1


class P(NamedTuple):
    sender: str
    n: int


TEAMS = {"a": "blue", "b": "blue", "c": "blue", "x": "red"}


def _run(
    config: RadioConfig,
    ticks: int,
    send_every: int = 1,
    seed: int = 0,
    senders=("a",),
    to=None,
    dt=DT,
):
    """Send one message per sender every ``send_every`` ticks; collect arrivals per robot."""
    radio = Radio(config, dict(TEAMS), np.random.default_rng(seed))
    got: dict[str, list[tuple[float, P]]] = {r: [] for r in TEAMS}
    n = 0
    for k in range(ticks):
        now = round(k * dt, 9)
        radio.begin_tick(now, dt)
        for r in TEAMS:
            got[r].extend((now, p) for p in radio.deliver(r, now))
        if k % send_every == 0:
            for s in senders:
                n += 1
                radio.send(s, to, P(s, n), 10)
        radio.flush(now)
    return radio, got


def test_latency_is_drawn_from_the_range_and_nothing_arrives_in_its_own_tick():
    dt = 0.01  # fine ticks, to see the latency itself
    _, got = _run(RadioConfig(latency=(0.1, 0.2)), 5000, send_every=10, dt=dt)
    delays = np.array([t - (p.n - 1) * 10 * dt for t, p in got["b"]])
    assert len(delays) >= 495
    assert delays.min() >= 0.1 - 1e-9 and delays.max() <= 0.2 + dt + 1e-9
    assert 0.14 < delays.mean() < 0.17
    assert got["a"] == []  # never to oneself
    assert got["x"] == []  # nor to the other team


def test_loss_probability_is_per_copy():
    radio, got = _run(RadioConfig(loss=0.3), 4000)
    frac = len(got["b"]) / 4000
    assert 0.66 < frac < 0.74
    c = radio.counts["a"]
    assert c.sent == 4000
    assert c.lost + len(got["b"]) + len(got["c"]) + radio.in_flight() == 2 * 4000


def test_duplicates_arrive_twice():
    _, got = _run(RadioConfig(duplicate=0.5), 2000)
    ns = [p.n for _, p in got["b"]]
    dup = len(ns) - len(set(ns))
    assert 800 < dup < 1200


def test_reorder_lets_later_messages_overtake():
    _, got = _run(RadioConfig(reorder=0.3), 1000)
    ns = [p.n for _, p in got["b"]]
    inversions = sum(1 for x, y in itertools.pairwise(ns) if y < x)
    assert inversions > 100
    _, calm = _run(RadioConfig(latency=(0.1, 0.1)), 1000)
    calm_ns = [p.n for _, p in calm["b"]]
    assert calm_ns == sorted(calm_ns)


def test_burst_loss_clusters_losses():
    cfg = RadioConfig(burst=BurstLoss(mean_good=2.0, mean_bad=1.0, loss=1.0))
    _, got = _run(cfg, 6000, seed=3)
    arrived = {p.n for _, p in got["b"]}
    lost = [n not in arrived for n in range(1, 6001)]
    frac = sum(lost) / len(lost)
    assert 0.2 < frac < 0.45  # about mean_bad / (mean_good + mean_bad)
    # runs of losses are long (correlated), unlike independent loss of the same rate
    runs, cur = [], 0
    for x in lost:
        if x:
            cur += 1
        elif cur:
            runs.append(cur)
            cur = 0
    assert np.mean(runs) > 4


def test_partition_cuts_links_between_groups_for_its_window():
    cfg = RadioConfig(latency=(0.1, 0.1), partitions=(Partition(1.0, 2.0, (("a", "b"), ("c",))),))
    _, got = _run(cfg, 30)
    sent_c = sorted(round((p.n - 1) * DT, 9) for _, p in got["c"])
    assert all(not (1.0 <= t < 2.0) for t in sent_c)
    assert len(sent_c) == 19  # 30 sent, 10 inside the window, the last still in flight
    assert len(got["b"]) == 29  # same group: unaffected (the last one still in flight)


def test_crash_silent_and_deaf_robots():
    crash = RadioConfig(latency=(0.1, 0.1), crashes=(Crash("b", 1.0, 2.0),))
    radio, got = _run(crash, 30, senders=("a", "b"))
    assert all(not (1.0 <= t < 2.0) for t, _ in got["b"])  # a crashed robot hears nothing
    assert radio.is_down("b") is False
    sent_by_b = sorted(round((p.n - 1) // 2 * DT, 9) for _, p in got["a"] if p.sender == "b")
    assert all(not (1.0 <= t < 2.0) for t in sent_by_b)

    silent = RadioConfig(latency=(0.1, 0.1), crashes=(Crash("b", 1.0, None, silent=True),))
    _, got = _run(silent, 30, senders=("a", "b"))
    assert max(t for t, p in got["a"] if p.sender == "b") <= 1.0 + 1e-9
    assert max(t for t, _ in got["b"]) > 2.5  # it still hears

    deaf = RadioConfig(latency=(0.1, 0.1), crashes=(Crash("b", 1.0, None, deaf=True),))
    _, got = _run(deaf, 30, senders=("a", "b"))
    assert max(t for t, _ in got["b"]) <= 1.0 + 1e-9
    assert max(t for t, p in got["a"] if p.sender == "b") > 2.5  # it still speaks


def test_addressed_message_reaches_only_its_addressee():
    _, got = _run(RadioConfig(latency=(0.1, 0.1)), 10, to="c")
    assert got["b"] == [] and len(got["c"]) == 9


def test_counts_messages_and_bytes_per_second():
    radio, _ = _run(RadioConfig(latency=(0.1, 0.1), loss=0.5), 100, send_every=2)
    stats = radio.stats(10.0)
    st = stats["a"]
    assert st["sent"] == 50 and st["sent_bytes"] == 500
    assert st["messages_per_s"] == pytest.approx(5.0) and st["bytes_per_s"] == pytest.approx(50.0)
    received = stats["b"]["delivered"] + stats["c"]["delivered"]
    assert received + st["lost"] + radio.in_flight() == 2 * 50
    assert stats["b"]["received_bytes"] == 10 * stats["b"]["delivered"]


def test_same_seed_same_fates_different_seed_different():
    cfg = RadioConfig(loss=0.3, duplicate=0.2, reorder=0.2)
    a = _run(cfg, 300, seed=11)[1]["b"]
    b = _run(cfg, 300, seed=11)[1]["b"]
    c = _run(cfg, 300, seed=12)[1]["b"]
    assert a == b and a != c


def test_bad_config_is_rejected():
    with pytest.raises(ValueError):
        RadioConfig(loss=1.5)
    with pytest.raises(ValueError):
        RadioConfig(latency=(0.3, 0.1))


def test_arrivals_can_be_overridden_to_script_the_channel():
    class OneWay(Radio):
        """Everything to b is lost; everything else arrives exactly one tick later."""

        def arrivals(self, sender, dst, payload, now):
            return () if dst == "b" else (now + DT,)

    radio = OneWay(RadioConfig(), dict(TEAMS), np.random.default_rng(0))
    got = {r: [] for r in TEAMS}
    for k in range(10):
        now = round(k * DT, 9)
        radio.begin_tick(now, DT)
        for r in TEAMS:
            got[r].extend(radio.deliver(r, now))
        radio.send("a", None, P("a", k), 10)
        radio.flush(now)
    assert got["b"] == [] and [p.n for p in got["c"]] == list(range(9))
    assert radio.counts["a"].lost == 10
