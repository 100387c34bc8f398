"""The grammar of ``.rb`` files and the Lark options it is analysed with.

The source is ``grammars/relbeh.lark`` (shipped inside the wheel as
``relbeh_dsl/_grammars/relbeh.lark``). Lark reads it only when the parser tables are
generated (``python -m relbeh_dsl.generate``) and in the tests that compare the
shipped parser (:mod:`relbeh_dsl.lalr`) with Lark's own.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

#: The Lark options the parser tables are generated with (``relbeh_dsl.generate``);
#: ``Lark(grammar_text(), **LARK_OPTIONS)`` parses exactly as :func:`parser` does.
LARK_OPTIONS = {
    "parser": "lalr",
    "lexer": "contextual",
    "propagate_positions": True,
    "maybe_placeholders": True,
}


def grammar_text() -> str:
    """The grammar source: the packaged copy, else the repository's ``grammars/``."""
    try:
        return (resources.files("relbeh_dsl") / "_grammars" / "relbeh.lark").read_text("utf-8")
    except (FileNotFoundError, OSError):
        repo = Path(__file__).resolve().parent.parent / "grammars" / "relbeh.lark"
        return repo.read_text("utf-8")
