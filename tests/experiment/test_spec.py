"""Experiment files: validation names the key; seeds follow SeedSequence.spawn."""

from pathlib import Path

import numpy as np
import pytest
from sweep_helpers import run_cli, run_json, write_tiny

from runtime.sweep.runner import check_against_kind, plan, run_experiment
from runtime.sweep.seeding import trial_seed
from runtime.sweep.spec import SpecError, load_spec, parse_spec

BASE = {"name": "x", "title": "t", "kind": "ball_velocity"}


def errors_of(data: dict) -> list[str]:
    with pytest.raises(SpecError) as info:
        check_against_kind(parse_spec(data))
    return info.value.messages


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        ({**BASE, "trails": 3}, "trails: unknown key"),
        ({**BASE, "trials": 0}, "trials:"),
        ({**BASE, "name": "Has Space"}, "name:"),
        (
            {**BASE, "vary": {"mode": "random", "params": {"window": {"uniform": [1, 2]}}}},
            "vary.samples",
        ),
        ({**BASE, "vary": {"params": {"window": {"uniform": [1, 2]}}}}, "vary.params.window"),
        ({**BASE, "vary": {"params": {"window": []}}}, "vary.params.window"),
        (  # a list in random mode (the check was unreachable, after a raise)
            {**BASE, "vary": {"mode": "random", "samples": 2, "params": {"window": [1, 2]}}},
            "vary.params.window: random mode needs a distribution",
        ),
        ({**BASE, "params": {"windw": 3}}, "params.windw"),
        ({**BASE, "params": {"window": [3, 4]}}, "params.window: must be one value"),
        (
            {
                **BASE,
                "vary": {"mode": "random", "samples": 2, "params": {"window": {"uniform": [1]}}},
            },
            "vary.params.window: must be a list of values (grid) or a distribution",
        ),
        ({**BASE, "kind": "no_such_kind"}, "kind: unknown trial kind 'no_such_kind'"),
        (
            {**BASE, "report": {"rows": [{"label": "a", "metric": "nope", "stat": "mean"}]}},
            "report.rows.0.metric",
        ),
        (
            {**BASE, "report": {"rows": [{"label": "a", "metric": "mean_speed", "stat": "avg"}]}},
            "report.rows.0.stat",
        ),
        (
            {
                **BASE,
                "report": {"plots": [{"kind": "line", "metric": "mean_speed", "x": "window"}]},
            },
            "report.plots.0.x",
        ),
    ],
)
def test_bad_spec_names_the_key(data: dict, needle: str) -> None:
    assert any(needle in m for m in errors_of(data)), errors_of(data)


def test_grid_points_in_order_and_random_points_reproducible() -> None:
    spec = parse_spec(
        {
            **BASE,
            "params": {"duration": 2.0},
            "vary": {"params": {"window": [3, 5], "estimator": ["NA", "FL"]}},
        }
    )
    assert spec.points() == [
        {"duration": 2.0, "window": 3, "estimator": "NA"},
        {"duration": 2.0, "window": 3, "estimator": "FL"},
        {"duration": 2.0, "window": 5, "estimator": "NA"},
        {"duration": 2.0, "window": 5, "estimator": "FL"},
    ]
    rand = {
        **BASE,
        "vary": {
            "mode": "random",
            "samples": 5,
            "params": {"robot_speed": {"uniform": [0, 1]}, "window": {"randint": [2, 6]}},
        },
    }
    a, b = parse_spec(rand).points(), parse_spec(rand).points()
    assert a == b and len(a) == 5
    assert all(0 <= p["robot_speed"] <= 1 and 2 <= p["window"] <= 6 for p in a)
    assert parse_spec({**rand, "seed": 1}).points() != a


def test_trial_seeds_are_the_spawn_tree() -> None:
    root = np.random.SeedSequence(123)
    for p, child in enumerate(root.spawn(3)):
        for r, grandchild in enumerate(child.spawn(4)):
            expected = int(grandchild.generate_state(1, np.uint64)[0] >> np.uint64(1))
            assert trial_seed(123, p, r) == expected


def test_more_trials_keep_earlier_seeds(tmp_path: Path) -> None:
    spec = load_spec(write_tiny(tmp_path, trials=3))
    small = plan(spec, spec.points())
    big = plan(spec.with_trials(5), spec.points())
    assert set(small) <= set(big)
    seeds = {trial_seed(spec.seed, p, r) for p, r in big}
    assert len(seeds) == len(big)  # no two trials share a seed


def test_recorded_seeds_are_the_spawn_tree_whatever_the_batching(tmp_path: Path) -> None:
    spec = load_spec(write_tiny(tmp_path, trials=3))
    for size in (1, 5):
        out = run_experiment(spec, tmp_path / f"b{size}", executor="serial", batch_size=size)
        table = out.table.to_pydict()
        expected = [
            trial_seed(spec.seed, p, r)
            for p, r in zip(table["point"], table["replicate"], strict=True)
        ]
        assert table["seed"] == expected


def test_cli_bad_file_exits_2_with_the_key(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\ntitle = "t"\nkind = "ball_velocity"\n[params]\nwindw = 3\n')
    proc = run_cli("experiment", str(bad), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    assert "params.windw" in proc.stderr and "Traceback" not in proc.stderr
    code, payload = run_json("experiment", str(bad), "--out", str(tmp_path / "o"))
    assert code == 2 and payload["ok"] is False
    assert any("params.windw" in m for m in payload["error"]["messages"])
    toml_err = tmp_path / "broken.toml"
    toml_err.write_text("name = \n")
    proc = run_cli("experiment", str(toml_err))
    assert proc.returncode == 2 and "not valid TOML" in proc.stderr
    proc = run_cli("experiment", str(tmp_path / "missing.toml"))
    assert proc.returncode == 2 and "cannot read" in proc.stderr
    proc = run_cli("experiment", str(bad), "--dask", "nonsense")
    assert proc.returncode == 2 and "--dask" in proc.stderr
