"""Counterexample traces: a shortest violating run, tick by tick, in text and JSON.

A trace is rebuilt from the BFS parents: for every tick, each robot's state before and
after, the partner state it believes, the messages sent, lost, delayed and delivered on
each channel, and the ``.rb`` rules that fired (their ids). The JSON form is what
``relbeh run --from-trace`` replays (:mod:`relbeh_cli.replay`).
"""

from __future__ import annotations

from typing import Any

from relbeh_dsl.verify.explore import Graph, path_to
from relbeh_dsl.verify.model import (
    FATE_DELAY,
    FATE_DELIVER,
    FATE_LOSE,
    FATE_OVERTAKE,
    R_SWITCH,
    JointModel,
)

TRACE_VERSION = 1


def _robot(model: JointModel, loc: tuple, crashed: bool) -> dict[str, Any]:
    st, kn = loc[0], loc[1]
    out = {
        "state": model.state_name(st),
        "knows_partner": model.state_name(kn) if kn < model.N else None,
    }
    if st < model.N:
        out.update(heard_ticks=loc[2], sent_ticks=loc[3], repeat_count=loc[4])
    if crashed:
        out["crashed"] = True
    return out


def _channel(model: JointModel, s: tuple, off: int, fate: int) -> dict[str, Any]:
    inflight, late = s[off], s[off + 1]
    ev: dict[str, Any] = {}
    if inflight >= 0:
        name = model.state_name(inflight)
        if fate in (FATE_DELIVER, FATE_OVERTAKE):
            ev["delivered"] = [name]
        elif fate == FATE_LOSE:
            ev["lost"] = [name]
        elif fate == FATE_DELAY:
            ev["delayed"] = [name]
    if late >= 0:
        if inflight >= 0 and fate == FATE_OVERTAKE:
            ev["overtaken"] = [model.state_name(late) + " (late, stale)"]
        else:
            ev.setdefault("delivered", []).insert(0, model.state_name(late) + " (late)")
    return ev


def build_trace(g: Graph, j: int) -> list[dict[str, Any]]:
    """The ticks of the shortest run from the initial state to state ``j``."""
    m = g.model
    path = path_to(g, j)
    ticks = []
    for k in range(1, len(path)):
        s, ns = g.states[path[k - 1]], g.states[path[k]]
        cr, fab, fba, ia, ib = g.choice[path[k]]
        ticks.append(_tick(m, k, s, ns, (cr, fab, fba, ia, ib)))
    return ticks


def tick_of(m: JointModel, k: int, s: tuple, choice: tuple) -> dict[str, Any]:
    """One tick record for ``s --choice-->`` (used for transition witnesses)."""
    from relbeh_dsl.verify.explore import successor

    return _tick(m, k, s, successor(m, s, choice), choice)


def _tick(m: JointModel, k: int, s: tuple, ns: tuple, choice: tuple) -> dict[str, Any]:
    cr, fab, fba, ia, ib = choice
    crashed = s[16] or cr
    robots = {}
    chans = {
        f"{m.roles[0]}->{m.roles[1]}": _channel(m, s, 10, fab),
        f"{m.roles[1]}->{m.roles[0]}": _channel(m, s, 13, fba),
    }
    delivered = {0: _delivered(m, s, 13, fba), 1: _delivered(m, s, 10, fab)}
    for x, idx in ((0, ia), (1, ib)):
        loc = s[5 * x : 5 * x + 5]
        events: list[str] = []
        rules: list[str] = []
        world = None
        if crashed == x + 1:
            events = ["crashed (silent for good)"] if cr == x + 1 else ["crashed"]
        else:
            log: list = []
            opts = m.robot_options(x, loc, delivered[x], log)
            keys = [e[1] for e in log if isinstance(e, tuple)]
            evs = [e for e in log if not isinstance(e, tuple)]
            events = evs[idx] if idx < len(evs) else []
            rx = opts[idx][3]
            if rx is not None and rx.rules:
                rules = list(rx.rules) if rx.kind != R_SWITCH else [rx.rules[0]]
            if rx is not None and idx < len(keys):
                world = _witness(m, x, keys[idx], rx)
        out = ns[10] if x == 0 else ns[13]
        robots[m.roles[x]] = {
            "before": _robot(m, loc, s[16] == x + 1),
            "after": _robot(m, ns[5 * x : 5 * x + 5], crashed == x + 1),
            "events": events,
            "rules": rules,
            "sent": m.state_name(out) if out >= 0 else None,
        }
        if world is not None:
            robots[m.roles[x]]["world"] = world
    return {
        "tick": k,
        "time": round((k - 1) * m.options.tick, 6),
        "robots": robots,
        "channels": chans,
    }


def _witness(m: JointModel, x: int, key: tuple, rx) -> list[dict[str, Any]] | None:
    """Values of the free world atoms that make the robot choose ``rx`` at ``key``:
    what ``relbeh run --from-trace`` scripts (None if no valuation was found)."""
    rules, sit = m.decision(x, key)
    return _world_witness(m.names, rules, sit, rx)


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


def _delivered(m: JointModel, s: tuple, off: int, fate: int) -> int:
    for f in m.channel_options(s[off : off + 3]):
        if f[0] == fate:
            return f[1]
    return -1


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
            if "role" in r["after"]:  # N roles: robot label and the role it holds
                role = r["after"]["role"] or r["before"]["role"] or "-"
                who = f"{who}:{role}"
                knows = r["after"].get("knows")
                belief = (
                    "(believes " + ", ".join(f"{k}={v}" for k, v in knows.items()) + ")"
                    if knows
                    else "(outside)"
                )
                if "phase" in r["after"]:  # repeatable phases: the position's phase
                    move = f"{move} #{r['after']['phase']}"
            else:
                belief = f"(believes partner {r['after'].get('knows_partner')})"
            lines.append(f"      {who:<10} {move:<26} {belief}{sent}" + (f"  [{ev}]" if ev else ""))
    return "\n".join(lines)
