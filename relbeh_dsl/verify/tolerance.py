"""Tolerance search (``relbeh check --tolerance``): how much loss each property survives,
and the smallest contact.timeout / repeat.max that make the timing properties hold.

Each answer is a series of full checks (no extrapolation): largest L is the largest
budget such that the property is proved for every budget 0..L; "any" means it is proved
even with unbounded loss.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

from relbeh_dsl import ir
from relbeh_dsl.verify.explore import PROPERTIES
from relbeh_dsl.verify.model import CheckOptions, Timers
from relbeh_dsl.verify.properties import check_commitment

MAX_LOSS = 8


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
        }


def _with_params(c: ir.Commitment, **upd: Any) -> ir.Commitment:
    return c.model_copy(update={"params": c.params.model_copy(update=upd)})


def tolerance(
    commitment: ir.Commitment, options: CheckOptions | None = None, max_loss: int = MAX_LOSS
) -> Tolerance:
    """Search loss budgets 0..max_loss (then unbounded) and the timer minima."""
    options = options or CheckOptions(loss=2)
    t0 = time.perf_counter()
    tol = Tolerance(commitment.name, options)
    alive = {p: True for p in PROPERTIES}
    for p in PROPERTIES:
        tol.largest_loss[p] = -1
    for loss in range(max_loss + 1):
        res = check_commitment(commitment, dataclasses.replace(options, loss=loss))
        tol.checks += 1
        tol.complete &= res.complete
        for pr in res.properties:
            if alive[pr.name] and pr.status in ("proved", "not applicable"):
                tol.largest_loss[pr.name] = loss
            else:
                alive[pr.name] = False
        if not any(alive.values()):
            break
    if any(alive.values()):
        res = check_commitment(commitment, dataclasses.replace(options, loss=None))
        tol.checks += 1
        tol.complete &= res.complete
        for pr in res.properties:
            if alive[pr.name] and pr.status == "proved":
                tol.largest_loss[pr.name] = "any"
    if options.loss is not None:
        tol.min_contact_timeout = _min_timeout(commitment, options, tol)
        tol.min_repeat_max = _min_repeat(commitment, options, tol)
    tol.seconds = time.perf_counter() - t0
    return tol


def _holds(c: ir.Commitment, options: CheckOptions, prop: str, tol: Tolerance) -> bool:
    res = check_commitment(c, options)
    tol.checks += 1
    tol.complete &= res.complete
    return res.prop(prop).status == "proved"


def _min_timeout(c: ir.Commitment, options: CheckOptions, tol: Tolerance) -> float | None:
    tick = options.tick
    rep = Timers.of(c.params, tick).repeat
    lo, hi = 1, (options.loss + 2) * rep + 4  # in ticks; hi is generous
    if not _holds(_with_params(c, contact_timeout=hi * tick), options, "spurious", tol):
        return None
    while lo < hi:  # smallest k with the property (monotone in the timeout)
        mid = (lo + hi) // 2
        if _holds(_with_params(c, contact_timeout=mid * tick), options, "spurious", tol):
            hi = mid
        else:
            lo = mid + 1
    return round(lo * tick, 6)


def _min_repeat(c: ir.Commitment, options: CheckOptions, tol: Tolerance) -> int | None:
    for k in range(0, options.loss + 3):
        if _holds(_with_params(c, repeat_max=k), options, "inform", tol):
            return k
    return None
