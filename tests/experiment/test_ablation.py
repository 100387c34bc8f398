"""Ablations on paired seeds (issue 16): paired seeds, paired differences, Shapley values."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from sweep_helpers import TINY

from runtime.sweep import ablation
from runtime.sweep.report import build_report
from runtime.sweep.runner import run_experiment
from runtime.sweep.spec import load_spec
from runtime.sweep.store import load_results

FACTORS = ("a", "b", "c")


def _game(value):
    """Points for every on/off combination of FACTORS and per-replicate metric columns;
    ``value(removed, r)`` is the metric of replicate r with ``removed`` removed."""
    points, cols = [], {"point": [], "replicate": [], "status": [], "m": []}
    combos = list(itertools.product([False, True], repeat=len(FACTORS)))
    for p, combo in enumerate(combos):
        points.append(dict(zip(FACTORS, combo, strict=True)))
        removed = {f for f, on in zip(FACTORS, combo, strict=True) if on}
        for r in range(40):
            cols["point"].append(p)
            cols["replicate"].append(r)
            cols["status"].append("ok")
            cols["m"].append(value(removed, r))
    return points, cols


def test_shapley_values_split_the_whole_gain_and_match_an_additive_game():
    gains = {"a": 0.1, "b": 0.3, "c": 0.0}
    points, cols = _game(lambda s, r: sum(gains[f] for f in s) + 0.01 * r)
    ab = ablation.build(points, cols, "m", dict.fromkeys(FACTORS, True))
    for f in FACTORS:  # additive: every measure of a factor is its own gain
        for per_rep in (ab.shapley(f), ab.one_at_a_time(f), ab.last_one(f)):
            assert np.allclose(per_rep, gains[f])
    # an interaction: b only helps once a is removed; Shapley splits it equally
    points, cols = _game(lambda s, r: 1.0 if {"a", "b"} <= s else 0.0)
    ab = ablation.build(points, cols, "m", dict.fromkeys(FACTORS, True))
    assert np.allclose(ab.shapley("a"), 0.5) and np.allclose(ab.shapley("b"), 0.5)
    assert np.allclose(ab.one_at_a_time("b"), 0.0) and np.allclose(ab.last_one("b"), 1.0)
    total = sum(ab.shapley(f) for f in FACTORS)
    assert np.allclose(total, ab.v(FACTORS) - ab.v([]))
    lines, _ = ablation.tables(ab, {"a": "alpha"})
    assert any(line.startswith("| alpha | +0.0 [+0.0, +0.0] | +100.0") for line in lines)


def test_an_ablation_needs_every_combination_once():
    points, cols = _game(lambda s, r: 0.0)
    with pytest.raises(ValueError, match="8 on/off combinations"):
        ablation.build(points[:-1], cols, "m", dict.fromkeys(FACTORS, True))
    with pytest.raises(ValueError, match="does not set"):
        ablation.build(points, cols, "m", {**dict.fromkeys(FACTORS, True), "d": True})


EXTRA = """
[report.ablation]
metric = "mean_speed"
[report.ablation.removed]
estimator = "kalman"
robot_speed = 0.0
"""


def test_paired_experiment_gives_every_point_the_same_seeds_and_an_ablation(
    tmp_path: Path,
) -> None:
    path = tmp_path / "paired.toml"
    text = TINY.format(trials=5).replace('metric = "mostly_moving"', 'metric = "mean_speed"')
    text = text.replace("seed = 11\n", "seed = 11\npaired = true\n")
    path.write_text(text.replace('stat = "proportion"', 'stat = "mean"') + EXTRA)
    spec = load_spec(path)
    run_experiment(spec, tmp_path / "o", executor="serial")
    _, table = load_results(tmp_path / "o")
    cols = table.to_pydict()
    by_point: dict[int, list[int]] = {}
    for p, s in zip(cols["point"], cols["seed"], strict=True):
        by_point.setdefault(p, []).append(s)
    assert len({tuple(v) for v in by_point.values()}) == 1  # paired: the same seeds
    assert len(set(by_point[0])) == 5
    md = build_report(tmp_path / "o").markdown
    assert "## Ablation: paired differences and Shapley values" in md
    assert "| estimator |" in md and "Sum of the Shapley values" in md
    assert (tmp_path / "o" / "tiny-ablation-mean_speed.png").exists()
    assert spec.model_copy(update={"paired": False}).digest() != spec.digest()


def test_unpaired_experiments_keep_the_digest_of_their_stored_results() -> None:
    import json

    root = Path(__file__).resolve().parents[2]
    stored = json.loads((root / "docs/results/firsthome/manifest.json").read_text())
    assert load_spec(root / "experiments/firsthome.toml").digest() == stored["spec_sha256"]
