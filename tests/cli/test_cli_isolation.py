"""The isolation checks (tests/isolation.py, applied by tests/conftest.py when CI sets
RELBEH_ISOLATION=1) catch what they are there to catch: a module from outside the venv,
a bare python3."""

from __future__ import annotations

import sys
import types

import isolation


def test_a_bare_python_from_path_is_caught_and_sys_executable_is_not():
    assert isolation.bare_python(["python3", "-c", "pass"]) == "python3"
    assert isolation.bare_python("python -m pytest") == "python"
    assert isolation.bare_python(["python3.11"]) == "python3.11"
    assert isolation.bare_python([sys.executable, "-c", "pass"]) is None
    assert isolation.bare_python(["relbeh", "validate"]) is None


def test_a_module_loaded_from_outside_the_venv_is_reported(tmp_path, monkeypatch):
    stray = types.ModuleType("stray_package")
    stray.__file__ = str(tmp_path / "stray_package" / "__init__.py")
    monkeypatch.setitem(sys.modules, "stray_package", stray)
    assert any("stray_package" in line for line in isolation.outsiders())
    monkeypatch.delitem(sys.modules, "stray_package")
    assert not any("stray_package" in line for line in isolation.outsiders())


def test_a_link_in_an_allowed_folder_counts_as_inside(tmp_path):
    # Debian's /usr/lib/python3.11/sitecustomize.py links to /etc/python3.11/: a fresh
    # venv on that interpreter loads it at start-up, and it is the stdlib's own file
    stdlib, etc = tmp_path / "stdlib", tmp_path / "etc"
    stdlib.mkdir()
    etc.mkdir()
    (etc / "sitecustomize.py").write_text("")
    (stdlib / "sitecustomize.py").symlink_to(etc / "sitecustomize.py")
    (etc / "stray.py").write_text("")
    roots = (stdlib.resolve(),)
    assert isolation.inside(stdlib / "sitecustomize.py", roots)
    assert not isolation.inside(etc / "stray.py", roots)
    assert not isolation.inside(etc / "sitecustomize.py", roots)
