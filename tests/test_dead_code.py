"""Dead code goes (issue 10): every function, method and class of the three packages is
named somewhere besides its own definition (code, tests, benches, docs, scenarios).

A name that occurs once in the whole repository is called by nobody. Decorated
definitions are registered by their decorator (a typer command, a validator, a language
server feature) and are skipped, as are the standard library's hooks that a subclass
overrides to be called by name (``http.server``'s ``do_GET``...).
"""

from __future__ import annotations

import ast
import os
import re
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("relbeh_dsl", "runtime", "relbeh_cli")
#: generated from other files (relbeh_dsl/generate.py): their names are the sources'
GENERATED = {"ir_plain.py", "parse_tables.py"}
#: what the standard library calls by name on a subclass
HOOKS = {"do_GET", "do_POST", "do_OPTIONS", "log_message"}
#: decorators that leave a definition to be called by name
PLAIN = {"property", "staticmethod", "classmethod", "cached_property"}
#: where a name may be used
TEXT = {".py", ".md", ".toml", ".rb", ".js", ".html", ".json", ".txt"}
SKIP_DIRS = {".git", ".venv", "node_modules", "__pycache__"}


def _words(root: Path) -> Counter[str]:
    words: Counter[str] = Counter()
    for folder, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if d not in SKIP_DIRS]
        for f in files:
            p = Path(folder, f)
            if p.suffix in TEXT and p.stat().st_size < 4_000_000:
                words.update(re.findall(r"[A-Za-z_]\w*", p.read_text(errors="replace")))
    return words


def _decorator_name(d: ast.expr) -> str:
    while isinstance(d, ast.Call):
        d = d.func
    return d.attr if isinstance(d, ast.Attribute) else getattr(d, "id", "")


def _definitions(root: Path) -> list[tuple[str, int, str]]:
    out = []
    for pkg in PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
            if path.name in GENERATED:
                continue
            for node in ast.walk(ast.parse(path.read_text())):
                if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                    continue
                name = node.name
                if name.startswith("__") or name in HOOKS:
                    continue
                if any(_decorator_name(d) not in PLAIN for d in node.decorator_list):
                    continue
                out.append((str(path.relative_to(root)), node.lineno, name))
    return out


def dead(root: Path) -> list[str]:
    """``path:line: name`` of every definition under ``root`` named nowhere else."""
    words = _words(root)
    return [f"{p}:{line}: {name}" for p, line, name in _definitions(root) if words[name] < 2]


def test_every_definition_is_used_somewhere() -> None:
    found = dead(ROOT)
    assert not found, "defined but never named elsewhere (dead code?):\n" + "\n".join(found)


def test_the_scan_finds_an_unused_definition(tmp_path: Path) -> None:
    (tmp_path / "runtime").mkdir()
    (tmp_path / "runtime" / "m.py").write_text(
        "import typer\n\n\n"
        "def used():\n    pass\n\n\n"
        "def unused_one():\n    used()\n\n\n"
        "@typer.command()\ndef registered():\n    pass\n\n\n"
        "class C:\n    def __init__(self):\n        pass\n\n"
        "    @property\n    def unused_two(self):\n        return C\n"
    )
    (tmp_path / "notes.md").write_text("`C` is a class\n")
    assert dead(tmp_path) == ["runtime/m.py:8: unused_one", "runtime/m.py:22: unused_two"]
