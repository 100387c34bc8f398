"""The VS Code extension, as far as it can be run without VS Code (which cannot be
installed here: it is not in a package registry).

* Activation: ``editors/vscode/test/activate.test.js`` (node's test runner) loads
  ``extension.js`` with a stand-in for the ``vscode`` module, and the real
  ``vscode-languageclient`` starts the real ``relbeh lsp`` and completes the
  initialize handshake.
* Packaging: ``@vscode/vsce`` (from npm) builds the ``.vsix`` that VS Code would
  install; it checks the manifest, and the package must hold the grammar, the language
  configuration and the client library.

``.ci/run`` installs both npm packages; without npm these tests are skipped."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXT = ROOT / "editors" / "vscode"
VSCE = ROOT / "editors" / "tools" / "node_modules" / ".bin" / "vsce"


def test_activation_starts_the_language_server_through_the_real_client():
    node = shutil.which("node")
    if node is None or not (EXT / "node_modules" / "vscode-languageclient").is_dir():
        pytest.skip("node or the extension's npm dependencies are not installed")
    env = {"RELBEH_LSP_COMMAND": json.dumps([sys.executable, "-m", "relbeh_cli", "lsp"])}
    r = subprocess.run(
        [node, "--test", "test/"],
        cwd=EXT,
        capture_output=True,
        text=True,
        timeout=120,
        env={**__import__("os").environ, **env},
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "# pass 1" in r.stdout and "# fail 0" in r.stdout


def test_vsce_packages_the_extension_with_its_grammar_and_client(tmp_path):
    if not VSCE.exists() or not (EXT / "node_modules" / "vscode-languageclient").is_dir():
        pytest.skip("@vscode/vsce or the extension's npm dependencies are not installed")
    out = tmp_path / "relbeh.vsix"
    r = subprocess.run(
        [str(VSCE), "package", "--allow-missing-repository", "--out", str(out)],
        cwd=EXT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    names = set(zipfile.ZipFile(out).namelist())
    for f in ("package.json", "extension.js", "language-configuration.json",
              "syntaxes/relbeh.tmLanguage.json", "node_modules/vscode-languageclient/node.js"):  # fmt: skip
        assert f"extension/{f}" in names, f
    assert not any("/test/" in n for n in names)  # the node test is not shipped
    manifest = zipfile.ZipFile(out).read("extension.vsixmanifest").decode()
    assert 'Id="relbeh"' in manifest and "0.1.0" in manifest
    pkg = json.loads(zipfile.ZipFile(out).read("extension/package.json"))
    assert pkg["contributes"]["languages"][0]["id"] == "relbeh"
    assert pkg["activationEvents"] == ["onLanguage:relbeh"]
