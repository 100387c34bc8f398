"""Size: the checker and the Promela export are right for commitments of any size.

Until issue 11 the two-robot model encoded a late message as ``state + 256``, so from
253 loop states a ``failed`` message was read as a late request, and the Promela export
wrote reachability masks as integer literals beyond SPIN's 32-bit int from about 32
states (SPIN then counted different states, silently). Both are checked here with long
chains of loop states.
"""

from __future__ import annotations

import re
import shutil
from functools import cache

import pytest

from relbeh_dsl import ir
from relbeh_dsl.compiler import compile_source
from relbeh_dsl.export.promela import to_promela
from relbeh_dsl.verify import CheckOptions, check_commitment


def chain_source(n: int, tiebreak: bool) -> str:
    """A two-role commitment whose Loop is a chain s1 -> ... -> sn, done from sn."""
    loops = "\n".join(
        ["    s1 after accept", *(f"    s{k} after s{k - 1}" for k in range(2, n + 1))]
    )
    rules = [
        "    s1 when me == a and b.state == accept",
        *(f"    s{k} from s{k - 1} when me == a and succeeded" for k in range(2, n + 1)),
        f"    done from s{n} when me == b and succeeded",
        "    failed from * when failed",
    ]
    states = ", ".join(f"s{k}" for k in range(1, n + 1))
    return f"""behaviour chain {{
  roles a, b
  initiator a
  setup {{
    request when has_ball
    accept when a.state == request and not has_ball
  }}
  loop {{
{loops}
  }}
  switch {{
{chr(10).join(rules)}
  }}
  {"tiebreak done" if tiebreak else ""}
  table {{
    states: {states}
    a: {", ".join("standBy" for _ in range(n))}
    b: {", ".join("intercept" for _ in range(n))}
  }}
}}
"""


@cache
def chain(n: int, tiebreak: bool = True) -> ir.Commitment:
    res = compile_source(chain_source(n, tiebreak), "chain.rb")
    assert res.module is not None, [d.message for d in res.diagnostics]
    (c,) = res.module.commitments
    return c


def test_a_chain_of_300_loop_states_is_proved():
    res = check_commitment(chain(300), CheckOptions(loss=0))
    assert res.complete and res.ok, [p.message for p in res.violated]


def test_a_chain_of_300_loop_states_without_tiebreak_splits_at_the_end():
    """The done/failed split of the thesis' pass, at the end of the chain: the shortest
    run walks the whole chain (one tick per state), found with the right states."""
    res = check_commitment(chain(300, tiebreak=False), CheckOptions(loss=0))
    assert [p.name for p in res.violated] == ["agreement"]
    p = res.prop("agreement")
    short = check_commitment(chain(5, tiebreak=False), CheckOptions(loss=0)).prop("agreement")
    assert p.length == short.length + 295  # one more tick per state of the chain
    states = {r["before"]["state"] for t in p.trace for r in t["robots"].values()}
    assert {"s1", "s253", "s300"} <= states


def test_the_promela_export_writes_no_integer_beyond_32_bits():
    text = to_promela(chain(40), CheckOptions(loss=0))
    assert max(int(x) for x in re.findall(r"\b\d+\b", text)) < 2**31


def test_the_promela_reaction_table_grows_linearly_with_the_states():
    """The state a robot followed from enters a decision only through the primitive it
    runs, so the table has one row per primitive, not per earlier state (issue 11: it
    was quadratic, 133,039 lines for 160 states)."""
    lines = {n: to_promela(chain(n), CheckOptions(loss=0)).count("\n") for n in (40, 80, 160)}
    assert lines[160] - lines[80] < 1.1 * 2 * (lines[80] - lines[40])
    assert lines[160] < 50 * 160


def test_the_promela_export_widens_its_types_for_many_states():
    from relbeh_dsl.export.promela_base import GenBase as _Gen
    from relbeh_dsl.export.promela_base import int_type as _int_type
    from relbeh_dsl.verify import ModelError, TeamModel

    gen = _Gen(TeamModel(chain(260), CheckOptions(loss=0)))
    assert (gen.small, gen.NOTB) == ("short", 264 + 11)  # 264 states: no byte holds them
    assert _Gen(TeamModel(chain(5), CheckOptions(loss=0))).small == "byte"
    assert _int_type(2**20, "messages") == "int"
    with pytest.raises(ModelError, match="32-bit"):
        _int_type(2**31, "messages")


@pytest.mark.spin
@pytest.mark.skipif(shutil.which("spin") is None or shutil.which("gcc") is None, reason="no spin")
def test_spin_agrees_on_a_chain_longer_than_an_int_has_bits():
    from relbeh_dsl.verify.spin import run_spin

    c, opts = chain(33, tiebreak=False), CheckOptions(loss=0)
    res = check_commitment(c, opts)
    run = run_spin(to_promela(c, opts), ("agreement",), opt="-O0", hash_bits=20)
    assert run.violated and run.ticks == res.prop("agreement").length
