"""Nested commitments in the compiler (issue 13, IR 1.3): lowering, the embedded inner
commitments, the binding, fmt, and the cases the broken fixtures do not cover."""

from __future__ import annotations

from comp_helpers import BEHAVIOURS

from relbeh_dsl import ir
from relbeh_dsl.compiler import compile_file, compile_source
from relbeh_dsl.fmt import format_file

GIVE_AND_GO = BEHAVIOURS / "give_and_go.rb"


def _chain(n: int) -> str:
    """n commitments, each (but the last) running the next in its one loop state."""
    out = []
    for i in range(n):
        cell = f"commit c{i + 1}(a = a, b = b)" if i < n - 1 else "standBy"
        done = f"succeeded(c{i + 1})" if i < n - 1 else "succeeded(standBy)"
        out.append(
            f"""behaviour c{i} {{
  roles a, b
  initiator a
  setup {{
    request when has_ball
    accept when a.state == request
  }}
  loop {{
    play after accept
  }}
  switch {{
    play when me == a and b.state == accept
    done from play when {done}
    failed from * when failed
  }}
  table {{
    states: play
    a: {cell}
    b: {cell}
  }}
}}
"""
        )
    return "\n".join(out)


def codes(res) -> list[tuple[str, int | None]]:
    return [(d.code, d.location.line if d.location else None) for d in res.diagnostics]


def test_give_and_go_embeds_its_inner_pass_with_the_binding_in_inner_role_order():
    res = compile_file(GIVE_AND_GO)
    assert res.ok and not res.diagnostics, codes(res)
    assert res.module.ir_version == "1.4"
    (c,) = res.module.commitments  # the imported pass is embedded, not a module commitment
    assert [x.name for x in c.inner] == ["pass"]
    nested = c.nested()
    assert nested[("a", "out")].binding == (("kicker", "a"), ("receiver", "b"))
    assert nested[("b", "back")].binding == (("kicker", "b"), ("receiver", "a"))
    assert nested[("b", "back")].inner_role("a") == "receiver"
    # the cell's primitive is the inner commitment: succeeded(pass) reads it
    assert c.cell("a", "out") == ir.PrimitiveCall(name="pass")
    inner = c.inner_commitment("pass")
    assert inner is not None and inner.roles == ("kicker", "receiver")


def test_the_ir_round_trips_through_json():
    res = compile_file(GIVE_AND_GO)
    text = res.module.model_dump_json()
    back = ir.Module.model_validate_json(text)
    assert back == res.module
    assert back.commitments[0].inner[0].name == "pass"


def test_fmt_lays_out_a_nested_cell_canonically_and_is_idempotent():
    src = GIVE_AND_GO.read_text()
    messy = src.replace(
        "commit pass(kicker = a, receiver = b), commit pass(kicker = b, receiver = a)",
        "commit   pass( kicker=a,receiver =b ),commit pass(kicker= b , receiver=a)",
    )
    assert messy != src
    res = compile_source(messy, "g.rb", base_dir=BEHAVIOURS)
    assert res.ok, codes(res)
    once = format_file(res.syntax, messy)
    again = compile_source(once, "g.rb", base_dir=BEHAVIOURS)
    assert format_file(again.syntax, once) == once
    assert once == src  # the shipped file is the canonical layout
    assert again.module == compile_source(src, "g.rb", base_dir=BEHAVIOURS).module


def test_succeeded_of_a_commitment_needs_a_nested_cell_running_it():
    text = _chain(2).replace(
        "done from play when succeeded(c1)", "done from play when succeeded(c7)"
    )
    res = compile_source(text, "t.rb")
    assert ("RB103", 13) in codes(res), codes(res)


def test_three_levels_nest_and_each_level_embeds_the_next():
    res = compile_source(_chain(3), "t.rb")
    assert res.ok, codes(res)
    c0 = res.module.commitment("c0")
    assert [x.name for x in c0.inner] == ["c1"]
    assert [x.name for x in c0.inner[0].inner] == ["c2"]
    assert c0.inner[0].inner[0].inner == ()


def test_nesting_deeper_than_eight_is_refused():
    res = compile_source(_chain(11), "t.rb")
    assert "RB137" in {c for c, _ in codes(res)}, codes(res)
    msg = next(d.message for d in res.diagnostics if d.code == "RB137")
    assert "deeper than 8" in msg


def test_a_commitment_running_itself_is_a_cycle():
    text = _chain(1).replace("a: standBy", "a: commit c0(a = a, b = b)")
    text = text.replace("b: standBy", "b: commit c0(a = a, b = b)")
    text = text.replace("succeeded(standBy)", "succeeded(c0)")
    res = compile_source(text, "t.rb")
    assert [c for c, _ in codes(res)] == ["RB137"], codes(res)


def test_an_inner_role_bound_twice_is_rb135():
    text = _chain(2).replace("commit c1(a = a, b = b)", "commit c1(a = a, a = b)")
    res = compile_source(text, "t.rb")
    assert "RB135" in {c for c, _ in codes(res)}, codes(res)


def test_ir_deeper_than_the_compiler_allows_is_a_name_problem():
    """A hand-made IR chain of 10 levels (the compiler stops at 8): refused on load."""
    res = compile_source(_chain(2), "t.rb")
    c0, c1 = res.module.commitment("c0"), res.module.commitment("c1")
    level = c1
    for k in range(10, 0, -1):
        table = tuple(
            cell.model_copy(
                update={
                    "primitive": ir.PrimitiveCall(name=level.name),
                    "commit": ir.NestedCommit(
                        commitment=level.name, binding=(("a", "a"), ("b", "b"))
                    ),
                }
            )
            for cell in c0.table
        )
        level = c0.model_copy(update={"name": f"d{k}", "table": table, "inner": (level,)})
    module = res.module.model_copy(update={"commitments": (level,)})
    problem = ir.name_problem(module)
    assert problem is not None and "nested deeper than 8" in problem
    assert ir.name_problem(res.module) is None
