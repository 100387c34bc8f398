"""Golden IR per shipped behaviour (tests/golden/<name>.json, spans stripped so that a
comment edit does not churn them), the fmt round trip of every shipped file, and
byte-identical drawings.

Regenerate the golden files after an intended change of a behaviour or of the IR::

    RELBEH_UPDATE_GOLDEN=1 python -m pytest tests/compiler/test_compiler_golden.py

then review ``git diff tests/golden``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from comp_helpers import BEHAVIOURS, GOLDEN, ROOT, SHIPPED

from relbeh_dsl.compiler import CompileResult, compile_bytes, compile_source
from relbeh_dsl.export.graph import to_dot, to_mermaid
from relbeh_dsl.export.json_ir import module_json
from relbeh_dsl.fmt import format_file

UPDATE = os.environ.get("RELBEH_UPDATE_GOLDEN") == "1"
IDS = [p.stem for p in SHIPPED]


def compiled(path) -> CompileResult:
    """Compile under the repository-relative name, so golden files hold no local paths."""
    name = path.relative_to(ROOT).as_posix()
    return compile_bytes(path.read_bytes(), name, base_dir=path.parent)


def golden_text(path) -> str:
    result = compiled(path)
    assert result.ok, [(d.code, d.location, d.message) for d in result.diagnostics]
    return module_json(result.module, spans=False)


@pytest.mark.parametrize("path", SHIPPED, ids=IDS)
def test_golden_ir(path):
    target = GOLDEN / f"{path.stem}.json"
    text = golden_text(path)
    if UPDATE:
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text, encoding="utf-8")
    assert target.exists(), f"no golden file: run with RELBEH_UPDATE_GOLDEN=1 ({target})"
    expected = target.read_text("utf-8")
    assert json.loads(text) == json.loads(expected), f"IR of {path.name} changed"
    assert text == expected, "same IR, different bytes: key order or formatting changed"


def test_no_stale_golden_files():
    assert sorted(p.stem for p in GOLDEN.glob("*.json")) == sorted(IDS)


def test_golden_ir_matches_the_schema():
    from relbeh_dsl import ir

    for path in SHIPPED:
        data = json.loads((GOLDEN / f"{path.stem}.json").read_text("utf-8"))
        module = ir.Module.model_validate(data)  # spans are optional in the schema
        assert [c.name for c in module.commitments] == [c["name"] for c in data["commitments"]]


def _ir(text: str, name: str) -> dict:
    result = compile_source(text, name, base_dir=BEHAVIOURS)
    assert result.ok, [(d.code, d.location, d.message) for d in result.diagnostics]
    return json.loads(module_json(result.module, spans=False))


@pytest.mark.parametrize("path", SHIPPED, ids=IDS)
def test_fmt_round_trip_keeps_the_ir_and_is_idempotent(path):
    text = path.read_text("utf-8")
    result = compile_source(text, path.name, base_dir=BEHAVIOURS)
    once = format_file(result.syntax, text)
    twice = format_file(compile_source(once, path.name, base_dir=BEHAVIOURS).syntax, once)
    assert _ir(once, path.name) == _ir(text, path.name)
    assert twice == once
    # every comment is kept (the canonical order of sections may move one along with
    # its construct, e.g. a 'tiebreak' written last goes with the head)
    comments = sorted(ln.strip() for ln in text.splitlines() if ln.strip().startswith("#"))
    assert sorted(ln.strip() for ln in once.splitlines() if ln.strip().startswith("#")) == comments


@pytest.mark.parametrize("path", SHIPPED, ids=IDS)
def test_shipped_files_are_in_canonical_format(path):
    text = path.read_text("utf-8")
    result = compile_source(text, path.name, base_dir=BEHAVIOURS)
    assert format_file(result.syntax, text) == text, f"run: relbeh fmt {path}"


@pytest.mark.parametrize("path", SHIPPED, ids=IDS)
def test_ir_from_fmt_of_golden_equals_golden(path):
    """IR -> fmt text -> compile gives the golden IR again."""
    golden = json.loads((GOLDEN / f"{path.stem}.json").read_text("utf-8"))
    text = path.read_text("utf-8")
    result = compile_source(text, path.name, base_dir=BEHAVIOURS)
    formatted = format_file(result.syntax, text)
    again = compile_bytes(
        formatted.encode(), path.relative_to(ROOT).as_posix(), base_dir=path.parent
    )
    assert json.loads(module_json(again.module, spans=False)) == golden


_DRAW = """
import sys
from pathlib import Path
from relbeh_dsl.compiler import compile_file
from relbeh_dsl.export.graph import to_dot, to_mermaid
for p in sys.argv[1:]:
    m = compile_file(Path(p)).module
    for c in m.commitments:
        sys.stdout.write(to_dot(c) + to_mermaid(c))
"""


def test_drawings_are_byte_identical_across_runs_and_processes():
    paths = [str(p) for p in SHIPPED]
    here = "".join(
        to_dot(c) + to_mermaid(c) for p in SHIPPED for c in compiled(p).module.commitments
    )
    env = dict(os.environ)
    runs = []
    for seed in ("0", "1", "12345"):  # different hash seeds: no set-order leaks
        env["PYTHONHASHSEED"] = seed
        res = subprocess.run(
            [sys.executable, "-c", _DRAW, *paths],
            capture_output=True,
            text=True,
            env=env,
            cwd=ROOT,
            timeout=60,
        )
        assert res.returncode == 0, res.stderr
        runs.append(res.stdout)
    assert runs[0] == runs[1] == runs[2] == here
    assert here.count("digraph") == sum(len(compiled(p).module.commitments) for p in SHIPPED)


def test_json_ir_is_byte_identical_across_processes():
    code = (
        "import sys; from relbeh_dsl.compiler import compile_file;"
        "from relbeh_dsl.export.json_ir import module_json;"
        "sys.stdout.write(''.join(module_json(compile_file(p).module) for p in sys.argv[1:]))"
    )
    outs = set()
    for seed in ("0", "7"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        res = subprocess.run(
            [sys.executable, "-c", code, *[str(p) for p in SHIPPED]],
            capture_output=True,
            text=True,
            env=env,
            cwd=ROOT,
            timeout=60,
        )
        assert res.returncode == 0, res.stderr
        outs.add(res.stdout)
    assert len(outs) == 1


def test_diagnostics_are_byte_identical_across_processes():
    """The diagnostics of every error fixture (did-you-mean candidates, order, spans)
    do not depend on the hash seed."""
    from comp_helpers import ERRORS

    fixtures = [str(p) for p in sorted(ERRORS.glob("*.rb"))]
    code = (
        "import sys; from relbeh_cli import main;"
        "main(['validate', '--output-format', 'json', *sys.argv[1:]])"
    )
    outs = set()
    for seed in ("0", "99"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        res = subprocess.run(
            [sys.executable, "-c", code, *fixtures],
            capture_output=True,
            text=True,
            env=env,
            cwd=ROOT,
            timeout=120,
        )
        assert res.returncode == 1, res.stderr
        outs.add(res.stdout)
    assert len(outs) == 1
    assert json.loads(outs.pop())["errors"] >= len(fixtures) - 1  # RB171 is a warning
