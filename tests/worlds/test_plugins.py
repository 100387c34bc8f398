"""Plug-ins: worlds and primitives from installed packages' entry points, resolved in a
Registry object; the examples/warehouse package installed into a throwaway venv runs
its own world, and its primitive runs in a scripted scenario."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from runtime.plugins import Registry, WorldKind
from runtime.scripted_run import SCRIPTED

ROOT = Path(__file__).resolve().parents[2]
WAREHOUSE = ROOT / "examples" / "warehouse"


class _EP:
    def __init__(self, name, value, obj=None, error=None):
        self.name, self.value, self._obj, self._error = name, value, obj, error

    def load(self):
        if self._error is not None:
            raise self._error
        return self._obj


def _fake(groups):
    return lambda group: groups.get(group, [])


def test_the_registry_is_an_object_built_from_entry_points():
    other = WorldKind("other", SCRIPTED.load, SCRIPTED.provides, SCRIPTED.run)
    reg = Registry.installed(
        (SCRIPTED,),
        _fake(
            {
                "relbeh.worlds": [
                    _EP("other", "pkg:OTHER", other),
                    _EP(
                        "factory",
                        "pkg:make",
                        lambda: WorldKind("made", SCRIPTED.load, SCRIPTED.provides, SCRIPTED.run),
                    ),
                    _EP("broken", "pkg:BROKEN", error=ImportError("no module named pkg")),
                    _EP(
                        "dup",
                        "pkg:DUP",
                        WorldKind("scripted", SCRIPTED.load, SCRIPTED.provides, SCRIPTED.run),
                    ),
                    _EP("notakind", "pkg:X", 42),
                ],
                "relbeh.primitives": [
                    _EP("p.ok", "pkg:P", lambda *a: None),
                    _EP("p.bad", "pkg:Q", "not callable"),
                ],
            }
        ),
    )
    assert set(reg.worlds) == {"scripted", "other", "made"}
    assert reg.world("scripted") is SCRIPTED  # a plug-in cannot replace a built-in
    assert set(reg.primitives) == {"p.ok"}
    broken = dict(reg.problems)
    assert set(broken) == {
        "relbeh.worlds:broken",
        "relbeh.worlds:dup",
        "relbeh.worlds:notakind",
        "relbeh.primitives:p.bad",
    }
    with pytest.raises(KeyError, match="failed to load: ImportError: no module named pkg"):
        reg.world("broken")
    with pytest.raises(KeyError, match="did you mean 'other'"):
        reg.world("othr")
    # a second registry is independent: nothing is global
    assert set(Registry([SCRIPTED]).worlds) == {"scripted"}


def _venv_with_warehouse(tmp_path: Path) -> Path:
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    inner = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout.strip()
    # third-party dependencies from the running environment, relbeh from this checkout
    outer = [p for p in sys.path if Path(p).name == "site-packages"]
    (Path(inner) / "_relbeh_test_deps.pth").write_text("".join(f"{p}\n" for p in [*outer, ROOT]))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    pip = [str(py), "-m", "pip", "install", "--no-deps", "--quiet"]
    if importlib.util.find_spec("hatchling") is not None:
        pip.append("--no-build-isolation")
    res = subprocess.run(
        [*pip, str(WAREHOUSE)], capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path
    )
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    return py


def _relbeh(py: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return subprocess.run(
        [str(py), "-c", "from relbeh_cli import main; main()", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=120,
    )


SCAN = """
name = "scan"
world = "scripted"
behaviours = ["{rb}"]
duration = 10.0
[stop]
after = 0.5
[plans.rest]
[plans.receive]
duration = 1.0
[plans.park]
duration = 1.0
[plans.deliver]
duration = 1.0
[plans.fetch]
primitive = "warehouse.scan"
[[robots]]
id = "pick"
player_role = "picker"
sensed = {{ "order.open" = true, "item.tagged" = {tagged} }}
[[robots]]
id = "pack"
player_role = "packer"
sensed = {{ "item_handed" = true }}
"""


@pytest.mark.slow
def test_an_installed_plugin_registers_its_world_and_its_primitive(tmp_path):
    py = _venv_with_warehouse(tmp_path)
    work = tmp_path / "work"
    work.mkdir()
    r = _relbeh(py, "run", str(WAREHOUSE / "scenarios" / "handover.toml"), "--output-format", "json", cwd=work)  # fmt: skip
    assert r.returncode == 0, r.stderr
    j = json.loads(r.stdout)
    assert j["world"] == "warehouse"
    assert j["commitments"][0]["outcome"] == "done"
    assert j["outcome"]["item"] == "pack" and j["outcome"]["handed"] is True
    # the plug-in's primitive in a scripted scenario, named by name: it reads the tag
    rb = WAREHOUSE / "relbeh_warehouse" / "handover.rb"
    outcomes = {}
    for tagged in ("true", "false"):
        p = work / f"scan_{tagged}.toml"
        p.write_text(SCAN.format(rb=rb, tagged=tagged), encoding="utf-8")
        r = _relbeh(py, "run", str(p), "--output-format", "json", cwd=work)
        assert r.returncode == 0, r.stderr
        outcomes[tagged] = json.loads(r.stdout)["commitments"][0]["outcome"]
    assert outcomes == {"true": "done", "false": "failed"}
    # without the plug-in (this interpreter), the same scenario names an unknown primitive
    r = subprocess.run(
        [sys.executable, "-c", "from relbeh_cli import main; main()", "run", str(p)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert r.returncode == 2 and "warehouse.scan" in r.stderr
