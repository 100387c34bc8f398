"""Every shipped experiment and every trial kind works from any directory, and the
kinds' default scenarios and behaviours come with a non-editable install.

Before: scenario paths in experiments resolved against the current directory (or the
source checkout), so ``relbeh experiment experiments/intercept.toml`` worked from the
repository root only, and an installed package had no scenarios at all."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest
from hostile_run_helpers import ROOT, run_here

from runtime.sweep.kinds import BUILTIN_KINDS

EXPERIMENTS = sorted((ROOT / "experiments").glob("*.toml"))
SHORT = 1.5  # s of simulated time per field trial: the test is about paths, not results


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(value)


def _tiny(path: Path) -> str:
    """The experiment with one trial at its first point (report section dropped)."""
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    lines = [f"{k} = {_toml(data[k])}" for k in ("name", "title", "kind")]
    lines.append("trials = 1")
    params = dict(data.get("params", {}))
    vary = data.get("vary", {})
    for key, value in vary.get("params", {}).items():
        if isinstance(value, list):
            params[key] = value[0]
        elif "choice" in value:
            params[key] = value["choice"][0]
        else:
            params[key] = next(iter(value.values()))[0]
    kind = next(k for k in BUILTIN_KINDS if k.name == data["kind"])
    if kind.files:
        params.setdefault("set.duration", SHORT)
    lines.append("[params]")
    lines += [f'"{k}" = {_toml(v)}' for k, v in params.items()]
    if data.get("behaviours"):
        lines.append("[behaviours]")
        lines += [f'"{k}" = {_toml(v)}' for k, v in data["behaviours"].items()]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def tree(tmp_path_factory) -> Path:
    """experiments/ beside links to the shipped scenarios and behaviours: the tiny
    copies resolve ``../scenarios/...`` exactly as the originals do."""
    root = tmp_path_factory.mktemp("tree")
    (root / "experiments").mkdir()
    for name in ("scenarios", "behaviours"):
        (root / name).symlink_to(ROOT / name)
    (root / "experiments" / "scenarios").symlink_to(ROOT / "experiments" / "scenarios")
    for path in EXPERIMENTS:
        (root / "experiments" / path.name).write_text(_tiny(path), encoding="utf-8")
    return root


@pytest.mark.parametrize("name", [p.stem for p in EXPERIMENTS])
def test_each_shipped_experiment_runs_from_another_directory(
    capsys, monkeypatch, tmp_path: Path, tree: Path, name: str
) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    code, payload = run_here(
        capsys,
        "experiment",
        str(tree / "experiments" / f"{name}.toml"),
        "--out",
        "out",
        "--serial",
        "--no-progress",
        "--no-report",
    )
    assert code == 0, payload
    assert payload["complete"] and payload["errors"] == 0
    assert (elsewhere / "out" / "results.parquet").is_file()


WHEEL_DRIVER = r"""
import sys, json, pathlib
import runtime, relbeh_cli
site = pathlib.Path(sys.argv[1])
assert pathlib.Path(runtime.__file__).is_relative_to(site), runtime.__file__
from relbeh_cli import main
from runtime.sweep.kinds import BUILTIN_KINDS, data_root
assert data_root() == site / "runtime" / "_data", data_root()
codes = {}
for kind in BUILTIN_KINDS:
    extra = '\n[params]\n"set.duration" = %s\n' % sys.argv[2] if kind.files else ""
    p = pathlib.Path(f"{kind.name}.toml")
    p.write_text(f'name = "{kind.name}"\ntitle = "t"\nkind = "{kind.name}"\ntrials = 1\n' + extra)
    try:
        main(["experiment", str(p), "--out", f"out/{kind.name}", "--serial", "--no-progress",
              "--no-report", "--output-format", "json"])
    except SystemExit as exc:
        codes[kind.name] = exc.code
print("CODES " + json.dumps(codes))
"""


@pytest.mark.skipif(
    importlib.util.find_spec("hatchling") is None, reason="building a wheel needs hatchling"
)
def test_every_kind_runs_from_a_built_wheel(tmp_path: Path) -> None:
    src = tmp_path / "src"
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, timeout=60)
    names = [n for n in listed.stdout.decode().split("\0") if n and (ROOT / n).is_file()]
    assert names, "not a git checkout"
    for name in names:
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, src / name)
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(tmp_path / "dist"), str(src)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert build.returncode == 0, build.stderr[-2000:]
    (wheel,) = (tmp_path / "dist").glob("relbeh-*.whl")
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as zf:
        zf.extractall(site)
    assert (site / "runtime" / "_data" / "scenarios" / "pass.toml").is_file()
    assert (site / "runtime" / "_data" / "behaviours" / "pass.rb").is_file()
    work = tmp_path / "work"
    work.mkdir()
    deps = [p for p in sys.path if Path(p).name == "site-packages"]
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PYTHONPATH"] = os.pathsep.join([str(site), *deps])
    res = subprocess.run(
        [sys.executable, "-I", "-c", f"import sys; sys.path[:0] = {[str(site), *deps]!r}\n"
         + WHEEL_DRIVER, str(site), str(SHORT)],
        capture_output=True, text=True, cwd=work, env=env, timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    codes = res.stdout.rsplit("CODES ", 1)[1]
    assert codes.strip() == "{" + ", ".join(f'"{k.name}": 0' for k in BUILTIN_KINDS) + "}", (
        codes,
        res.stdout[-3000:],
    )
