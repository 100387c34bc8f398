"""Counterexample traces: a shortest violating run, tick by tick, in text and JSON.

A trace is rebuilt from the BFS parents: for every tick, each robot's state before and
after, the state it last heard for every partner role (``knows``), the messages sent,
lost, delayed and delivered on each channel, the ``.rb`` rules that fired (their ids)
and one valuation of the free world atoms that makes them fire (``world``). Robots are
keyed by label (:meth:`.team.TeamModel.label`): the role itself for two roles, ``A``
(the initiator), ``B``, ... for more, because which role an acceptor holds is part of
the run; each record carries its ``role``. Channels are named ``A->B`` and so on. The
JSON form is what ``relbeh run --from-trace`` replays (:mod:`relbeh_cli.replay`).
"""

from __future__ import annotations

from typing import Any

from relbeh_dsl.verify.explore import Graph, successor_code
from relbeh_dsl.verify.model import FATE_DELAY, FATE_DELIVER, FATE_LOSE, FATE_OVERTAKE, R_SWITCH
from relbeh_dsl.verify.paths import concrete_path
from relbeh_dsl.verify.team import Channel, Local, TeamModel

TRACE_VERSION = 1


def _robot(m: TeamModel, loc: Local, crashed: bool) -> dict[str, Any]:
    st, role = loc.st, loc.role
    out: dict[str, Any] = {"state": m.state_name(st), "role": m.roles[role] if role >= 0 else None}
    if st < m.N and not crashed:
        out["knows"] = {
            m.roles[i]: (m.state_name(loc.kn[i]) if loc.kn[i] < m.N else None)
            for i in range(m.R)
            if i != role
        }
        out.update(sent_ticks=loc.sent, repeat_count=loc.rep)
        if m.ext:  # phases relative to the first robot at work (the model's canonical form)
            out.update(phase=loc.ph, latches=loc.lat)
    if crashed:
        out["crashed"] = True
    return out


def _channel(m: TeamModel, ch: Channel, fate: int) -> dict[str, Any]:
    inflight, late = ch.inflight, ch.late
    ev: dict[str, Any] = {}
    if inflight >= 0:
        name = m.msg_name(inflight)
        if fate in (FATE_DELIVER, FATE_OVERTAKE):
            ev["delivered"] = [name]
        elif fate == FATE_LOSE:
            ev["lost"] = [name]
        elif fate == FATE_DELAY:
            ev["delayed"] = [name]
    if late >= 0:
        if inflight >= 0 and fate == FATE_OVERTAKE:
            ev["overtaken"] = [m.msg_name(late) + " (late, stale)"]
        else:
            ev.setdefault("delivered", []).insert(0, m.msg_name(late) + " (late)")
    return ev


def _per_option(log: list) -> list[tuple[tuple | None, list[str]]]:
    out: list[tuple[tuple | None, list[str]]] = []
    key = None
    for e in log:
        if isinstance(e, tuple):
            key = e[1]
        else:
            out.append((key, e))
            key = None
    return out


def build_trace(g: Graph, j: int) -> list[dict[str, Any]]:
    """The ticks of the shortest run from the initial state to state ``j``."""
    return [tick_of(g, k, code, ch) for k, (code, ch) in enumerate(concrete_path(g, j), 1)]


def tick_of(g: Graph, k: int, code: int, choice: tuple) -> dict[str, Any]:
    """One tick record for ``code --choice-->``."""
    m, lay = g.model, g.layout
    locs, chans, crashed0, _ = lay.decode(code)
    nlocs, _, _, _ = lay.decode(successor_code(g, code, choice))
    cr, eidx, oidx = choice
    crashed = crashed0 or cr
    robots: dict[str, Any] = {}
    fate_of: dict[int, int] = {}
    for x in range(m.R):
        e = g.entries(x, lay.group(code, x), crashed == x + 1)[eidx[x]]  # type: ignore[operator]
        for c, f in zip(m.incoming[x], e[0], strict=True):
            fate_of[c] = f
        loc = locs[x]
        events: list[str] = []
        rules: list[str] = []
        world = None
        sent = None
        if crashed == x + 1:
            events = ["crashed (silent for good)"] if cr == x + 1 else ["crashed"]
        else:
            log: list = []
            opts = m.robot_options(x, loc, e[1], log)
            key, events = _per_option(log)[oidx[x]]
            _, mid, to, _, rx = opts[oidx[x]]
            if rx is not None and rx.rules:
                rules = list(rx.rules) if rx.kind != R_SWITCH else [rx.rules[0]]
            if rx is not None and key is not None:
                rl, sit = m.decision(key)
                world = _world_witness(m.names, rl, sit, rx)
            if mid >= 0:
                sent = m.msg_name(mid) + (f" to {m.label(to)}" if to >= 0 else "")
        rec: dict[str, Any] = {
            "before": _robot(m, loc, crashed0 == x + 1),
            "after": _robot(m, nlocs[x], crashed == x + 1),
            "events": events,
            "rules": rules,
            "sent": sent,
        }
        if world is not None:
            rec["world"] = world
        robots[m.label(x)] = rec
    channels = {
        f"{m.label(y)}->{m.label(x)}": _channel(m, chans[c], fate_of[c])
        for c, (y, x) in enumerate(m.channels)
    }
    return {
        "tick": k,
        "time": round((k - 1) * m.options.tick, 6),
        "robots": robots,
        "channels": channels,
    }


