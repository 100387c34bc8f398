"""Shared paths and small helpers for the compiler tests (issue 2)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

from relbeh_dsl.compiler import CompileResult, compile_file, compile_source
from relbeh_dsl.export.json_ir import module_json

ROOT = Path(__file__).resolve().parents[2]
BEHAVIOURS = ROOT / "behaviours"
SHIPPED = sorted(BEHAVIOURS.glob("*.rb"))
ERRORS = ROOT / "tests" / "errors"
GOLDEN = ROOT / "tests" / "golden"
GRAMMAR = ROOT / "grammars" / "relbeh.lark"
DIAGNOSTICS_DOC = ROOT / "docs" / "diagnostics.md"

#: ``# expect: RB123`` (optionally followed by text that must appear in a note)
EXPECT = re.compile(rb"# expect: (RB\d{3})[ \t]*(.*?)[ \t]*$")


def ir_without_spans(result: CompileResult) -> dict:
    """The module's IR as JSON data with every source position removed."""
    assert result.module is not None
    return json.loads(module_json(result.module, spans=False))


def compile_shipped(path: Path) -> CompileResult:
    return compile_file(path)


def compile_text(text: str, name: str = "t.rb", base_dir: Path | None = None) -> CompileResult:
    return compile_source(text, name, base_dir=base_dir or BEHAVIOURS)


def run_cli(
    *args: str, cwd: Path | None = None, timeout: float = 60
) -> subprocess.CompletedProcess:
    """Run ``relbeh`` in a child process, exactly as a user would."""
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", COLUMNS="200")
    return subprocess.run(
        [sys.executable, "-m", "relbeh_dsl.cli", *args]
        if (ROOT / "relbeh_dsl" / "cli" / "__main__.py").exists()
        else [sys.executable, "-c", "from relbeh_dsl.cli import main; main()", *args],
        cwd=cwd or ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


#: A small, valid behaviour: the starting point of many tests.
MINIMAL = """\
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == kicker and receiver.state == accept
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go
    kicker:   standBy
    receiver: intercept
  }
}
"""
