"""Shared paths and small helpers for the compiler tests (issue 2)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BEHAVIOURS = ROOT / "behaviours"
SHIPPED = sorted(BEHAVIOURS.glob("*.rb"))
ERRORS = ROOT / "tests" / "errors"
GOLDEN = ROOT / "tests" / "golden"
GRAMMAR = ROOT / "grammars" / "relbeh.lark"
DIAGNOSTICS_DOC = ROOT / "docs" / "diagnostics.md"

#: ``# expect: RB123`` (optionally followed by text that must appear in a note)
EXPECT = re.compile(rb"# expect: (RB\d{3})[ \t]*(.*?)[ \t]*$")


def run_cli(
    *args: str, cwd: Path | None = None, timeout: float = 60
) -> subprocess.CompletedProcess:
    """Run ``relbeh`` in a child process, exactly as a user would."""
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", COLUMNS="200")
    return subprocess.run(
        [sys.executable, "-c", "from relbeh_cli import main; main()", *args],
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
