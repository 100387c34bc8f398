"""Packaging (issue 2 §1): a non-editable ``pip install .`` into a fresh virtual
environment can run ``relbeh validate`` on a shipped file, with the grammar read from
inside the installed package (not from the repository).

The new venv does not see the base interpreter's packages (a venv that shares them
would, and a base Python with only the standard library then fails). It sees the
third-party dependencies of the environment running the tests through a ``.pth`` line
naming the site-packages on the running interpreter's path (downloading numpy, pyarrow, ... again would
take minutes); each path in a ``.pth`` file is appended after the venv's own
site-packages and no ``.pth`` file inside it is run, so an editable relbeh there stays
invisible. relbeh itself is installed into the venv, and the test asserts that the
copy used is the installed one. Building needs hatchling: with
``--no-build-isolation`` when it is importable, else pip fetches it from the index.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from comp_helpers import BEHAVIOURS, ROOT


def _clean_copy(dest):
    """The committed files (what CI builds), else the tree without local leftovers."""
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, timeout=60)
    if listed.returncode == 0 and listed.stdout:
        for name in listed.stdout.decode().split("\0"):
            if name and (ROOT / name).is_file():
                (dest / name).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(ROOT / name, dest / name)
        return dest
    shutil.copytree(
        ROOT,
        dest,
        ignore=shutil.ignore_patterns(".git", ".venv", "__pycache__", "*.egg-info", "build"),
    )
    return dest


@pytest.mark.slow
def test_non_editable_install_into_a_fresh_venv_runs_validate(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run(
        [sys.executable, "-m", "venv", str(venv)],
        check=True,
        timeout=120,
    )
    py = venv / "bin" / "python"
    inner = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout.strip()
    outer = [p for p in sys.path if Path(p).name == "site-packages"]
    (Path(inner) / "_relbeh_test_deps.pth").write_text("".join(f"{p}\n" for p in outer))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    src = _clean_copy(tmp_path / "src")
    pip = [str(py), "-m", "pip", "install", "--no-deps", "--quiet"]
    if importlib.util.find_spec("hatchling") is not None:
        pip.append("--no-build-isolation")
    res = subprocess.run(
        [*pip, str(src)], capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path
    )
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]

    work = tmp_path / "work"  # away from the repository, so nothing resolves through cwd
    work.mkdir()
    shutil.copy(BEHAVIOURS / "pass.rb", work / "pass.rb")
    where = subprocess.run(
        [
            str(py),
            "-c",
            "import relbeh_dsl, pathlib; p = pathlib.Path(relbeh_dsl.__file__).parent;"
            "print(p); print((p / '_grammars' / 'relbeh.lark').is_file())",
        ],
        capture_output=True,
        text=True,
        env=env,
        cwd=work,
        timeout=60,
    )
    pkg, has_grammar = where.stdout.split()
    assert pkg.startswith(str(venv)), f"relbeh_dsl imported from {pkg}, not the venv"
    assert has_grammar == "True", "the grammar is not inside the installed package"

    relbeh = venv / "bin" / "relbeh"
    ok = subprocess.run(
        [str(relbeh), "validate", "pass.rb"],
        capture_output=True,
        text=True,
        env=env,
        cwd=work,
        timeout=120,
    )
    assert ok.returncode == 0 and ok.stdout == "1 file(s) ok\n", ok.stdout + ok.stderr
    (work / "bad.rb").write_text((work / "pass.rb").read_text().replace("has_ball", "has_bal"))
    bad = subprocess.run(
        [str(relbeh), "validate", "--output-format", "json", "bad.rb"],
        capture_output=True,
        text=True,
        env=env,
        cwd=work,
        timeout=120,
    )
    assert bad.returncode == 1 and '"RB104"' in bad.stdout
