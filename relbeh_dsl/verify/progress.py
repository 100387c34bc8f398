"""The progress property: with symmetric requests, a commitment forms while the setup
conditions keep holding (docs/verification.md, "progress").

At run time *every* robot whose request rule holds requests (docs/protocol.md, step 2),
not only the one the main model (:mod:`.team`) calls the initiator. Two robots that
request in the same tick wait for accepts that never come (a requesting robot does not
accept), both requests expire, and with the same timers they request again together,
for ever. The main model cannot see it: it has one instance, opened by robot 0.

This module checks the setup phase on its own, for every robot able to request:

* **Stable world.** Each robot sees one fixed valuation of the world atoms for the whole
  run (setup conditions that *keep* holding), chosen among all valuations; an
  ``exclusive`` predicate (``predicate has_ball ... exclusive``: at most one robot of a
  team at a time) is true for at most one robot. No loss, no crash, every message read
  at the next decision tick; the order in which one robot hears several senders of one
  tick is free, as in the main model.
* **Premise.** Progress is owed when some robot's request rule holds and every other
  robot's accept rule holds for every role it may be offered (addressed to it when the
  request names it).
* **Claim.** Every run reaches a formed commitment: some requester has every role
  filled. The runs of one world are a finite graph (timers saturate), so "every run"
  is decided exactly: a reachable cycle of states without a formed commitment is a
  livelock (a lasso), reported as the shortest prefix into the cycle plus one round.
  Otherwise the longest run to formation is the bound printed.

The protocol step is the runtime's setup (``Relational._setup``, ``_wait_accept``,
``_receive_own`` while requesting): accept before request, the request's window from
its first request, keep-alive requests, expiry, supersede, the lapse of an accept whose
initiator fell silent, ``setup.minTimeDiff`` after every end.
``tests/verify/test_v_setup_progress.py`` runs the runtime on the same worlds.
"""

from __future__ import annotations

import itertools
from collections import deque
from dataclasses import dataclass
from typing import Any, NamedTuple

from relbeh_dsl import ir
from relbeh_dsl.verify.conditions import MAX_VALUATIONS, Situation, evaluate, free_atoms
from relbeh_dsl.verify.model import Timers

#: joint worlds (one valuation per robot) tried at most; beyond, progress is unknown
MAX_WORLDS = 20_000
#: states of one world's run graph at most
MAX_RUN_STATES = 200_000


class Profile(NamedTuple):
    """What one robot's fixed world makes of its setup rules."""

    request: int  # index of the first request rule that holds, -1: none
    accept: tuple[tuple[bool, bool], ...]  # per acceptor role: (broadcast, addressed)
    exclusive: frozenset[str]  # exclusive predicates true for it
    world: tuple[tuple[tuple, object], ...]  # one valuation giving it (for traces)


class Msg(NamedTuple):
    sender: int
    request: bool  # a request (else an accept)
    inst: int  # the instance's age in ticks when sent (since its first request)
    roles: tuple[int, ...]  # a request: robot per role (-1 unfilled); an accept: ()
    to: int  # a request's addressee (-1: broadcast)
    role: int  # an accept: the role taken
    initiator: int  # the instance's initiator


# a robot's setup state: ("I", cool, pending) | ("Q", age, sent, roles, to)
# | ("A", initiator, role, inst, sent, rep, heard, roles); pending: ((sender, roles, to,
# age), ...) in the order heard, freshest last


@dataclass
class ProgressVerdict:
    """The verdict: ``status`` proved / violated / unknown; the lasso as ticks."""

    status: str
    message: str
    ticks: list[dict[str, Any]] | None = None
    bound_ticks: int = 0


