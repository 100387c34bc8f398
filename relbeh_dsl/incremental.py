"""Parse a file item by item, reusing the parse of every item that did not change.

An editor compiles a file on every keystroke; parsing is most of that time, and a
keystroke changes one item (a behaviour, a vocabulary, a policy). :class:`ItemParser`
cuts the text before each top-level item keyword at brace depth 0, parses each piece on
its own, keeps the trees by piece text, and on the next call moves a kept tree to its
piece's new lines instead of parsing it again. The joined tree is the one
:func:`relbeh_dsl.parse.parse` gives for the whole text; whenever a piece does not parse
alone, the whole text is parsed instead, so diagnostics are exactly the same.

The cache lives in the object (one per editor session), bounded by :attr:`LIMIT`.
"""

from __future__ import annotations

import re

from relbeh_dsl.diagnostics import Diagnostic
from relbeh_dsl.lalr import Token, Tree
from relbeh_dsl.parse import parse

#: the words that start a top-level item (grammars/relbeh.lark, ``_item``)
ITEM_KEYWORDS = ("import", "use", "behaviour", "vocabulary", "individual", "organisation")
_STARTS_ITEM = re.compile(r"(?:{})\b".format("|".join(ITEM_KEYWORDS)))


def pieces(text: str) -> list[tuple[int, int, str]]:
    """``(first line (1-based), offset, text)`` of each top-level piece of ``text``: a
    piece starts at a line that begins with an item keyword at brace depth 0 (braces in
    strings and comments do not count)."""
    out: list[tuple[int, int, str]] = []
    depth = 0
    start_line, start_pos = 1, 0
    pos = 0
    for lineno, line in enumerate(text.split("\n"), start=1):
        if depth == 0 and pos > start_pos and _STARTS_ITEM.match(line):
            out.append((start_line, start_pos, text[start_pos:pos]))
            start_line, start_pos = lineno, pos
        if "{" in line or "}" in line:
            depth = max(0, depth + _depth_change(line))
        pos += len(line) + 1
    out.append((start_line, start_pos, text[start_pos:]))
    return out


def _depth_change(line: str) -> int:
    change, in_string, i = 0, False, 0
    while i < len(line):
        c = line[i]
        if in_string:
            if c == "\\":
                i += 1
            elif c == '"':
                in_string = False
        elif c == '"':
            in_string = True
        elif c == "#":
            break
        elif c == "{":
            change += 1
        elif c == "}":
            change -= 1
        i += 1
    return change


class ItemParser:
    """A drop-in for :func:`relbeh_dsl.parse.parse` that reuses unchanged items."""

    #: pieces kept at most (then the cache starts afresh)
    LIMIT = 2048

    def __init__(self) -> None:
        # piece text -> kept parses, each [tree, its first line, its offset]
        self._kept: dict[str, list[list]] = {}
        self.parsed = 0  # pieces parsed (not reused): for tests and benchmarks
        self.reused = 0

    def __call__(self, text: str, file: str) -> tuple[Tree | None, list[Diagnostic]]:
        items: list = []
        used: dict[str, int] = {}
        for line, offset, piece in pieces(text):
            tree = self._tree(piece, file, line, offset, used)
            if tree is None:  # a piece that does not parse alone: the whole text decides
                return parse(text, file)
            items.extend(tree.children)
        return Tree("start", items), []

    def _tree(self, piece: str, file: str, line: int, offset: int, used: dict) -> Tree | None:
        kept = self._kept.setdefault(piece, [])
        k = used.get(piece, 0)
        used[piece] = k + 1
        if k < len(kept):
            entry = kept[k]
            _shift(entry[0], line - entry[1], offset - entry[2])
            entry[1], entry[2] = line, offset
            self.reused += 1
            return entry[0]
        tree, diags = parse(piece, file)
        if tree is None or diags:
            return None
        self.parsed += 1
        _shift(tree, line - 1, offset)
        if sum(len(v) for v in self._kept.values()) > self.LIMIT:
            self._kept.clear()
            kept = self._kept.setdefault(piece, [])
        kept.append([tree, line, offset])
        return tree


def _shift(tree: Tree, lines: int, chars: int) -> None:
    """Move every position in ``tree`` down ``lines`` lines and ``chars`` characters."""
    if not lines and not chars:
        return
    stack = [tree]
    while stack:
        node = stack.pop()
        meta = node.meta
        if not meta.empty:
            meta.line += lines
            meta.end_line += lines
            meta.start_pos += chars
            meta.end_pos += chars
        for child in node.children:
            if isinstance(child, Tree):
                stack.append(child)
            elif isinstance(child, Token):
                if child.line is not None:
                    child.line += lines
                if child.end_line is not None:
                    child.end_line += lines
                if child.start_pos is not None:
                    child.start_pos += chars
                if child.end_pos is not None:
                    child.end_pos += chars
