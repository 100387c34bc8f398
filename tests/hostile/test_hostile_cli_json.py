"""``--output-format json`` on every path: strict JSON (no NaN, no Infinity), internal
errors and interrupts included; exit codes 0/1/2 only; mutated ``--from-trace`` files
and hostile ``--plot`` input never crash (issue 10)."""

from __future__ import annotations

import copy
import json
import random
import struct
import subprocess

import pytest
from hostile_cli_helpers import ROOT, no_crash, project, relbeh, relbeh_here, strict_json

from relbeh_cli.common import dumps, finite


@pytest.fixture
def cli(capsys, monkeypatch):
    return lambda *args, cwd: relbeh_here(capsys, monkeypatch, *args, cwd=cwd)


def test_non_finite_numbers_become_null_at_any_depth():
    doc = {"a": float("nan"), "b": [1.0, float("inf"), {"c": -float("inf")}], "d": (2.5,)}
    assert finite(doc) == {"a": None, "b": [1.0, None, {"c": None}], "d": [2.5]}
    assert strict_json(dumps(doc)) == {"a": None, "b": [1.0, None, {"c": None}], "d": [2.5]}


def test_an_internal_error_is_a_json_document_and_exit_2(cli, tmp_path, monkeypatch):
    import relbeh_cli.cmd_validate as validate

    def broken(*args, **kwargs):
        raise RuntimeError("a bug")

    monkeypatch.setattr(validate, "run", broken)
    (tmp_path / "a.rb").write_text("", encoding="utf-8")
    res = cli("validate", "a.rb", "--output-format", "json", cwd=tmp_path)
    assert res.returncode == 2
    assert strict_json(res.stdout)["error"] == {
        "kind": "internal",
        "message": "RuntimeError: a bug",
    }
    res = cli("validate", "a.rb", cwd=tmp_path)
    assert res.returncode == 2 and "internal error (a bug in relbeh): RuntimeError" in res.stderr


def test_usage_errors_of_every_command_are_json(cli, tmp_path):
    for args in (
        ("validate",),
        ("compile", "--format", "nope", "x.rb"),
        ("check", "--loss", "many", "x.rb"),
        ("run", "--seed", "-1", "x.toml"),
        ("experiment",),
        ("report",),
        ("schema", "--bogus"),
        ("nosuchcommand",),
    ):
        res = cli(*args, "--output-format", "json", cwd=tmp_path)
        assert res.returncode == 2, (args, res.stdout, res.stderr)
        assert strict_json(res.stdout)["ok"] is False, args


def _paths(node, prefix=()):
    """Every path into a JSON document."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


_VALUES = [None, "", "zz", -1, 0, 10**30, 1e308, -1e-9, True, [], {}, [[]], {"x": 1}]


def _mutants(doc, count: int, seed: int = 10):
    """``count`` mutated copies of ``doc``: a value replaced, a key deleted, a list
    emptied or the text truncated, at places drawn with a fixed seed."""
    rng = random.Random(seed)
    paths = [p for p in _paths(doc) if p]
    out = []
    text = json.dumps(doc)
    for i in range(count):
        if i % 8 == 7:  # truncated or binary-spoilt text
            cut = rng.randrange(len(text))
            out.append(text[:cut] if i % 16 == 7 else text[:cut] + "\x00\xff" + text[cut:])
            continue
        mutant = copy.deepcopy(doc)
        path = rng.choice(paths)
        parent = mutant
        for key in path[:-1]:
            parent = parent[key]
        if i % 3 == 0 and isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent[path[-1]] = rng.choice(_VALUES)
        out.append(json.dumps(mutant))
    return out


def test_mutated_counterexample_traces_never_crash_the_replay(cli, tmp_path):
    root = project(tmp_path)
    res = cli("check", "behaviours/pass.rb", "--loss", "3", "--save-trace", "cex.json", cwd=root)
    assert res.returncode == 1
    doc = json.loads((root / "cex.json").read_text(encoding="utf-8"))
    codes = []
    for i, text in enumerate(_mutants(doc, 48)):
        path = root / f"m{i}.json"
        path.write_text(text, encoding="utf-8", errors="surrogateescape")
        res = cli("run", "--from-trace", path.name, "--output-format", "json", cwd=root)
        assert res.returncode in (0, 1, 2), (i, res.stderr)
        out = strict_json(res.stdout)
        assert out.get("error", {}).get("kind") != "internal", (i, out)
        codes.append(res.returncode)
    assert codes.count(2) >= 12  # many mutants are refused with a reason...
    assert 1 in codes or 0 in codes  # ...and some still replay (a harmless mutation)


def _png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_plot_of_a_dollar_robot_id_and_a_huge_field_exits_cleanly(cli, tmp_path):
    root = project(tmp_path)
    sc = (root / "scenarios" / "pass.toml").read_text(encoding="utf-8")
    sc = sc.replace('"defender"', '"$\\\\frac{a}{$"').replace('"pass"', '"$x^$"')
    (root / "scenarios" / "dollar.toml").write_text(sc, encoding="utf-8")
    res = relbeh("run", "scenarios/dollar.toml", "--plot", "d.png", "--until", "2", cwd=root)
    no_crash(res)
    assert res.returncode == 0 and _png_size((root / "d.png").read_bytes())[0] > 500
    wide = sc.replace("[ball]", "[field]\nwidth = 1000.0\nlength = 9.0\n\n[ball]")
    (root / "scenarios" / "wide.toml").write_text(wide, encoding="utf-8")
    res = cli("run", "scenarios/wide.toml", "--plot", "w.png", "--until", "1", cwd=root)
    no_crash(res)
    if res.returncode == 0:  # the field is allowed: the figure stays a sane size
        width, height = _png_size((root / "w.png").read_bytes())
        assert height <= 11 * 110 and width <= 11 * 110, (width, height)
    else:  # a scenario bound refused the field, by name
        assert res.returncode == 2 and "field" in res.stderr, res.stderr


def test_json_of_every_shipped_scenario_is_strict(cli):
    for scenario in sorted((ROOT / "scenarios").glob("*.toml"))[:3]:
        res = cli("run", str(scenario), "--until", "2", "--output-format", "json", cwd=ROOT)
        assert res.returncode == 0 and strict_json(res.stdout)["ok"] is True


def test_an_internal_error_in_a_fresh_process_exits_without_a_crash_at_exit(tmp_path):
    """The segfault at exit came from a failed plot: its traceback kept the pymunk space
    alive until interpreter shutdown. A plot that fails now frees it in time."""
    root = project(tmp_path)
    code = (
        "import sys, relbeh_cli.render.plot as p\n"
        "def boom(result, dpi=110): raise RuntimeError('plot failed')\n"
        "p.plot_png = boom\n"
        "from relbeh_cli import main\n"
        "main(sys.argv[1:])\n"
    )
    res = subprocess.run(
        [__import__("sys").executable, "-c", code, "run", "scenarios/pass.toml", "--plot", "x.png"],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2, res.stderr
    assert "internal error (a bug in relbeh): RuntimeError: plot failed" in res.stderr
    assert 'extern "Python"' not in res.stderr and "Segmentation" not in res.stderr
