"""What a behaviour asks of its world, and the refusal when the world cannot give it.

A compiled behaviour (IR modules) names primitives in its tables and policies, native
predicates and heuristics in its conditions, and blackboard keys (key predicates,
quantities) that the world's sensing must write. :func:`needs` collects them, each
with where it is used; a world states what it :class:`Provides`; :func:`missing`
lists what the behaviour needs and the world lacks, so a run is refused at load time
(exit 2, every missing name listed) instead of aborting when the commitment first
calls the primitive.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from relbeh_dsl.ir_common import node_fields

if TYPE_CHECKING:
    from relbeh_dsl import ir

#: blackboard keys the engine itself writes (synchronisation variables, §5.3)
_ENGINE_PREFIXES = ("current.",)


@dataclass(frozen=True)
class Needs:
    """Names a behaviour uses, each mapped to the first place using it (for messages)."""

    primitives: dict[str, str] = field(default_factory=dict)
    natives: dict[str, str] = field(default_factory=dict)
    heuristics: dict[str, str] = field(default_factory=dict)
    keys: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Provides:
    """What a world offers. ``keys=None``: the world does not say which keys it senses
    (no key is refused)."""

    world: str
    primitives: frozenset[str]
    natives: frozenset[str] = frozenset()
    heuristics: frozenset[str] = frozenset()
    keys: frozenset[str] | None = None


def needs(modules: Sequence[ir.Module], player_roles: Iterable[str] | None = None) -> Needs:
    """Everything ``modules`` use: commitment tables and rules, the organisation, and the
    policies (only those of ``player_roles`` when given and no organisation rule can
    change a robot's player role)."""
    out = Needs()
    roles = None if player_roles is None else set(player_roles)
    if any(m.organisation for m in modules):
        roles = None
    for m in modules:
        voc = m.vocabulary
        for c in m.commitments:
            _walk(c, voc, f"commitment {c.name}", out)
        for r in m.organisation:
            _walk(r, voc, f"player-role rule {r.player_role}", out)
        for p in m.policies:
            if roles is None or p.player_role in roles:
                _walk(p, voc, f"policy {p.player_role}", out)
    return out


def _walk(node: Any, voc: ir.Vocabulary, where: str, out: Needs, seen_defs=()) -> None:
    # by class name and fields, which both realisations of the IR share (plain or pydantic)
    name = type(node).__name__
    if name == "TableCell" and node.commit is not None:
        return  # runs a commitment, not a primitive; walked through Commitment.inner
    if name == "PrimitiveCall":
        out.primitives.setdefault(node.name, where)
    elif name == "HeuristicRef":
        out.heuristics.setdefault(node.name, where)
    elif name == "QuantityRef":
        out.keys.setdefault(node.key, where)
    elif name == "PredicateCall":
        pdef = voc.predicate(node.name)
        if pdef is not None and pdef.key is not None:
            out.keys.setdefault(pdef.key, where)
        elif pdef is not None and pdef.definition is not None:
            if node.name not in seen_defs:  # definitions cannot recurse, but be safe
                _walk(pdef.definition, voc, where, out, (*seen_defs, node.name))
        else:
            out.natives.setdefault(node.name, where)
    if isinstance(node, tuple):
        for x in node:
            _walk(x, voc, where, out, seen_defs)
    else:
        for f in node_fields(node):
            _walk(getattr(node, f), voc, where, out, seen_defs)


def missing(need: Needs, have: Provides, commitments: Iterable[str] = ()) -> list[tuple[str, str]]:
    """``(key, message)`` problems for every need ``have`` cannot meet, one per kind.

    Keys written by the engine (``current.*``, ``<commitment>.*``) and team mates'
    global variables (``key@robot``) are never missing."""
    engine = tuple(f"{c}." for c in commitments) + _ENGINE_PREFIXES
    out = []
    kinds = (
        ("primitives", need.primitives, have.primitives),
        ("native predicates", need.natives, have.natives),
        ("heuristics", need.heuristics, have.heuristics),
    )
    for kind, used, offered in kinds:
        lack = [n for n in used if n not in offered]
        if lack:
            out.append(("behaviours", _message(have.world, kind, lack, used, offered)))
    if have.keys is not None:
        lack = [
            k for k in need.keys if k not in have.keys and not k.startswith(engine) and "@" not in k
        ]
        if lack:
            out.append(("behaviours", _message(have.world, "sensed keys", lack, need.keys, ())))
    return out


def _message(world: str, kind: str, lack: list[str], used: dict[str, str], offered) -> str:
    items = ", ".join(f"{n} (in {used[n]})" for n in lack)
    text = f"the {world} world provides no {kind}: {items}"
    if offered:
        text += f"; it has {', '.join(sorted(offered))}"
    return text
