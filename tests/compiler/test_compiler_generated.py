"""Generated *valid* behaviours, built from parts (roles, a DAG of Loop states with
parallel alternatives, a repeated state with a barrier and priorities, switch rules,
setup rules, a lookup table, parameters, a
variant, individual policies, a file-declared vocabulary, comments and free layout):
each compiles cleanly, and IR -> ``fmt`` text -> compile gives the same IR (spans
stripped); ``fmt`` is idempotent and keeps every comment."""

from __future__ import annotations

import json
import re

from comp_helpers import BEHAVIOURS
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from relbeh_dsl.compiler import compile_source
from relbeh_dsl.export.json_ir import module_json
from relbeh_dsl.fmt import format_file

SETTINGS = settings(
    max_examples=80,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)

ROLE_NAMES = ("kicker", "receiver", "helper", "agent1", "agent2", "lifter", "carrier")
STATE_NAMES = ("preparing", "aiming", "moving", "waiting", "holding", "lifting", "s1", "s2")
PRIMITIVES = (
    "standBy",
    "intercept",
    "goHome",
    "wander",
    "getClose2Ball",
    "goTo(receive_position)",
    "aimAndPass(pass_target)",
    "goTo(point(1.2, -3))",
    "dribble(opponent_goal)",
    "none",
)
PLAIN_ATOMS = (
    "has_ball",
    "on_own_half",
    "ball_visible",
    "ball_moving",
    "closest_to_ball",
    "ball_distance < 1m",
    "ball_speed >= 0.5m/s",
    "ball_distance > 30cm",
    "near(opponent_goal, 2m)",
    "player_role == defender",
    "player_role != goalkeeper",
    "age(ball_position) < 200ms",
    "heading < 90deg",
    "true",
)


@st.composite
def condition(draw, atoms: tuple[str, ...], depth: int = 0) -> str:
    """A random and/or/not tree over distinct atoms (so it is never contradictory)."""
    pool = list(atoms)
    draw(st.randoms()).shuffle(pool)

    def build(d: int) -> str:
        if d >= 2 or len(pool) < 2 or draw(st.booleans()):
            atom = pool.pop()
            return f"not {atom}" if " " not in atom and draw(st.booleans()) else atom
        op = draw(st.sampled_from([" and ", " or "]))
        left, right = build(d + 1), build(d + 1)
        text = left + op + right
        return f"({text})" if draw(st.booleans()) else text

    return build(depth)


