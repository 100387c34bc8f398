"""Exhaustive verification of commitments under message loss (``relbeh check``).

The joint model (:mod:`.team`, any number of roles >= 2) is the product of
the robots' commitment machines, one robot per role, as docs/protocol.md defines them,
with world predicates free, one lossy channel per ordered pair of robots (at most
``loss`` consecutive losses each, optional one-tick delay and a crash) and the timers
as saturating tick counters. :func:`check_commitment` explores it breadth-first
(:mod:`.explore`) and judges every property (:mod:`.properties`); a violation comes with
the shortest trace (:mod:`.trace`). :func:`tolerance` searches the largest loss budget
each property survives and the smallest timers that make it hold.

Public API::

    check_commitment(commitment, CheckOptions(loss=2, dup=True), file) -> CheckResult
    tolerance(commitment, CheckOptions(loss=2)) -> Tolerance
"""

from relbeh_dsl.verify.model import CheckOptions, ModelError
from relbeh_dsl.verify.properties import CODES, CheckResult, PropertyResult, check_commitment
from relbeh_dsl.verify.team import TeamModel
from relbeh_dsl.verify.tolerance import Tolerance, tolerance

__all__ = [
    "CODES",
    "CheckOptions",
    "CheckResult",
    "ModelError",
    "PropertyResult",
    "TeamModel",
    "Tolerance",
    "check_commitment",
    "tolerance",
]
