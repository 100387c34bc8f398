"""Verdicts per property, with the shortest counterexample as a diagnostic on the ``.rb``.

The properties (docs/verification.md explains each with a real counterexample):

* ``completeness``: every situation has exactly one reaction: no two rules to different
  targets hold at once (a conflict), and a partner seen in a state neither ahead nor
  behind mine (parallel states, opposite end states) meets a rule that reacts to it;
* ``trap``: from every reachable joint state both robots can leave the commitment;
* ``reachability``: every declared state is entered in some run;
* ``solitude``: nobody stays committed more than contact.timeout plus the last
  message's flight after its partner left or crashed (the tight bound is reported);
* ``agreement``: nobody ends in done while the other ends in failed;
* ``inform``: an end switch reaches a partner still working in the commitment before
  the sender stops resending or leaves;
* ``phantom``: nobody runs a Loop state unless the partner committed too;
* ``spurious``: nobody loses contact with a partner that is still committed;
* ``late``: nobody accepts a request whose initiator has already given up on it
  (request.timeout runs from the instance's first request on both sides);
* ``progress``: with every robot free to request, a commitment forms while the setup
  conditions keep holding (:mod:`.progress`, its own model of the setup phase).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

from relbeh_dsl import ir
from relbeh_dsl.diagnostics import Diagnostic, Severity
from relbeh_dsl.proof_radio import covered
from relbeh_dsl.spans import location
from relbeh_dsl.verify.conditions import inline_definitions
from relbeh_dsl.verify.explore import PROPERTIES, Graph, Progress, explore
from relbeh_dsl.verify.model import CheckOptions, ModelError
from relbeh_dsl.verify.paths import stuck_run, traps
from relbeh_dsl.verify.progress import check_progress, exclusive_predicates
from relbeh_dsl.verify.team import Joint, TeamModel
from relbeh_dsl.verify.trace import build_trace, tick_of

Status = Literal["proved", "violated", "not applicable", "unknown"]

CODES = {
    "completeness": "RB601",
    "trap": "RB602",
    "reachability": "RB603",
    "solitude": "RB604",
    "agreement": "RB605",
    "inform": "RB606",
    "phantom": "RB607",
    "spurious": "RB608",
    "late": "RB611",
    "progress": "RB612",
    "budget": "RB609",
    "model": "RB610",
}

TITLES = {
    "completeness": "exactly one reaction in every situation",
    "trap": "no deadlock or trap",
    "reachability": "every declared state reachable",
    "solitude": "bounded solitude",
    "agreement": "agreement on the outcome",
    "inform": "inform before quitting",
    "phantom": "no phantom commitment",
    "spurious": "no spurious lost contact",
    "late": "no late joiner",
    "progress": "progress with every robot free to request",
}
#: every property reported, in order: the search's, then progress (its own model)
REPORTED = (*PROPERTIES, "progress")


@dataclass
class PropertyResult:
    """One property of one commitment: verdict, explanation, shortest trace."""

    name: str
    status: Status
    message: str = ""
    rules: tuple[str, ...] = ()
    trace: list[dict[str, Any]] | None = None
    bound_s: float | None = None

    @property
    def length(self) -> int | None:
        return None if self.trace is None else len(self.trace)

    def to_json(self) -> dict[str, Any]:
        return {
            "property": self.name,
            "title": TITLES.get(self.name, self.name),
            "status": self.status,
            "message": self.message,
            "rules": list(self.rules),
            "length": self.length,
            "bound_s": self.bound_s,
            "trace": self.trace,
        }


@dataclass
class CheckResult:
    """The verdicts for one commitment under one :class:`CheckOptions`."""

    commitment: str
    options: CheckOptions
    states: int = 0
    transitions: int = 0
    depth: int = 0
    seconds: float = 0.0  # the whole check: search, trap analysis, traces
    search_seconds: float = 0.0  # the breadth-first search alone
    complete: bool = True
    #: states are orbits under renaming the acceptors (``CheckOptions.symmetry``)
    reduced: bool = False
    properties: list[PropertyResult] = field(default_factory=list)
    diagnostics: list[Diagnostic] = field(default_factory=list)

    @property
    def violated(self) -> list[PropertyResult]:
        return [p for p in self.properties if p.status == "violated"]

    @property
    def ok(self) -> bool:
        """Every property proved over the whole state space."""
        return self.complete and all(p.status == "proved" for p in self.properties)

    def prop(self, name: str) -> PropertyResult:
        return next(p for p in self.properties if p.name == name)

    def to_json(self) -> dict[str, Any]:
        o = self.options
        return {
            "commitment": self.commitment,
            "options": {
                "loss": o.loss,
                "dup": o.dup,
                "reorder": o.reorder,
                "crash": o.crash,
                "tick": o.tick,
                "max_states": o.max_states,
                "symmetry": o.symmetry,
            },
            "states": self.states,
            "transitions": self.transitions,
            "depth": self.depth,
            "seconds": round(self.seconds, 4),
            "complete": self.complete,
            "symmetry_reduced": self.reduced,
            "ok": self.ok,
            "radio": covered(o),
            "properties": [p.to_json() for p in self.properties],
        }


def check_commitment(
    commitment: ir.Commitment,
    options: CheckOptions | None = None,
    file: str = "<ir>",
    progress: Progress | None = None,
    vocabulary: ir.Vocabulary | None = None,
    stage: Callable[[str], None] | None = None,
    setup: Literal["symmetric", "bound"] = "symmetric",
) -> CheckResult:
    """Explore the joint model of ``commitment`` and judge every property.

    ``progress(expanded, found)`` is called now and then during the search, and
    ``stage(what)`` when the trap analysis and the traces begin (they can take as long
    as the search).
    ``vocabulary``: the module's; its defined predicates are evaluated, not free, and
    its ``exclusive`` predicates held by one robot at a time (progress).
    ``setup="bound"``: a nested cell's bound instance, whose binding names the
    initiator, so progress (every robot free to request) is not judged (not reported).

    Pure: never mutates its input. A state budget overrun gives ``complete=False``,
    every unviolated property ``unknown`` and an RB609 error (never a partial proof).
    """
    options = options or CheckOptions()
    t0 = time.perf_counter()
    res = CheckResult(commitment.name, options)
    commitment = inline_definitions(commitment, vocabulary)
    try:
        model = make_model(commitment, options)
    except ModelError as exc:
        res.properties = [PropertyResult(p, "not applicable", str(exc)) for p in REPORTED]
        res.diagnostics.append(
            Diagnostic(
                CODES["model"],
                Severity.WARNING,
                f"not verified: {exc}",
                file,
                location(commitment.span),
            )
        )
        return res
    g = explore(model, progress=progress)
    res.states, res.transitions, res.depth = len(g.states), g.transitions, g.max_depth
    res.search_seconds = g.seconds
    res.reduced = bool(g.layout.perms)
    res.complete = g.complete
    if stage is not None and g.complete:
        stage(f"{len(g.codes):,} states; trap analysis")
    trap = traps(g) if g.complete else -1
    if stage is not None:
        stage(f"{len(g.codes):,} states; verdicts and shortest traces")
    for name in PROPERTIES:
        res.properties.append(_judge(name, model, g, trap))
    if setup != "bound":  # a bound instance: its binding names the initiator
        res.properties.append(_progress(commitment, options, vocabulary))
    res.seconds = time.perf_counter() - t0  # search, trap analysis and traces
    if not g.complete:
        res.diagnostics.append(
            Diagnostic(
                CODES["budget"],
                Severity.ERROR,
                f"state budget exceeded: {options.max_states} states explored for {commitment.name!r}; "
                "properties not violated so far are unknown, not proved",
                file,
                location(commitment.span),
                ("help: raise --max-states, or lower --loss",),
            )
        )
    for p in res.properties:
        if p.status == "violated":
            res.diagnostics.append(_diagnostic(p, commitment, model, file))
    return res


def _progress(
    c: ir.Commitment, options: CheckOptions, vocabulary: ir.Vocabulary | None
) -> PropertyResult:
    v = check_progress(c, options.tick, exclusive_predicates(vocabulary))
    rules = tuple(s.id for s in c.setup if s.kind == "request")
    bound = v.bound_ticks * options.tick if v.status == "proved" else None
    return PropertyResult("progress", v.status, v.message, rules, v.ticks, bound)  # type: ignore[arg-type]


def make_model(commitment: ir.Commitment, options: CheckOptions) -> TeamModel:
    """The joint model for ``commitment`` (:mod:`.team`, any number of roles >= 2)."""
    return TeamModel(commitment, options)


def _path_trace(g: Graph, w) -> list[dict[str, Any]]:
    head = build_trace(g, w.parent)
    return [*head, tick_of(g, len(head) + 1, g.codes[w.parent], w.choice)]


def _who(m: TeamModel, x: int, s: Joint | None = None) -> str:
    """Robot ``x`` in a message: its label, and with more than two roles the role it
    holds in decoded state ``s``."""
    role = s.locs[x].role if s is not None else -1
    if m.R == 2 or role < 0:
        return m.label(x)
    return f"{m.label(x)} ({m.roles[role]})"


def _judge(name: str, m: TeamModel, g: Graph, trap: int) -> PropertyResult:
    c = m.commitment
    w = g.violations.get(name)
    tick = m.options.tick
    two = m.R == 2  # wording only: "both robots", "the partner"
    if name == "reachability":
        entered = {st for _, st in g.entered}
        missing = [n for i, n in enumerate(m.names) if i not in entered]
        if not missing:
            return PropertyResult(name, "proved", "every declared state is entered in some run")
        if not g.complete:
            return PropertyResult(name, "unknown", "not entered so far: " + ", ".join(missing))
        return PropertyResult(
            name, "violated", "never entered: " + ", ".join(missing), tuple(missing)
        )
    if name == "trap":
        if not g.complete:
            return PropertyResult(name, "unknown", "state space not fully explored")
        both = "both robots" if two else "every robot"
        if trap < 0:
            return PropertyResult(name, "proved", f"from every reachable state {both} can leave")
        s = g.states[trap]
        stuck = [
            _who(m, x, s) + " in " + m.state_name(loc.st)
            for x, loc in enumerate(s.locs)
            if loc.st < m.N
        ]
        trace = build_trace(g, trap)
        for code, choice in stuck_run(g, trap):
            trace.append(tick_of(g, len(trace) + 1, code, choice))
        msg = (
            f"trapped after tick {g.depth[trap]}: from there ({', '.join(stuck)}) no run lets "
            f"{both} leave; the trace goes on until the run cycles"
        )
        return PropertyResult(name, "violated", msg, (), trace)
    if w is None:
        if not g.complete:
            return PropertyResult(name, "unknown", "no violation within the state budget")
        partner = "the partner" if two else "a partner"
        msg = {
            "completeness": "no conflict, and every partner state is met by a reaction",
            "solitude": f"tight bound {g.max_alone * tick:.1f}s after {partner} left "
            f"(contact.timeout {c.params.contact_timeout:g}s)",
            "agreement": f"{'both' if two else 'all'} robots always end in the same end state",
            "inform": "every end switch reaches a partner still at work",
            "phantom": "nobody runs a Loop state without a committed partner",
            "spurious": "contact is never lost with a committed partner",
            "late": "nobody accepts a request its initiator has given up",
        }[name]
        bound = g.max_alone * tick if name == "solitude" else None
        return PropertyResult(name, "proved", msg, (), None, bound)
    trace = _path_trace(g, w)
    last = trace[-1]["robots"]
    roles = m.roles
    end = g.layout.decode(w.code)  # the frame the witness names its robots in
    other = int(w.detail.split(":")[1]) if ":" in w.detail else 1 - w.robot
    rules: tuple[str, ...] = ()
    if name == "completeness":
        r = last[m.label(w.robot)]
        if w.detail == "conflict":
            rules = tuple(r["rules"])
            msg = (
                # the state the rules leave: after a follow in the same tick, the new one
                f"conflict: {_who(m, w.robot, end)} in {r['after']['state']} has rules to "
                f"different targets holding at once ({', '.join(rules)})"
            )
        else:
            loc = end.locs[w.robot]
            st, kn = loc.st, loc.kn[other]
            seen = roles[other] if two else f"{roles[other]}"
            msg = (
                f"missing reaction: {_who(m, w.robot, end)} in {m.names[st]} sees {seen} "
                f"in {m.names[kn]} (neither ahead nor behind) and no rule from {m.names[st]} "
                "reacts to it"
            )
            rules = (m.names[st],)
    elif name == "agreement":
        rules = tuple(_end_rules(trace))
        if two:
            a, b = (last[m.label(x)]["after"]["state"] for x in (0, 1))
            msg = f"{roles[0]} ends in {a} but {roles[1]} in {b}"
        else:
            msg = "the robots end in different end states: " + ", ".join(
                f"{_who(m, x, end)} {last[m.label(x)]['after']['state']}" for x in range(m.R)
            )
    elif name == "solitude":
        partner = "its partner" if two else "a partner"
        msg = f"a robot stayed committed more than {m.solitude_bound * tick:.1f}s after {partner} left"
    elif name == "inform":
        x = m.label(w.robot)
        rules = tuple(_end_rules(trace, x))
        after = last[x]["after"]["state"]
        who, peer = _who(m, w.robot, end), _who(m, other, end)
        if after.startswith("left"):
            msg = (
                f"{who} left in {after[5:-1]} and its last message was lost: {peer} "
                "still works in the commitment without knowing"
            )
        else:
            msg = (
                f"{who}'s end state never reached {peer} (still working), and no robot that "
                "ended will send it an end state again"
            )
    elif name == "phantom":
        msg = (
            "a robot runs a Loop state while its partner never committed"
            if two
            else f"{_who(m, w.robot, end)} runs a Loop state while a partner never committed"
        )
        rules = tuple(_last_rules(trace))
    elif name == "late":
        msg = (
            f"{_who(m, w.robot, end)} accepts a request {_who(m, 0, end)} has already given "
            f"up (request.timeout {c.params.request_timeout:g}s)"
        )
        rules = tuple(_last_rules(trace))
    else:  # spurious
        whom = "a partner still committed" if two else f"{_who(m, other, end)}, still committed"
        msg = (
            f"{_who(m, w.robot, end)} lost contact with {whom}: with loss <= {m.options.loss}, "
            f"contact.repeat {c.params.contact_repeat:g}s and contact.timeout {c.params.contact_timeout:g}s"
        )
    return PropertyResult(name, "violated", msg, rules, trace)


def _ends_in_lost_contact(trace: list[dict] | None) -> bool:
    """Some robot of the trace quit on a lost contact."""
    return any(
        e.startswith(("lost contact", "quit: lost contact"))
        for t in trace or ()
        for r in t["robots"].values()
        for e in r["events"]
    )


def _end_rules(trace: list[dict], role: str | None = None) -> list[str]:
    out: list[str] = []
    for t in trace:
        for r, rec in t["robots"].items():
            if role is not None and r != role:
                continue
            if (
                rec["after"]["state"] in (ir.DONE, ir.FAILED)
                and rec["before"]["state"] != rec["after"]["state"]
            ):
                out.extend(x for x in rec["rules"] if x not in out)
    return out


def _last_rules(trace: list[dict]) -> list[str]:
    for t in reversed(trace):
        for rec in t["robots"].values():
            if rec["rules"]:
                return rec["rules"]
    return []


def _diagnostic(p: PropertyResult, c: ir.Commitment, m: TeamModel, file: str) -> Diagnostic:
    span = c.span
    by_id = {r.id: r for r in c.rules} | {s.id: s for s in c.setup}
    for rid in p.rules:
        if rid in by_id and by_id[rid].span is not None:
            span = by_id[rid].span
            break
        st = c.state(rid)
        if st is not None and st.span is not None:
            span = st.span
            break
    notes = []
    if p.length is not None and p.name == "progress":
        notes.append(f"a run of {p.length} ticks whose last ones repeat for ever; see the trace")
    elif p.length is not None:
        notes.append(
            f"shortest counterexample: {p.length} ticks ({p.length * m.options.tick:.1f}s); see the trace"
        )
    for rid in p.rules:
        notes.append(f"rule involved: {rid}")
    help_ = {
        "agreement": "help: declare `tiebreak failed` (or `tiebreak done`) in the behaviour",
        "inform": f"help: raise repeat.max to at least the loss budget ({m.options.loss})",
        "spurious": f"help: contact.timeout must be at least (L+1) x contact.repeat "
        f"= {(m.options.loss or 0) + 1} x {c.params.contact_repeat:g}s for keep-alives to survive "
        f"{m.options.loss} losses",
        "completeness": "help: make the rules exclusive, or add a rule reacting to the partner's state",
        "phantom": "help: move into the Loop only on the initiator's side (`me == <initiator>`)",
        "late": "help: an acceptor must count request.timeout from the instance's first "
        "request (docs/protocol.md), not from the last keep-alive",
        "progress": "help: make the request rule hold for one robot at a time: test a "
        "predicate declared `exclusive` (at most one robot of a team holds it), or a "
        "player role only the initiator can have",
    }.get(p.name)
    lost = _ends_in_lost_contact(p.trace)
    bound = f"{(m.options.loss or 0) + 1} x {c.params.contact_repeat:g}s"
    if p.name == "agreement" and lost:
        help_ = (
            "help: a robot quit on a lost contact, keeping its own end state, so no "
            f"tiebreak could run; make contact loss impossible (contact.timeout >= {bound})"
        )
    elif p.name == "agreement" and c.tiebreak is not None:
        help_ = (
            "help: the tiebreak runs only once every partner is known ended; a robot that "
            "crashed or left early never is, so the others quit keeping their own end states"
        )
    if p.name == "inform" and (lost or m.timers.repeat_max >= (m.options.loss or 0)):
        help_ = (
            f"help: repeat.max ({m.timers.repeat_max}) already covers the loss budget; the "
            "end state was sent once on a lost contact (docs/protocol.md): keep contact "
            f"from being lost with a working partner (contact.timeout >= {bound})"
        )
    if help_:
        notes.append(help_)
    return Diagnostic(
        CODES[p.name],
        Severity.ERROR,
        f"{c.name}: {TITLES[p.name]} violated: {p.message}",
        span.file if span is not None and span.file else file,  # inherited rules: the base
        location(span),
        tuple(notes),
    )