def profiles(c: ir.Commitment, exclusive: frozenset[str]) -> list[Profile]:
    """Every distinct profile a robot's world can give (at most MAX_VALUATIONS)."""
    roles = c.roles
    init = c.initiator
    acceptors = [r for r in roles if r != init]
    req_rules = [s for s in c.setup if s.kind == "request"]
    acc_rules = [s for s in c.setup if s.kind == "accept"]
    req_sit = Situation(init, "", "idle", None, None, tuple((r, None) for r in acceptors))
    acc_sits = [
        Situation(
            r,
            "",
            "idle",
            None,
            None,
            tuple((q, "request" if q == init else None) for q in roles if q != r),
        )
        for r in acceptors
    ]
    atoms: dict[tuple, tuple] = {}
    for s in req_rules:
        free_atoms(s.condition, req_sit, atoms)
    for sit in acc_sits:
        for s in acc_rules:
            free_atoms(s.condition, sit, atoms)
    atoms.pop(("addressed",), None)  # exact here: the request names me or not
    names = sorted(atoms, key=repr)
    total = 1
    for n in names:
        total *= len(atoms[n])
    if total > MAX_VALUATIONS:
        raise OverflowError(f"{total} valuations of the setup rules' world atoms")
    out: dict[tuple, Profile] = {}
    for values in itertools.product(*(atoms[n] for n in names)):
        val = dict(zip(names, values, strict=True))
        req = next((i for i, s in enumerate(req_rules) if evaluate(s.condition, req_sit, val)), -1)
        acc = []
        for sit in acc_sits:
            pair = []
            for addressed in (False, True):
                val[("addressed",)] = addressed
                pair.append(any(evaluate(s.condition, sit, val) for s in acc_rules))
            acc.append((pair[0], pair[1]))
        del val[("addressed",)]
        ex = frozenset(n[1] for n, v in val.items() if n[0] == "pred" and n[1] in exclusive and v)
        key = (req, tuple(acc), ex)
        if key not in out:
            out[key] = Profile(req, tuple(acc), ex, tuple(val.items()))
    return list(out.values())


