"""Hypothesis: zero crashes (issue 2 §7). An uncaught exception in the compiler is a
crash; diagnostics are fine. Inputs: random byte and line mutations of every shipped
file, and programs generated from the grammar itself (``hypothesis.extra.lark``).
For generated programs that parse, ``fmt`` must give text that parses again, compiles
to the same IR and the same diagnostics, and is a fixed point. Budgets are modest so
the area stays fast; raise ``RELBEH_FUZZ_EXAMPLES`` for a longer hunt."""

from __future__ import annotations

import json
import os

from comp_helpers import BEHAVIOURS, GRAMMAR, SHIPPED
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.lark import from_lark
from lark import Lark

from relbeh_dsl.build import build
from relbeh_dsl.compiler import CompileResult, compile_bytes, compile_source
from relbeh_dsl.diagnostics import Diagnostic
from relbeh_dsl.export.json_ir import module_json
from relbeh_dsl.fmt import format_file
from relbeh_dsl.parse import comments, parse

EXAMPLES = int(os.environ.get("RELBEH_FUZZ_EXAMPLES", "150"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    # the default budget runs the same examples every time, so CI failures reproduce;
    # a raised budget explores afresh
    derandomize="RELBEH_FUZZ_EXAMPLES" not in os.environ,
)
SOURCES = [p.read_bytes() for p in SHIPPED]


def well_formed(result: CompileResult, text: str | None = None) -> None:
    """What every result must satisfy, whatever the input: diagnostics serialise, and
    each span lies inside the text it points into and does not end before it starts."""
    assert isinstance(result, CompileResult)
    text = text if text is not None else result.sources.get("m.rb")
    lines = text.split("\n") if text is not None else None
    for d in result.diagnostics:
        assert isinstance(d, Diagnostic) and d.code.startswith("RB") and d.message
        loc = d.location
        if loc is not None:
            assert loc.line >= 1 and loc.column >= 1
            assert (loc.end_line, loc.end_column) >= (loc.line, loc.column), d
            if lines is not None and d.file == "m.rb":
                assert loc.line <= len(lines), d
                assert loc.column <= len(lines[loc.line - 1]) + 1, d
        json.dumps(d.to_json())
    if result.ok:
        module_json(result.module)  # the IR of a clean result always serialises


# ------------------------------------------------------------------ mutations


@st.composite
def byte_mutant(draw) -> bytes:
    data = bytearray(draw(st.sampled_from(SOURCES)))
    for _ in range(draw(st.integers(1, 6))):
        pos = draw(st.integers(0, len(data)))
        op = draw(st.sampled_from(["insert", "delete", "replace", "flip"]))
        if op == "insert":
            data[pos:pos] = draw(st.binary(min_size=1, max_size=8))
        elif op == "delete":
            del data[pos : pos + draw(st.integers(1, 40))]
        elif op == "replace" and pos < len(data):
            data[pos] = draw(st.sampled_from(b'{}()[],:;.=|*"#\\\n 0aZ_<>!-\xff\x00'))
        elif op == "flip" and pos < len(data):
            data[pos] ^= 1 << draw(st.integers(0, 7))
    return bytes(data)


@st.composite
def line_mutant(draw) -> str:
    lines = draw(st.sampled_from(SOURCES)).decode("utf-8").split("\n")
    for _ in range(draw(st.integers(1, 5))):
        i = draw(st.integers(0, max(0, len(lines) - 1)))
        j = draw(st.integers(0, max(0, len(lines) - 1)))
        op = draw(st.sampled_from(["delete", "duplicate", "swap", "move", "cut"]))
        if not lines:
            break
        if op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(j, lines[i])
        elif op == "swap":
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "move":
            lines.insert(j, lines.pop(i))
        else:  # cut a line in the middle
            k = draw(st.integers(0, len(lines[i])))
            lines[i] = lines[i][:k]
    return "\n".join(lines)


@FUZZ
@given(byte_mutant())
def test_byte_mutations_of_shipped_files_never_crash(data):
    well_formed(compile_bytes(data, "m.rb", base_dir=BEHAVIOURS))


@FUZZ
@given(line_mutant())
def test_line_mutations_of_shipped_files_never_crash(text):
    well_formed(compile_source(text, "m.rb", base_dir=BEHAVIOURS), text)


# ------------------------------------------------------------------ grammar-generated

_GRAMMAR = Lark(GRAMMAR.read_text("utf-8"), parser="lalr", lexer="contextual")
_NAMES = st.sampled_from(
    (
        *("kicker", "receiver", "go", "accept", "request", "done", "failed", "has_ball", "me"),
        *("standBy", "intercept", "goTo", "soccer", "pass", "x", "player_role", "defender"),
        *("state", "succeeded", "behaviour", "near", "point", "ball_distance", "pass_partner"),
    )
)
PROGRAMS = from_lark(
    _GRAMMAR,
    explicit={
        # mostly names the vocabulary knows, so generated programs get past resolution
        "NAME": st.one_of(_NAMES, st.from_regex(r"\A[a-z_][a-z0-9_]{0,6}\Z")),
        "QTY": st.sampled_from(["0", "1", "0.4s", "1.5s", "5", "2m", "-1", "1e3ms", ".5m/s"]),
        "STRING": st.sampled_from(['"pass.rb"', '"x"', '""', '"a \\" b"', '"\\\\"']),
        "WS": st.sampled_from([" ", "\n", "  \n  ", "\t"]),
        "COMMENT": st.sampled_from(["# c\n", "#\n", '# { ( " \n']),
    },
)


@FUZZ
@given(PROGRAMS)
def test_grammar_generated_programs_never_crash(text):
    well_formed(compile_source(text, "m.rb", base_dir=BEHAVIOURS), text)


def _outcome(text: str):
    result = compile_source(text, "m.rb", base_dir=BEHAVIOURS)
    ir = json.loads(module_json(result.module, spans=False)) if result.module else None
    if ir is not None:
        ir["source"] = None
    return ir, sorted(d.code for d in result.diagnostics)


@FUZZ
@given(PROGRAMS)
def test_fmt_of_any_parsed_program_reparses_to_the_same_meaning(text):
    tree, diags = parse(text, "m.rb")
    if tree is None:
        return
    syn, diags = build(tree, "m.rb", comments(text))
    if diags:  # 'relbeh fmt' refuses such a file (e.g. a section written twice)
        return
    formatted = format_file(syn, text)
    again = compile_source(formatted, "m.rb", base_dir=BEHAVIOURS)
    assert again.syntax is not None, (formatted, again.diagnostics)
    assert _outcome(formatted) == _outcome(text)
    assert format_file(again.syntax, formatted) == formatted
    # every comment's text survives (two trailing comments of one multi-line
    # construct end up side by side on its one line: compare the '#' pieces)
    assert _pieces(formatted) == _pieces(text), formatted


def _pieces(text: str) -> list[str]:
    return sorted(p.strip() for c in comments(text) for p in c.text.split("#") if p.strip())
