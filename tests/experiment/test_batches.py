"""How trials are cut into batches: every trial once, in order, with a short tail."""

from __future__ import annotations

from itertools import pairwise

from hypothesis import given
from hypothesis import strategies as st

from runtime.sweep.runner import batches


@given(
    n=st.integers(0, 5000),
    workers=st.integers(1, 16),
    max_size=st.integers(1, 400),
    min_size=st.integers(1, 64),
)
def test_every_trial_once_in_order_and_sizes_shrink(
    n: int, workers: int, max_size: int, min_size: int
) -> None:
    items = [(0, r, r) for r in range(n)]
    chunks = batches(items, workers, max_size=max_size, min_size=min_size)
    assert [it for chunk in chunks for it in chunk] == items
    sizes = [len(c) for c in chunks]
    assert all(1 <= s <= max_size for s in sizes)
    # guided: sizes never grow, except that the very last batch is what is left
    assert all(a >= b for a, b in pairwise(sizes[:-1]))


def test_the_tail_is_small_so_no_worker_waits_long_for_the_last_batch() -> None:
    sizes = [len(c) for c in batches([(0, r, r) for r in range(2000)], 2)]
    assert sizes[0] == 250  # big batches first: little per-task overhead
    assert max(sizes[-4:]) <= 8  # at the end, a worker idles at most a few trials
    assert len(sizes) < 60


def test_a_short_sweep_still_spreads_over_every_worker() -> None:
    assert [len(c) for c in batches([(0, r, r) for r in range(5)], 8)] == [1] * 5
    assert len(batches([(0, r, r) for r in range(20)], 2)) >= 8
