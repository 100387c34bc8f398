"""Counterexample traces of the N-robot model (:mod:`.team`), tick by tick.

The same record as :mod:`.trace` has for two robots, keyed by robot label (``A`` the
initiator, ``B``, ``C``, ...) instead of role, because which role an acceptor holds is
part of the run: each robot record carries its ``role`` and, in ``knows``, the state it
last heard for every partner role. Channels are named ``A->B`` and so on.
"""

from __future__ import annotations

from typing import Any

from relbeh_dsl.verify.explore import path_to
from relbeh_dsl.verify.model import FATE_DELAY, FATE_DELIVER, FATE_LOSE, FATE_OVERTAKE, R_SWITCH
from relbeh_dsl.verify.team import TeamModel
from relbeh_dsl.verify.team_explore import TeamGraph, successor_code


def _robot(m: TeamModel, loc: tuple, crashed: bool) -> dict[str, Any]:
    st, role = loc[0], loc[1]
    out: dict[str, Any] = {"state": m.state_name(st), "role": m.roles[role] if role >= 0 else None}
    if st < m.N and not crashed:
        out["knows"] = {
            m.roles[i]: (m.state_name(loc[2][i]) if loc[2][i] < m.N else None)
            for i in range(m.R)
            if i != role
        }
        out.update(sent_ticks=loc[4], repeat_count=loc[5])
        if m.ext:  # phases relative to the first robot at work (the model's canonical form)
            out.update(phase=loc[12], latches=loc[14])
    if crashed:
        out["crashed"] = True
    return out


def _channel(m: TeamModel, ch: tuple, fate: int) -> dict[str, Any]:
    inflight, late = ch[0], ch[1]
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


def build_team_trace(g: TeamGraph, j: int) -> list[dict[str, Any]]:
    """The ticks of the shortest run from the initial state to state ``j``."""
    path = path_to(g, j)  # type: ignore[arg-type]
    return [
        team_tick_of(g, k, g.codes[path[k - 1]], g.choice[path[k]]) for k in range(1, len(path))
    ]


def team_tick_of(g: TeamGraph, k: int, code: int, choice: tuple) -> dict[str, Any]:
    """One tick record for ``code --choice-->``."""
    from relbeh_dsl.verify.trace import _world_witness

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
