"""Which radio a proof of ``relbeh check`` covers, and where a run's radio leaves it.

The joint model delivers a message at the decision tick after it was sent, or loses it
(at most ``loss`` in a row per channel); with ``--dup`` / ``--reorder`` it may also
arrive one tick later, overtaken by its successor. A message sent at a decision tick
is read at the first decision tick at or after its arrival, so a radio whose latency
(plus any hold-back) stays within one decision period is covered by the plain model,
within two periods by ``--dup`` / ``--reorder``, and a longer one by no proof. Loss
bursts, partitions and crashes beyond the loss budget and ``--crash`` are outside too.
The runtime's default radio (latency 0.1-0.2 s at 10 Hz) needs ``--dup`` or
``--reorder``; its reordering (a further 0.2-0.6 s) is outside every proof.
"""

from __future__ import annotations

TYPE_CHECKING = False  # outside the verifier package: `relbeh run` asks this without loading it
if TYPE_CHECKING:
    from relbeh_dsl.verify.model import CheckOptions

_EPS = 1e-9


def covered(options: CheckOptions) -> str:
    """One line: the radio a proof under ``options`` covers."""
    period = options.tick
    ticks = 2 if options.delay else 1
    loss = "any number" if options.loss is None else f"at most {options.loss}"
    crash = "; one robot may crash for good" if options.crash else ""
    return (
        f"radio covered: each message is read {ticks} decision tick"
        f"{'s' if ticks > 1 else ''} after sending at the latest (latency + hold-back "
        f"<= {ticks * period:g}s), {loss} lost in a row per channel"
        f"{', duplicates and overtaking' if options.delay else ''}{crash}"
    )


def outside(latency_max: float, reorder: float, reorder_delay_max: float, period: float) -> str:
    """Why a run's radio is outside every proof ``relbeh check`` can give (with
    ``--dup --reorder``, the widest radio it models: a message read at most two decision
    ticks after sending), or "" when some proof covers it. Loss bursts and partitions
    are covered when a proof's loss budget (or ``--crash``) spans them: the caller
    knows its proofs, this function does not."""
    worst = latency_max + (reorder_delay_max if reorder > 0 else 0.0)
    if worst <= 2 * period + _EPS:
        return ""
    what = "latency" if reorder <= 0 else "latency plus reorder delay"
    return (
        f"{what} up to {worst:g}s, but `relbeh check` models a message read at most two "
        f"decision ticks ({2 * period:g}s) after sending"
    )
