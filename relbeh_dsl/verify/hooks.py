"""The properties the search judges as it goes: hooks on new states and on
transitions (:data:`STATE_HOOKS`, :data:`TRANSITION_HOOKS`), and the witness each records.

A state hook sees the packed code of a newly found state (as the tick produced it,
before any symmetry renaming, so the robots it names are those of the trace's last
tick); a transition hook sees the robots' local states before a tick and one robot's
option flags. Each returns ``(robot, detail)`` for a violation, or None; the first
violation of each property found is kept (breadth first: at its smallest depth). A new
property is one more hook (docs/verification.md, "Adding to the model").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from relbeh_dsl.verify.layout import Layout
from relbeh_dsl.verify.model import F_CONFLICT, F_JOIN, F_LOST
from relbeh_dsl.verify.team import STALE_SHIFT, TeamModel

#: Property names, in report order.
PROPERTIES = (
    "completeness",
    "trap",
    "reachability",
    "solitude",
    "agreement",
    "inform",
    "phantom",
    "spurious",
    "late",
)


@dataclass
class Witness:
    """The last step of a shortest violating run: ``parent --choice--> state``.

    During the search ``choice`` is the transition's ordinal among the parent's
    (:func:`.explore.choices_of` order); :func:`.explore.explore` turns it into the
    choice tuple, sets ``state`` (the index of the target's canonical form) and
    ``code``: the target as the tick produced it, the frame ``robot`` is named in."""

    parent: int
    choice: tuple | int
    state: int
    robot: int = -1  # the robot concerned, when known
    detail: str = ""
    code: int = -1


# per-option summary bits, ORed over the robots of a joint choice
M_GONE, M_LIVE, M_QD, M_QF, M_ENDED, M_LOOP, M_UNCOMMITTED, M_MISSING = (1 << k for k in range(8))


@dataclass(frozen=True)
class StateHook:
    """A property judged on every newly found state whose summary has every bit of
    ``needs`` (the OR over the robots of their option summaries, ``M_*``).
    ``check(model, layout, code)`` returns ``(robot, detail)`` for a violation, or
    None."""

    name: str
    needs: int
    check: Callable[[TeamModel, Layout, int], tuple[int, str] | None]


@dataclass(frozen=True)
class TransitionHook:
    """A property judged on a transition in which some robot's option has a flag of
    ``flags`` (``F_*``). ``check(model, before, crashed, x, flags)`` gets the robots'
    local states before the tick and robot x's option flags; it returns ``(robot,
    detail)`` for a violation, or None."""

    name: str
    flags: int
    check: Callable[[TeamModel, list, int, int, int], tuple[int, str] | None]


def _agreement(m: TeamModel, lay: Layout, code: int):
    crashed = code >> lay.s_crash & lay.m_crash
    return (-1, "") if m.disagree(lay.locs_of(code), crashed) else None


def _inform(m: TeamModel, lay: Layout, code: int):
    crashed = code >> lay.s_crash & lay.m_crash
    gap = m.inform_gap(lay.locs_of(code), lay.chan_view(code), crashed)
    return None if gap is None else (gap[0], f"partner:{gap[1]}")


def _phantom(m: TeamModel, lay: Layout, code: int):
    x = m.phantom(lay.locs_of(code), code >> lay.s_crash & lay.m_crash)
    return (x - 1, "") if x else None


def _missing(m: TeamModel, lay: Layout, code: int):
    locs = lay.locs_of(code)
    crashed = code >> lay.s_crash & lay.m_crash
    for x in range(m.R):
        if crashed != x + 1:
            p = m.missing(locs[x])
            if p:
                return x, f"missing:{p - 1}"
    return None


def _conflict(m: TeamModel, before: list, crashed0: int, x: int, fl: int):
    return (x, "conflict") if fl & F_CONFLICT else None


def _spurious(m: TeamModel, before: list, crashed0: int, x: int, fl: int):
    if not fl & F_LOST:
        return None
    y = m.spurious(before, crashed0, x, fl >> STALE_SHIFT)
    return (x, f"partner:{y - 1}") if y else None


def _late(m: TeamModel, before: list, crashed0: int, x: int, fl: int):
    """Robot x accepts a request whose initiator had already given up (left)."""
    return (x, "partner:0") if fl & F_JOIN and before[0].st == m.Q_NONE else None


#: The properties judged on states, in the order they are tried on one state. A new
#: property is one more hook here (docs/verification.md, "Adding to the model").
STATE_HOOKS: tuple[StateHook, ...] = (
    StateHook("agreement", M_QD | M_QF, _agreement),
    StateHook("inform", M_ENDED, _inform),
    StateHook("phantom", M_LOOP | M_UNCOMMITTED, _phantom),
    StateHook("completeness", M_MISSING, _missing),
)
#: The properties judged on transitions.
TRANSITION_HOOKS: tuple[TransitionHook, ...] = (
    TransitionHook("completeness", F_CONFLICT, _conflict),
    TransitionHook("spurious", F_LOST, _spurious),
    TransitionHook("late", F_JOIN, _late),
)


def transition_checks(model, hooks, violations, i, t, flags, before, crashed0) -> None:
    """Judge the transition hooks on one tick from state ``i`` (ordinal ``t``) whose
    robots' option flags are ``flags``."""
    for x, fl in enumerate(flags):
        for h in hooks:
            if fl & h.flags and h.name not in violations:
                got = h.check(model, before, crashed0, x, fl)
                if got is not None:
                    violations[h.name] = Witness(i, t, -1, got[0], got[1])


def state_checks(model, lay, hooks, violations, i, t, j, code, mt) -> None:
    """Judge the state hooks whose summary bits ``mt`` has on the new state ``code``."""
    for h in hooks:
        if mt & h.needs == h.needs and h.name not in violations:
            got = h.check(model, lay, code)
            if got is not None:
                violations[h.name] = Witness(i, t, j, got[0], got[1])
