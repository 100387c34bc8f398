"""The TextMate grammar against its tests (vscode-tmgrammar-test, from npm).

``.ci/run`` installs the tool into ``editors/tools`` when npm is on the machine; the
test is skipped only where it is absent. The VS Code extension's manifest must point
at the files it names."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EDITORS = ROOT / "editors"
GRAMMAR = EDITORS / "vscode" / "syntaxes" / "relbeh.tmLanguage.json"
TOOL = EDITORS / "tools" / "node_modules" / ".bin" / "vscode-tmgrammar-test"


def test_grammar_passes_its_tests():
    if not TOOL.exists() or shutil.which("node") is None:
        pytest.skip("vscode-tmgrammar-test is not installed (.ci/run installs it with npm)")
    done = subprocess.run(
        [str(TOOL), "-g", str(GRAMMAR), str(EDITORS / "tests" / "*.test.relbeh")],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "run successfuly" in done.stdout or "successfully" in done.stdout


def test_the_extension_names_real_files_and_the_same_marker():
    pkg = json.loads((EDITORS / "vscode" / "package.json").read_text(encoding="utf-8"))
    (lang,) = pkg["contributes"]["languages"]
    (gram,) = pkg["contributes"]["grammars"]
    assert lang["id"] == gram["language"] == "relbeh"
    assert ".rb" not in lang["extensions"]  # Ruby's: see editors/README.md
    grammar = json.loads(GRAMMAR.read_text(encoding="utf-8"))
    assert gram["scopeName"] == grammar["scopeName"] == "source.relbeh"
    assert lang["firstLine"] == grammar["firstLineMatch"]
    assert re.match(lang["firstLine"], "# relbeh: the simple pass")
    assert not re.match(lang["firstLine"], "# frozen_string_literal: true")
    for rel in (gram["path"], lang["configuration"], pkg["main"]):
        assert (EDITORS / "vscode" / rel).is_file(), rel


def test_every_keyword_of_the_language_is_coloured():
    """A keyword added to grammars/relbeh.lark must be added to the TextMate grammar."""
    words = set(re.findall(r'"([a-z_]+)"', (ROOT / "grammars" / "relbeh.lark").read_text()))
    text = GRAMMAR.read_text(encoding="utf-8")
    missing = sorted(w for w in words if not re.search(rf"[(|]{w}[|)]", text))
    assert missing == []
