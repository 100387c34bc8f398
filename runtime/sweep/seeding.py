"""Trial seeds: one root seed, ``SeedSequence.spawn`` per point and per trial.

Trial ``(point p, replicate r)`` gets the child ``SeedSequence(root).spawn(P)[p]
.spawn(R)[r]``, whose ``spawn_key`` is ``(p, r)``; we build that child directly, so the
seed of a trial never depends on how many trials or points an experiment has (raising
``--trials`` keeps every earlier trial's seed, and ``--resume`` needs no bookkeeping
beyond the trial's coordinates). A *paired* experiment (:func:`seed_for` with
``(root, True)``) gives every point replicate r's seed of point 0. The trial receives a 63-bit integer drawn from the
child (it fits an int64 column and is what the results record); it seeds its own
``numpy.random.default_rng`` / ``SeedSequence`` from it.
"""

from __future__ import annotations

import numpy as np

#: what a task carries as its seed: the root seed, or ``(root, paired)``; a paired
#: experiment gives replicate r the same seed at every point (that of point 0)
Root = int | tuple[int, bool]


def trial_sequence(root: int, point: int, replicate: int) -> np.random.SeedSequence:
    """The SeedSequence of one trial: the (point, replicate) grandchild of ``root``."""
    return np.random.SeedSequence(root, spawn_key=(point, replicate))


def trial_seed(root: int, point: int, replicate: int) -> int:
    """The integer seed handed to trial ``(point, replicate)`` (recorded in the results)."""
    state = trial_sequence(root, point, replicate).generate_state(1, np.uint64)
    return int(state[0] >> np.uint64(1))


def seed_for(root: Root, point: int, replicate: int) -> int:
    """The seed of trial ``(point, replicate)`` of a task's ``root`` (paired or not)."""
    if isinstance(root, tuple):
        base, paired = root
        return trial_seed(base, 0 if paired else point, replicate)
    return trial_seed(root, point, replicate)
