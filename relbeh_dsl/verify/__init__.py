"""Exhaustive verification of commitments under message loss (``relbeh check``).

The joint model (:mod:`.model`) is the product of both robots' commitment machines as
docs/protocol.md defines them, with world predicates free, two lossy channels (at most
``loss`` consecutive losses per direction, optional one-tick delay and a crash) and the
timers as saturating tick counters. :func:`check_commitment` explores it breadth-first
(:mod:`.explore`) and judges every property (:mod:`.properties`); a violation comes with
the shortest trace (:mod:`.trace`). :func:`tolerance` searches the largest loss budget
each property survives and the smallest timers that make it hold.

Public API::

    check_commitment(commitment, CheckOptions(loss=2, dup=True), file) -> CheckResult
    tolerance(commitment, CheckOptions(loss=2)) -> Tolerance
"""

from relbeh_dsl.verify.model import CheckOptions, JointModel, ModelError
from relbeh_dsl.verify.properties import CODES, CheckResult, PropertyResult, check_commitment
from relbeh_dsl.verify.tolerance import Tolerance, tolerance

__all__ = [
    "CODES",
    "CheckOptions",
    "CheckResult",
    "JointModel",
    "ModelError",
    "PropertyResult",
    "Tolerance",
    "check_commitment",
    "tolerance",
]
