"""Tolerance search (``relbeh check --tolerance``): how much loss each property survives,
and the smallest contact.timeout / repeat.max that make the timing properties hold.

Each answer comes from full checks: largest L is the largest budget such that the
property is proved for every budget 0..L; "any" means it is proved with unbounded loss
(for the safety properties that implies every budget; trap and reachability, which are
not monotone in L, must also hold at every budget scanned).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

from relbeh_dsl import ir
from relbeh_dsl.verify.conditions import inline_definitions
from relbeh_dsl.verify.explore import PROPERTIES
from relbeh_dsl.verify.model import CheckOptions, Timers
from relbeh_dsl.verify.properties import check_commitment

MAX_LOSS = 8
#: Properties that can only get worse with a larger loss budget (safety properties).
MONOTONE = ("completeness", "solitude", "agreement", "inform", "phantom", "spurious")


@dataclass
class Tolerance:
    """Largest loss budget per property (-1: fails even without loss; ``"any"``:
    survives unbounded loss) and the smallest timers for ``options.loss``."""

    commitment: str
    options: CheckOptions
    largest_loss: dict[str, int | str] = field(default_factory=dict)
    min_contact_timeout: float | None = None  # makes ``spurious`` hold at options.loss
    min_repeat_max: int | None = None  # makes ``inform`` hold at options.loss
    checks: int = 0
    seconds: float = 0.0
    complete: bool = True
    #: the figures a check that ran out of its state budget decided (property names,
    #: ``"contact.timeout"``, ``"repeat.max"``): each is a bound, not the exact figure
    limited: set[str] = field(default_factory=set)

    def to_json(self) -> dict[str, Any]:
        return {
            "commitment": self.commitment,
            "loss": self.options.loss,
            "largest_loss": self.largest_loss,
            "min_contact_timeout_s": self.min_contact_timeout,
            "min_repeat_max": self.min_repeat_max,
            "checks": self.checks,
            "seconds": round(self.seconds, 3),
            "complete": self.complete,
            "limited": sorted(self.limited),
        }


def _with_params(c: ir.Commitment, **upd: Any) -> ir.Commitment:
    return c.model_copy(update={"params": c.params.model_copy(update=upd)})


def tolerance(
    commitment: ir.Commitment,
    options: CheckOptions | None = None,
    vocabulary: ir.Vocabulary | None = None,
    max_loss: int = MAX_LOSS,
) -> Tolerance:
    """Search loss budgets 0..max_loss (then unbounded) and the timer minima
    (``vocabulary``: its defined predicates are evaluated, as by check_commitment)."""
    options = options or CheckOptions(loss=2)
    commitment = inline_definitions(commitment, vocabulary)
    t0 = time.perf_counter()
    tol = Tolerance(commitment.name, options)
    # Safety properties only get worse with more loss (every run under budget L is a
    # run under L + 1), so one check with unbounded loss settles those it proves.
    unbounded = check_commitment(commitment, dataclasses.replace(options, loss=None))
    tol.checks += 1
    tol.complete &= unbounded.complete
    settled = {p.name for p in unbounded.properties if p.status == "proved" and p.name in MONOTONE}
    alive = {p: p not in settled for p in PROPERTIES}
    for p in PROPERTIES:
        tol.largest_loss[p] = "any" if p in settled else -1
    for loss in range(max_loss + 1):
        if not any(alive[p] for p in MONOTONE):
            break  # every safety property settled; trap/reachability were scanned so far
        res = check_commitment(commitment, dataclasses.replace(options, loss=loss))
        tol.checks += 1
        tol.complete &= res.complete
        for pr in res.properties:
            if not alive.get(pr.name, False):  # progress: no loss in its model
                continue
            if pr.status in ("proved", "not applicable"):
                tol.largest_loss[pr.name] = loss
            else:
                alive[pr.name] = False
                if pr.status == "unknown":  # the budget ran out: L may be larger
                    tol.limited.add(pr.name)
    for p in ("trap", "reachability"):  # not monotone: held at every budget scanned
        if alive[p] and unbounded.prop(p).status == "proved":
            tol.largest_loss[p] = "any"
    for p in PROPERTIES:  # survived every budget scanned, unbounded loss not settled
        if alive[p] and tol.largest_loss[p] != "any" and unbounded.prop(p).status == "unknown":
            tol.limited.add(p)
    if options.loss is not None:
        before = tol.complete
        tol.complete = True
        tol.min_contact_timeout = _min_timeout(commitment, options, options.loss, tol)
        if not tol.complete:
            tol.limited.add("contact.timeout")
        before &= tol.complete
        tol.complete = True
        tol.min_repeat_max = _min_repeat(commitment, options, options.loss, tol)
        if not tol.complete:
            tol.limited.add("repeat.max")
        tol.complete &= before
    tol.seconds = time.perf_counter() - t0
    return tol


def nested_tolerance(levels: list[Tolerance]) -> dict[str, int | str]:
    """A nested commitment's largest loss per property: the smallest over its levels
    (the outer and each bound inner), since the compositional proof needs every level;
    ``"any"`` only when every level survives unbounded loss."""
    out: dict[str, int | str] = {}
    for p in PROPERTIES:
        vals = [t.largest_loss.get(p, -1) for t in levels]
        nums = [v for v in vals if v != "any"]
        out[p] = min(nums) if nums else "any"
    return out


def _holds(c: ir.Commitment, options: CheckOptions, prop: str, tol: Tolerance) -> bool:
    res = check_commitment(c, options)
    tol.checks += 1
    tol.complete &= res.complete
    return res.prop(prop).status == "proved"


def _min_timeout(
    c: ir.Commitment, options: CheckOptions, loss: int, tol: Tolerance
) -> float | None:
    tick = options.tick
    rep = Timers.of(c.params, tick).repeat
    lo, hi = 1, (loss + 2) * rep + 4  # in ticks; hi is generous
    if not _holds(_with_params(c, contact_timeout=hi * tick), options, "spurious", tol):
        return None
    while lo < hi:  # smallest k with the property (monotone in the timeout)
        mid = (lo + hi) // 2
        if _holds(_with_params(c, contact_timeout=mid * tick), options, "spurious", tol):
            hi = mid
        else:
            lo = mid + 1
    return round(lo * tick, 6)


def _min_repeat(c: ir.Commitment, options: CheckOptions, loss: int, tol: Tolerance) -> int | None:
    for k in range(0, loss + 3):
        if _holds(_with_params(c, repeat_max=k), options, "inform", tol):
            return k
    return None