def _world_witness(names, rules, sit, rx) -> list[dict[str, Any]] | None:
    """A valuation of the free atoms under which ``rules`` in ``sit`` give ``rx``."""
    from relbeh_dsl.verify.conditions import witness
    from relbeh_dsl.verify.model import R_ACCEPT, R_REQUEST

    conds = tuple(r.condition for r in rules)
    if rx.kind in (R_REQUEST, R_ACCEPT):

        def want(held: frozenset[int]) -> bool:
            return bool(held)
    elif rules and not hasattr(rules[0], "target"):  # setup rules, none taken

        def want(held: frozenset[int]) -> bool:
            return not held
    else:

        def want(held: frozenset[int]) -> bool:
            targets = {rules[i].target for i in held}
            if rx.kind == R_SWITCH:
                return targets == {names[rx.target]}
            return len(targets) > 1 if rx.rules else not targets

    val = witness(conds, sit, want)
    if val is None:
        return None
    return [
        {"atom": list(k), "value": v} for k, v in sorted(val.items(), key=lambda kv: repr(kv[0]))
    ]


def render_text(ticks: list[dict[str, Any]]) -> str:
    """A compact tick-by-tick rendering, one line per robot per tick."""
    lines = []
    for t in ticks:
        head = f"  t={t['time']:.1f}s tick {t['tick']}"
        chan = []
        for name, ev in t["channels"].items():
            for kind in ("delivered", "lost", "delayed", "overtaken"):
                for msg in ev.get(kind, []):
                    chan.append(f"{name} {kind} {msg}")
        lines.append(head + (": " + "; ".join(chan) if chan else ""))
        for who, r in t["robots"].items():
            b, a = r["before"]["state"], r["after"]["state"]
            move = b if a == b else f"{b} -> {a}"
            ev = "; ".join(r["events"])
            sent = f" sends {r['sent']}" if r["sent"] else ""
            role = r["after"]["role"] or r["before"]["role"]
            if role and role != who:  # N roles: the robot's label and the role it holds
                who = f"{who}:{role}"
            knows = r["after"].get("knows")
            belief = (
                "(believes " + ", ".join(f"{k}={v}" for k, v in knows.items()) + ")"
                if knows
                else "(outside)"
            )
            if "phase" in r["after"]:  # repeatable phases: the position's phase
                move = f"{move} #{r['after']['phase']}"
            lines.append(f"      {who:<10} {move:<26} {belief}{sent}" + (f"  [{ev}]" if ev else ""))
            if r.get("world"):
                lines.append(f"      {'':<10} world: {world_text(r['world'])}")
    return "\n".join(lines)


def world_text(world: list[dict[str, Any]]) -> str:
    """The world atoms one robot saw in one tick, as a reader writes them:
    ``has_ball, not on_own_half, status=success, running=intercept``."""
    out = []
    for a in world:
        atom, v = a["atom"], a["value"]
        kind = atom[0]
        if kind == "pred":
            out.append(atom[1] if v else f"not {atom[1]}")
        elif kind == "cmp":
            out.append(f"({_cmp_text(atom[1])}) {'holds' if v else 'fails'}")
        elif kind == "status":
            out.append(f"status={v}")
        elif kind == "cur":
            out.append(f"running={v}")
        elif kind == "prole":
            out.append(f"player_role={v}")
        elif kind == "addressed":
            out.append("addressed_to_me" if v else "not addressed_to_me")
        else:
            out.append(f"{kind}={v}")
    return ", ".join(out)


def _cmp_text(key: str) -> str:
    """A comparison atom's key (its IR as JSON), shortened to ``left op right``."""
    import json

    try:
        c = json.loads(key)
        side = lambda v: v.get("name") or v.get("value") or v.get("kind")  # noqa: E731
        return f"{side(c['left'])} {c['op']} {side(c['right'])}"
    except (ValueError, KeyError, TypeError, AttributeError):
        return "comparison"