@st.composite
def behaviour(
    draw, name: str, plain: tuple[str, ...] = PLAIN_ATOMS, prims: tuple[str, ...] = PRIMITIVES
) -> tuple[str, list[str], list[str], list[str]]:
    roles = draw(st.lists(st.sampled_from(ROLE_NAMES), min_size=2, max_size=3, unique=True))
    initiator = draw(st.sampled_from(roles))
    names = draw(st.lists(st.sampled_from(STATE_NAMES), min_size=1, max_size=5, unique=True))
    # a DAG: each declaration comes after accept or earlier states; some declare two
    # parallel alternatives at once
    decls: list[tuple[list[str], list[str]]] = []
    declared: list[str] = []
    i = 0
    while i < len(names):
        group = [names[i]]
        if i + 1 < len(names) and draw(st.booleans()):
            group.append(names[i + 1])
        preds = draw(
            st.lists(st.sampled_from(["accept", *declared]), min_size=1, max_size=2, unique=True)
        )
        decls.append((group, preds))
        declared += group
        i += len(group)
    # a role set (IR 1.3): one non-initiator role may be filled by several robots, and
    # its states are then tested through a quantifier
    others = [r for r in roles if r != initiator]
    set_role = draw(st.sampled_from([None, *others]))
    size = draw(st.sampled_from(["[2]", "[1..3]", "[1..1]"])) if set_role else ""

    def state_of(r: str, s: str) -> str:
        if r != set_role:
            return f"{r}.state == {s}"
        return f"{draw(st.sampled_from(['all', 'any']))} {r}.state == {s}"

    state_atoms = [state_of(r, s) for r in roles for s in ("accept", *names)]
    comments: list[str] = []

    def comment() -> str:
        if draw(st.integers(0, 4)) == 0:
            text = f"# c{len(comments)} {draw(st.sampled_from(['why', 'Table 6.2', '{ ( }']))}"
            comments.append(text)
            return "  " + text
        return ""

    out = [f"behaviour {name} {{{comment()}"]
    if draw(st.booleans()):
        out.append(f'  doc "generated {name} \\"quoted\\""')
    declared_roles = [r + size if r == set_role else r for r in roles]
    out.append(f"  roles {', '.join(declared_roles)}{comment()}")
    out.append(f"  initiator {initiator}")
    if draw(st.booleans()):
        out.append(f"  tiebreak {draw(st.sampled_from(['done', 'failed']))}")
    if draw(st.booleans()):
        repeat = draw(st.sampled_from(["0.2s", "400ms", "0.5s"]))
        out += ["  params {", f"    contact.repeat = {repeat}", "    contact.timeout = 2s"]
        out += [f"    repeat.max = {draw(st.integers(1, 9))}", "  }"]
    request = draw(condition(plain))
    accept = draw(condition(plain))
    to = " to pass_partner" if draw(st.booleans()) else ""
    addressed = " and addressed_to_me" if to and draw(st.booleans()) else ""
    out += ["  setup {", f"    request{to} when {request}{comment()}"]
    out += [f"    accept when {initiator}.state == request and ({accept}){addressed}", "  }"]
    out.append("  loop {")
    for group, preds in decls:
        out.append(f"    {' | '.join(group)} after {', '.join(preds)}{comment()}")
    loop_end = len(out)
    out += ["  }", "  switch {"]
    for group, _ in decls:
        for st_name in group:
            mover = draw(st.sampled_from(roles))
            # at most one partner-state test: two would often contradict each other
            partner = draw(st.sampled_from([a for a in state_atoms if st_name not in a]))
            cond = draw(condition((*plain, partner)))
            out.append(f"    {st_name} when me == {mover} and ({cond}){comment()}")
    singles = [g[0] for g, _ in decls if len(g) == 1]
    again = draw(st.sampled_from(singles)) if singles and draw(st.booleans()) else None
    if again is not None:  # a repeatable phase: a barrier on the back edge, a priority
        barrier = draw(st.sampled_from(plain))
        roles_sel = draw(st.sampled_from(["", f"[{roles[0]}]", f"[{', '.join(roles)}]"]))
        prio = draw(st.sampled_from(["", " priority 0", " priority 3"]))
        quant = draw(st.sampled_from(["all", "any"]))
        out.append(f"    {again} from {again}{prio} when {quant}{roles_sel} {barrier}{comment()}")
        out.insert(loop_end, f"    {again} again after {again}")
    last = [g for g, _ in decls][-1]
    out.append(f"    done from {', '.join(last)} when succeeded(any)")
    prio = draw(st.sampled_from(["", " priority 1"]))
    out.append(f"    failed from *{prio} when failed or time_in_state > 10s")
    out += ["  }", "  table {"]
    header = draw(st.permutations(declared))
    out.append("    states: " + ", ".join(header))
    for role in draw(st.permutations(roles)):
        cells = [draw(st.sampled_from(prims)) for _ in header]
        out.append(f"    {role}: {', '.join(cells)}{comment()}")
    out += ["  }", "}"]
    return "\n".join(out), roles, list(header), comments


#: a file-declared vocabulary (the non-soccer path: names the file defines itself)
VOCABULARY = """vocabulary couch extends soccer {
  player_roles lifter
  symbol door = point(2, -1.5)
  predicate lifted reads couch.lifted "the couch is off the floor"
  predicate ready = lifted and not ball_moving
  quantity weight: number reads couch.weight
  primitive lift(height: length) passive "raise the couch"
  primitive carry(to: point)
}"""
VOCAB_ATOMS = ("lifted", "ready", "weight > 20", "near(door, 1m)", "player_role == lifter")
VOCAB_CELLS = ("lift(30cm)", "carry(door)", "carry(point(0, 1))")


