"""The joint model of a commitment in Promela, for a cross-check by SPIN.

:func:`to_promela` writes the model of :mod:`relbeh_dsl.verify.team` as one Promela
process (:mod:`relbeh_dsl.export.promela_team`): every loop iteration is one joint tick
inside an ``atomic`` block of a fixed number of steps, so SPIN's breadth-first search
(``-DBFS``) finds shortest counterexamples in ticks, as the Python checker does. Each
tick prints ``TICK`` so a replayed trail counts its ticks.

What the two share is only the static analysis of the rule conditions (which reactions
the free world can choose in each situation, computed from the IR by
:mod:`relbeh_dsl.verify.conditions`): the protocol step, the channels, the timers and the
properties are written a second time, in Promela. Every property is an assertion
guarded by ``CHK_<name>``; all are on unless SPIN is run with ``-DONLY -DCHK_<name>``.
``trap`` and ``reachability`` are graph properties (not assertions) and are checked by
the Python checker only; ``-DONLY -DCHK_unreached_<s>`` asks SPIN whether state ``s`` is
ever entered (an assertion that nobody is in it, off by default). Repeatable phases and
barriers are written by :mod:`relbeh_dsl.export.promela_phases`.
"""

from __future__ import annotations

from relbeh_dsl import ir
from relbeh_dsl.export.promela_base import ASSERTED
from relbeh_dsl.export.promela_team import to_promela_team
from relbeh_dsl.verify.model import CheckOptions

__all__ = ["ASSERTED", "to_promela"]


def to_promela(
    commitment: ir.Commitment, options: CheckOptions | None = None, *, loss: int | None = None
) -> str:
    """The Promela text of ``commitment``'s joint model under ``options``
    (or ``CheckOptions(loss=loss)`` when only ``loss`` is given): the N-robot model of
    :mod:`relbeh_dsl.export.promela_team`, for any number of roles. Raises
    :class:`relbeh_dsl.verify.ModelError` for commitments the model does not cover, or
    too large for SPIN's integer types.
    """
    if options is None:
        options = CheckOptions(loss=loss if loss is not None else 0)
    return to_promela_team(commitment, options)
