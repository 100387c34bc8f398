"""No module-level mutable state in runtime/ (issue #10 §3): registries, caches and
RuleBooks are objects passed in, so two runs in one process never see each other.

The scan flags, in every module under ``runtime/``:

* a ``global`` (or ``nonlocal``) statement;
* a module-level name bound to a dict/list/set (literal, comprehension or constructor
  call) that the module mutates: item assignment or deletion, augmented assignment, or a
  mutating method (``append``, ``update``, ``setdefault``, ``clear``, ...);
* a module-level function memoised with ``functools.cache``/``lru_cache`` (a hidden
  process-wide dict);
* a module-level ``RuleBook()`` (a shared compiled-rule cache).

The scanner itself is checked against snippets holding each pattern, so a broken scan
cannot pass silently.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MUTATORS = {
    "append",
    "extend",
    "insert",
    "remove",
    "pop",
    "popitem",
    "clear",
    "update",
    "setdefault",
    "add",
    "discard",
    "sort",
    "reverse",
    "__setitem__",
    "__delitem__",
}
CONTAINERS = {"dict", "list", "set", "defaultdict", "OrderedDict", "Counter", "deque"}
MEMOISERS = {"cache", "lru_cache", "cached_property"}


def _is_container(node: ast.AST | None) -> bool:
    if isinstance(node, ast.Dict | ast.List | ast.Set | ast.DictComp | ast.ListComp | ast.SetComp):
        return True
    if isinstance(node, ast.Call):
        f = node.func
        name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
        return name in CONTAINERS
    return False


def _call_name(node: ast.AST) -> str:
    if isinstance(node, ast.Call):
        node = node.func
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    return ""


def _base_name(node: ast.AST) -> str | None:
    while isinstance(node, ast.Subscript | ast.Attribute):
        node = node.value
    return node.id if isinstance(node, ast.Name) else None


def module_state_problems(source: str, where: str = "<string>") -> list[str]:
    """Every module-level mutable state pattern in ``source``, as ``where:line: what``."""
    tree = ast.parse(source)
    problems: list[str] = []
    containers: dict[str, int] = {}
    for stmt in tree.body:
        targets: list[ast.AST] = []
        value = None
        if isinstance(stmt, ast.Assign):
            targets, value = stmt.targets, stmt.value
        elif isinstance(stmt, ast.AnnAssign) and stmt.value is not None:
            targets, value = [stmt.target], stmt.value
        for t in targets:
            if isinstance(t, ast.Name):
                if _is_container(value):
                    containers[t.id] = stmt.lineno
                if isinstance(value, ast.Call) and _call_name(value) == "RuleBook":
                    problems.append(f"{where}:{stmt.lineno}: module-level RuleBook {t.id}")
        if isinstance(stmt, ast.FunctionDef | ast.AsyncFunctionDef):
            for dec in stmt.decorator_list:
                if _call_name(dec) in MEMOISERS:
                    problems.append(
                        f"{where}:{stmt.lineno}: {stmt.name} memoised at module level "
                        f"(@{_call_name(dec)})"
                    )
    for node in ast.walk(tree):
        if isinstance(node, ast.Global | ast.Nonlocal):
            kind = "global" if isinstance(node, ast.Global) else "nonlocal"
            problems.append(f"{where}:{node.lineno}: {kind} {', '.join(node.names)}")
        mutated: str | None = None
        if isinstance(node, ast.Assign | ast.AugAssign | ast.AnnAssign | ast.Delete):
            targets = node.targets if isinstance(node, ast.Assign | ast.Delete) else [node.target]
            for t in targets:
                if isinstance(t, ast.Subscript | ast.Attribute):
                    mutated = _base_name(t) or mutated
                elif isinstance(node, ast.AugAssign) and isinstance(t, ast.Name):
                    mutated = t.id
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr in MUTATORS
        ):
            mutated = _base_name(node.func.value)
        if mutated in containers:
            problems.append(
                f"{where}:{node.lineno}: module-level {mutated} "
                f"(line {containers[mutated]}) is mutated"
            )
    return problems


def test_runtime_holds_no_module_level_mutable_state():
    problems = []
    for path in sorted((ROOT / "runtime").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        problems += module_state_problems(path.read_text(encoding="utf-8"), rel)
    assert not problems, "module-level mutable state:\n" + "\n".join(problems)


@pytest.mark.parametrize(
    "snippet",
    [
        "KINDS = {}\ndef register(k):\n    KINDS[k.name] = k\n",
        "_CACHE: dict[str, int] = {}\ndef f(k):\n    return _CACHE.setdefault(k, 1)\n",
        "_SEEN = set()\ndef f(k):\n    _SEEN.add(k)\n",
        "_LOG = []\ndef f(k):\n    _LOG.append(k)\n",
        "_N = dict()\ndef f():\n    _N.clear()\n",
        "_X = {}\ndef f():\n    del _X['a']\n",
        "_X = {'a': [1]}\ndef f():\n    _X['a'].append(2)\n",
        "_T = []\ndef f():\n    global _T\n    _T = [1]\n",
        "from functools import cache\n@cache\ndef f(x):\n    return x\n",
        "import functools\n@functools.lru_cache(maxsize=8)\ndef f(x):\n    return x\n",
        "from runtime.engine import RuleBook\n_BOOK = RuleBook()\n",
    ],
)
def test_the_scan_catches_each_pattern(snippet):
    assert module_state_problems(snippet), snippet


@pytest.mark.parametrize(
    "snippet",
    [
        "_TABLE = {'a': 1}\ndef f(k):\n    return _TABLE[k]\n",  # read-only table
        "def f():\n    seen = {}\n    seen['a'] = 1\n    return seen\n",  # local
        "class C:\n    def __init__(self):\n        self._d = {}\n    def f(self):\n        self._d['a'] = 1\n",
    ],
)
def test_the_scan_passes_read_only_tables_and_object_state(snippet):
    assert module_state_problems(snippet) == []


def test_two_registries_do_not_see_each_others_kinds():
    from runtime.sweep.kinds import TrialKind, default_kinds

    extra = TrialKind("hostile_extra", "runtime.sweep.kinds.velocity:trial", {}, {})
    mine = default_kinds().with_kind(extra)
    assert "hostile_extra" in mine and "hostile_extra" not in default_kinds()
    with pytest.raises(ValueError, match="already registered"):
        mine.add(TrialKind("hostile_extra", "other:trial", {}, {}))


def test_the_compiler_leaves_the_garbage_collector_alone_unless_asked(monkeypatch):
    import gc

    from relbeh_dsl.compiler import compile_file

    calls = []
    monkeypatch.setattr(gc, "disable", lambda: calls.append("disable"))
    monkeypatch.setattr(gc, "enable", lambda: calls.append("enable"))
    monkeypatch.setattr(gc, "isenabled", lambda: True)
    assert compile_file(ROOT / "behaviours" / "pass.rb").ok
    assert calls == [], "a library call switched the process's collector"
    assert compile_file(ROOT / "behaviours" / "pass.rb", pause_gc=True).ok
    assert calls == ["disable", "enable"]  # asked for: paused, then restored