class SetupRace:
    """The setup phase of one commitment for one fixed joint world."""

    def __init__(self, c: ir.Commitment, timers: Timers, world: tuple, to: tuple[int, ...]):
        self.c, self.T, self.world, self.to = c, timers, world, to
        self.R = len(c.roles)
        self.init_idx = c.roles.index(c.initiator)
        self.acc_roles = [i for i in range(self.R) if i != self.init_idx]
        self.cap = max(timers.timeout, timers.request, timers.expire) + 2
        self.req_rules = [s for s in c.setup if s.kind == "request"]

    def initial(self) -> tuple:
        return (tuple(("I", self.T.min_gap, ()) for _ in range(self.R)), ())

    def formed(self, s: tuple) -> bool:
        """Some requester has every role filled: the commitment formed."""
        return any(loc[0] == "Q" and -1 not in loc[5] for loc in s[0])

    def successors(self, s: tuple) -> list[tuple[tuple, list[list[str]]]]:
        """Every joint successor, with each robot's events."""
        locs, air = s
        per: list[list[tuple]] = []
        for x, loc in enumerate(locs):
            mine = [m for m in air if m.sender != x and (not m.request or m.to in (-1, x))]
            senders = len({m.sender for m in mine})
            orders = itertools.permutations(mine) if senders > 1 else (tuple(mine),)
            opts: dict[tuple, tuple] = {}
            for order in orders:
                o = self._robot(x, loc, order)
                opts.setdefault((o[0], o[1]), o)
            per.append(list(opts.values()))
        out = []
        for combo in itertools.product(*per):
            new = tuple(o[0] for o in combo)
            sent = tuple(o[1] for o in combo if o[1] is not None)
            out.append(((new, sent), [o[2] for o in combo]))
        return out

    def _robot(self, x: int, loc: tuple, heard: tuple[Msg, ...]) -> tuple:
        """Robot x's tick: deliver ``heard`` in that order, then decide. A state is
        ``(kind, cool, pending, *fields)``; pending: ``((sender, roles, to, instance
        age, message age), ...)`` in the order heard, freshest last."""
        T, cap = self.T, self.cap
        kind, cool, pend, *f = loc
        ev: list[str] = []
        pend = [(s, r, to, min(ia + 1, cap), min(ma + 1, cap)) for s, r, to, ia, ma in pend]
        own = f[0] if kind == "A" else (x if kind == "Q" else -1)
        others = []
        for m in heard:
            if m.request and m.sender != own:
                pend = [p for p in pend if p[0] != m.sender] + [
                    (m.sender, m.roles, m.to, m.inst + 1, 1)
                ]
                if kind == "I":
                    ev.append(f"heard {_lab(m.sender)}'s request")
            else:
                others.append(m)
        pend = [p for p in pend if p[3] <= T.request]  # opened too long ago: forgotten
        if kind == "I":
            return self._idle(x, min(cool + 1, T.min_gap), tuple(pend), ev)
        if kind == "Q":
            age, sent, roles, to = f
            roles = list(roles)
            for m in others:
                if not m.request and m.initiator == x and m.inst == age and roles[m.role] < 0:
                    roles[m.role] = m.sender
                    ev.append(f"{self.c.roles[m.role]} is {_lab(m.sender)}")
                    if -1 not in roles:
                        ev.append("every role filled: committed")
                        return (("Q", 0, (), age, sent, tuple(roles), to), None, ev)
            age, sent = min(age + 1, cap), min(sent + 1, T.repeat)
            if age >= T.expire:
                ev.append("request expired")
                return (("I", 0, tuple(pend)), None, ev)
            if sent >= T.repeat:
                ev.append("keep-alive")
                msg = Msg(x, True, age, tuple(roles), to, -1, x)
                return (("Q", 0, tuple(pend), age, 0, tuple(roles), to), msg, ev)
            return (("Q", 0, tuple(pend), age, sent, tuple(roles), to), None, ev)
        init, role, inst, sent, rep, ages, roles = f
        ages, roles = list(ages), list(roles)
        inst = min(inst + 1, cap)
        ages = [min(a + 1, cap) if a >= 0 else a for a in ages]
        for m in others:
            if m.sender == init and m.request and m.inst + 1 == inst:
                if m.roles[role] not in (-1, x):
                    ev.append(f"superseded: {self.c.roles[role]} is {_lab(m.roles[role])}")
                    return (("I", 0, tuple(pend)), None, ev)
                roles = [r if r >= 0 else roles[i] for i, r in enumerate(m.roles)]
                ages[self.init_idx] = 1
                rep = 0  # the initiator shows request: behind my accept (§5.4)
            elif (
                not m.request
                and m.initiator == init
                and m.inst + 1 == inst
                and m.role != role
                and roles[m.role] in (-1, m.sender)
            ):
                roles[m.role] = m.sender
                ages[m.role] = 1
        sent = min(sent + 1, T.repeat)
        if any(a > T.timeout for a in ages):
            ev.append("lost contact before the commitment formed: quit, no outcome")
            return (("I", 0, tuple(pend)), None, ev)
        msg = Msg(x, False, inst, (), -1, role, init)
        if rep < T.repeat_max:  # the initiator is known in request, behind my accept
            ev.append(f"resend ({rep + 1}/{T.repeat_max})")
            return (
                ("A", 0, tuple(pend), init, role, inst, 0, rep + 1, tuple(ages), tuple(roles)),
                msg,
                ev,
            )
        if sent >= T.repeat:
            ev.append("keep-alive")
            return (
                ("A", 0, tuple(pend), init, role, inst, 0, rep, tuple(ages), tuple(roles)),
                msg,
                ev,
            )
        return (
            ("A", 0, tuple(pend), init, role, inst, sent, rep, tuple(ages), tuple(roles)),
            None,
            ev,
        )

    def _idle(self, x: int, cool: int, pend: tuple, ev: list[str]) -> tuple:
        """Step 2 for an idle robot: accept a pending request (in the order heard),
        else request; nothing before ``setup.minTimeDiff`` has passed since its end."""
        prof: Profile = self.world[x]
        if cool >= self.T.min_gap:
            for sender, roles, to, inst, mage in pend:
                role = next((i for i in self.acc_roles if roles[i] < 0), -1)
                if role < 0 or not prof.accept[self.acc_roles.index(role)][to == x]:
                    continue
                ev.append(f"accept {self.c.roles[role]} of {_lab(sender)}'s request")
                ages = tuple(
                    -1 if i == role else (mage if i == self.init_idx else 0) for i in range(self.R)
                )
                bound = tuple(x if i == role else r for i, r in enumerate(roles))
                rest = tuple(p for p in pend if p[0] != sender)
                loc = ("A", 0, rest, sender, role, inst, 0, 0, ages, bound)
                return (loc, Msg(x, False, inst, (), -1, role, sender), ev)
            if prof.request >= 0:
                rule = self.req_rules[prof.request]
                to = self.to[x] if rule.to is not None else -1
                roles = tuple(x if i == self.init_idx else -1 for i in range(self.R))
                ev.append(f"request [{rule.id}]" + (f" to {_lab(to)}" if to >= 0 else ""))
                return (("Q", 0, pend, 0, 0, roles, to), Msg(x, True, 0, roles, to, -1, x), ev)
        return (("I", cool, pend), None, ev)


