"""The one-way architecture, enforced (DESIGN.md §3, issue 10 §3).

``relbeh_dsl`` (the compiler) imports neither the runtime nor the CLI; ``runtime``
imports only the IR of the compiler and never the CLI; the generic engine in
``runtime`` knows nothing of the field; only ``relbeh_cli`` sits above both halves.
Imports are read from the source with :mod:`ast`, lazy ones inside functions included,
so a deferred import cannot hide a wrong direction.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("relbeh_dsl", "runtime", "relbeh_cli")


def _imports(path: Path) -> set[str]:
    """Every module named by an import statement anywhere in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return found


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def _offenders(package: str, allowed) -> list[str]:
    bad = []
    for path in _modules(package):
        for name in sorted(_imports(path)):
            top = name.split(".")[0]
            if top in ("relbeh_dsl", "runtime", "relbeh_cli") and not allowed(path, name):
                bad.append(f"{path.relative_to(ROOT)} imports {name}")
    return bad


def test_the_compiler_imports_neither_the_runtime_nor_the_cli():
    assert _offenders("relbeh_dsl", lambda _p, name: name.startswith("relbeh_dsl")) == []


#: the IR, in either realisation: the pydantic models, their generated plain twin (what
#: ``relbeh run`` hands the runtime, issue 17) and the constants both share
_IR_MODULES = ("relbeh_dsl.ir", "relbeh_dsl.ir_plain", "relbeh_dsl.ir_common")


def _runtime_allowed(path: Path, name: str) -> bool:
    if name.startswith("relbeh_dsl"):
        return any(name == m or name.startswith(m + ".") for m in _IR_MODULES)
    if name.startswith("relbeh_cli"):
        return False
    in_field = ROOT / "runtime" / "field" in path.parents
    in_sweep_kinds = ROOT / "runtime" / "sweep" / "kinds" in path.parents
    # the generic engine never reaches into the field; the field's trial kinds may
    return not name.startswith("runtime.field") or in_field or in_sweep_kinds


def test_the_runtime_imports_only_the_ir_and_the_engine_not_the_field():
    assert _offenders("runtime", _runtime_allowed) == []


@pytest.mark.parametrize("package", ["relbeh_dsl", "runtime", "relbeh_cli"])
def test_no_lazy_module_getattr(package):
    """Lazy ``__getattr__`` re-exports hid import cycles; none is left."""
    lazy = [
        str(path.relative_to(ROOT))
        for path in _modules(package)
        if any(
            isinstance(node, ast.FunctionDef) and node.name == "__getattr__"
            for node in ast.parse(path.read_text(encoding="utf-8")).body
        )
    ]
    assert lazy == []


def test_one_module_is_called_world():
    # the packages only: the README's .venv (a non-editable install) sits in the tree
    found = [p for package in PACKAGES for p in _modules(package) if p.name == "world.py"]
    assert [p.relative_to(ROOT).as_posix() for p in found] == ["runtime/world.py"]


def test_the_language_server_imports_only_the_compiler():
    """``relbeh_cli/lsp`` answers an editor from the compiler alone (issue 15)."""
    bad = [
        line
        for line in _offenders(
            "relbeh_cli/lsp",
            lambda _p, name: name.startswith(("relbeh_dsl", "relbeh_cli.lsp")),
        )
    ]
    assert bad == []


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _import_cycles(package: str) -> list[list[str]]:
    """The import cycles among ``package``'s modules (lazy and TYPE_CHECKING imports
    included), each as a sorted list of module names: Tarjan's strongly connected
    components of more than one module."""
    mods = {_module_name(p): p for p in _modules(package)}
    graph = {
        m: {
            n
            for name in _imports(p)
            for n in (name, name.rpartition(".")[0])
            if n in mods and n != m
        }
        for m, p in mods.items()
    }
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def test_the_compiler_has_no_import_cycle():
    """No module of the compiler imports, even lazily, one that imports it back (the
    Promela export's shared helpers live in ``export/promela_base.py`` for this)."""
    assert _import_cycles("relbeh_dsl") == []


def test_the_cycle_finder_finds_a_cycle(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from pkg.b import g\n")
    (pkg / "b.py").write_text("from pkg.a import f\n")
    (pkg / "c.py").write_text("import pkg.a\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    assert _import_cycles("pkg") == [["pkg.a", "pkg.b"]]