@st.composite
def program(draw) -> tuple[str, list[str]]:
    own_vocabulary = draw(st.booleans())
    if own_vocabulary:
        made = behaviour("gen", (*PLAIN_ATOMS, *VOCAB_ATOMS), (*PRIMITIVES, *VOCAB_CELLS))
    else:
        made = behaviour("gen")
    text, roles, states, comments = draw(made)
    parts = [VOCABULARY, text] if own_vocabulary else [text]
    if draw(st.booleans()):  # a variant overriding one cell and one rule
        role, state = draw(st.sampled_from(roles)), draw(st.sampled_from(states))
        parts.append(
            "behaviour gen2 extends gen {\n"
            f"  switch {{\n    failed from * when failed\n  }}\n"
            f"  table {{\n    states: {state}\n    {role}: standBy\n  }}\n}}"
        )
    # the outer below binds plain roles; a generated set would need an outer set of its
    # size (RB138), which tests/verify/rolesets/nested_squad.rb covers
    has_set = any(ln.strip().startswith("roles ") and "[" in ln for ln in text.split("\n"))
    if not has_set and draw(st.booleans()):  # an outer behaviour whose cell runs gen
        outer_roles = [f"o{i}" for i in range(len(roles))]
        binding = ", ".join(
            f"{r} = {o}" for r, o in zip(roles, draw(st.permutations(outer_roles)), strict=True)
        )
        cell = f"commit gen({binding})"
        rows = "\n".join(f"    {o}: {cell}" for o in draw(st.permutations(outer_roles)))
        parts.append(
            f"behaviour outer {{\n  roles {', '.join(outer_roles)}\n  initiator o0\n"
            "  setup {\n    request when has_ball\n    accept when o0.state == request\n  }\n"
            "  loop {\n    play after accept\n  }\n"
            f"  switch {{\n    play when me == o0 and o1.state == accept\n"
            "    done from play when succeeded(gen)\n    failed from * when failed(gen)\n  }\n"
            f"  table {{\n    states: play\n{rows}\n  }}\n}}"
        )
    if draw(st.booleans()):
        entries = draw(
            st.lists(st.sampled_from(["standBy when has_ball", "goHome", "wander"]), min_size=1)
        )
        parts.append("individual attacker {\n  " + "\n  ".join(entries) + "\n}")
    text = "\n\n".join(parts) + "\n"
    layout = draw(st.sampled_from(["as is", "indent", "blank lines"]))
    if layout == "indent":  # layout is free: indentation never matters
        text = "\n".join("      " + ln.strip() for ln in text.split("\n"))
    elif layout == "blank lines":
        text = text.replace("{\n", "{\n\n\n")
    return text, comments


def _ir(text: str) -> dict:
    result = compile_source(text, "gen.rb", base_dir=BEHAVIOURS)
    assert result.ok, [(d.code, d.location, d.message) for d in result.diagnostics]
    return json.loads(module_json(result.module, spans=False))


@SETTINGS
@given(program())
def test_generated_behaviours_round_trip_through_fmt(case):
    text, comments = case
    result = compile_source(text, "gen.rb", base_dir=BEHAVIOURS)
    errors = [(d.code, d.message) for d in result.errors]
    # the generator only builds valid programs; RB170 can still arise where a switch
    # rule's random condition is decided false by the table (behaviour == ...)
    assume(not any(code == "RB170" for code, _ in errors))
    assert result.ok, (errors, text)
    once = format_file(result.syntax, text)
    assert _ir(once) == _ir(text), once
    again = compile_source(once, "gen.rb", base_dir=BEHAVIOURS)
    assert format_file(again.syntax, once) == once
    for c in comments:
        assert once.count(c) == text.count(c), (c, once)


def test_the_generator_covers_parallel_states_variants_and_policies():
    """A guard that the strategy really builds what the docstring says."""
    seen = {"parallel": False, "variant": False, "policy": False, "to": False, "vocab": False}
    seen |= {"again": False, "barrier": False, "priority": False}
    seen |= {"role set": False, "quantifier": False, "any barrier": False}
    seen |= {"again": False, "barrier": False, "priority": False, "nested": False}

    @settings(max_examples=60, deadline=None, derandomize=True)
    @given(program())
    def probe(case):
        text, _ = case
        seen["parallel"] |= " | " in text
        seen["variant"] |= "extends gen" in text
        seen["policy"] |= "individual attacker" in text
        seen["to"] |= "request to pass_partner" in text
        seen["nested"] |= "commit gen(" in text
        seen["vocab"] |= "vocabulary couch" in text and ("lift(" in text or "ready" in text)
        seen["again"] |= " again after " in text
        seen["barrier"] |= " when all" in text
        seen["priority"] |= " priority " in text
        seen["role set"] |= "[1..3]" in text or "[2]," in text or "[2]\n" in text
        seen["quantifier"] |= bool(re.search(r"(all|any) \w+\.state ==", text))
        seen["any barrier"] |= " when any" in text

    probe()
    assert all(seen.values()), seen