def _lab(x: int) -> str:
    return "ABCDEFGHIJKLMNOPQRSTUVWXYZ"[x]


def exclusive_predicates(vocabulary: ir.Vocabulary | None) -> frozenset[str]:
    """The predicates declared ``exclusive`` (at most one robot of a team at a time)."""
    if vocabulary is None:
        return frozenset()
    return frozenset(p.name for p in vocabulary.predicates if getattr(p, "exclusive", False))


def check_progress(
    c: ir.Commitment, tick: float, exclusive: frozenset[str] = frozenset()
) -> ProgressVerdict:
    """Judge progress for ``c`` over every stable joint world (module doc)."""
    try:
        profs = profiles(c, exclusive)
    except OverflowError as exc:
        return ProgressVerdict("unknown", f"not judged: {exc}")
    T = Timers.of(c.params, tick)
    R = len(c.roles)
    init = c.roles.index(c.initiator)
    acc_roles = [i for i in range(R) if i != init]
    req_rules = [s for s in c.setup if s.kind == "request"]
    n_worlds = len(profs) ** R
    if n_worlds > MAX_WORLDS:
        return ProgressVerdict(
            "unknown", f"not judged: {n_worlds} joint worlds (more than {MAX_WORLDS})"
        )
    best: tuple[int, tuple, tuple, list] | None = None
    bound = 0
    for world in itertools.product(profs, repeat=R):
        if any(world[a].exclusive & world[b].exclusive for a in range(R) for b in range(a)):
            continue  # an exclusive predicate true for two robots at once
        to_choices = [
            [y for y in range(R) if y != x]
            if world[x].request >= 0 and req_rules[world[x].request].to is not None
            else [-1]
            for x in range(R)
        ]
        for to in itertools.product(*to_choices):
            if not _premise(world, to, req_rules, acc_roles):
                continue
            got = _lasso(SetupRace(c, T, world, to))
            if isinstance(got, int):
                bound = max(bound, got)
            elif best is None or len(got) < best[0]:
                best = (len(got), world, to, got)
    if best is None:
        return ProgressVerdict(
            "proved",
            "a commitment forms in every run while the setup conditions keep holding: "
            f"within {bound} ticks ({bound * tick:.1f}s)",
            bound_ticks=bound,
        )
    _, world, to, path = best
    ticks = _ticks(c, world, path, tick)
    who = sorted({_lab(x) for x, p in enumerate(world) if p.request >= 0})
    n = len(path) - 1
    start = next(k for k in range(n) if path[k][0] == path[n][0])
    return ProgressVerdict(
        "violated",
        f"no commitment ever forms although the setup conditions keep holding: "
        f"{', '.join(who)} may each request, and after tick {start} the run repeats "
        f"every {n - start} ticks ({(n - start) * tick:.1f}s) for ever",
        ticks,
    )


def _premise(world: tuple, to: tuple, req_rules: list, acc_roles: list) -> bool:
    """Some robot's request rule holds and every other robot accepts it, in every role
    it may be offered."""
    for i, p in enumerate(world):
        if p.request < 0:
            continue
        if all(
            all(q.accept[k][to[i] == j] for k in range(len(acc_roles)))
            for j, q in enumerate(world)
            if j != i
        ):
            return True
    return False


def _lasso(race: SetupRace) -> int | list:
    """The longest run to formation (ticks), or a run into a cycle without one: the
    list of ``(state, events)`` from the initial state, its last state repeating an
    earlier one."""
    start = race.initial()
    parent: dict[tuple, tuple | None] = {start: None}
    succ: dict[tuple, list] = {}
    todo = deque([start])
    while todo:
        s = todo.popleft()
        if race.formed(s):
            succ[s] = []
            continue
        nxt = race.successors(s)
        succ[s] = nxt
        for t, ev in nxt:
            if t not in parent:
                parent[t] = (s, ev)
                if len(parent) > MAX_RUN_STATES:
                    raise OverflowError("setup race too large")
                todo.append(t)
    # peel off states all of whose runs form; what is left lies on or leads to a cycle
    live = {s for s in succ if not race.formed(s)}
    out_deg = {s: sum(1 for t, _ in succ[s] if t in live) for s in live}
    preds: dict[tuple, list] = {}
    for s in live:
        for t, _ in succ[s]:
            if t in live:
                preds.setdefault(t, []).append(s)
    longest: dict[tuple, int] = {s: 0 for s in succ if race.formed(s)}
    stack = [s for s in live if out_deg[s] == 0]
    done: set = set()
    while stack:
        s = stack.pop()
        done.add(s)
        longest[s] = 1 + max((longest[t] for t, _ in succ[s]), default=0)
        for p in preds.get(s, ()):
            out_deg[p] -= 1
            if out_deg[p] == 0:
                stack.append(p)
    stuck = live - done
    if not stuck:
        return longest[start]
    v = next(s for s in parent if s in stuck)  # the shallowest (BFS order)
    path: list = []
    cur: tuple | None = v
    while cur is not None:
        pe = parent[cur]
        path.append((cur, pe[1] if pe else []))
        cur = pe[0] if pe else None
    path.reverse()
    seen = {s for s, _ in path}
    cur = v
    while True:
        t, ev = next((t, ev) for t, ev in succ[cur] if t in stuck)
        path.append((t, ev))
        if t in seen:
            return path
        seen.add(t)
        cur = t


def _state_text(c: ir.Commitment, loc: tuple) -> tuple[str, str | None]:
    kind = loc[0]
    if kind == "I":
        return "idle", None
    if kind == "Q":
        return "request", c.initiator
    return "accept", c.roles[loc[4]]


def _ticks(c: ir.Commitment, world: tuple, path: list, tick: float) -> list[dict[str, Any]]:
    """The lasso as check's trace ticks (robots A, B, ...), with the stable world on every
    tick a robot reads its setup rules (what `relbeh run --from-trace` scripts)."""
    out = []
    for k in range(1, len(path)):
        (before, _), (after, evs) = path[k - 1], path[k]
        chans: dict[str, dict[str, list[str]]] = {}
        for m in before[1]:
            for y in range(len(c.roles)):
                if y != m.sender and (not m.request or m.to in (-1, y)):
                    chans.setdefault(f"{_lab(m.sender)}->{_lab(y)}", {}).setdefault(
                        "delivered", []
                    ).append("request" if m.request else "accept")
        robots = {}
        sent = {m.sender: "request" if m.request else "accept" for m in after[1]}
        for x in range(len(c.roles)):
            b, a = _state_text(c, before[0][x]), _state_text(c, after[0][x])
            r: dict[str, Any] = {
                "before": {"state": b[0], "role": b[1]},
                "after": {"state": a[0], "role": a[1]},
                "events": evs[x],
                "sent": sent.get(x),
            }
            if a[0] != "accept":  # the (stable) world every tick a setup rule is read
                r["world"] = [{"atom": list(n), "value": v} for n, v in world[x].world]
            robots[_lab(x)] = r
        out.append(
            {"tick": k, "time": round((k - 1) * tick, 6), "channels": chans, "robots": robots}
        )
    return out
