"""Ablation over on/off factors on paired seeds: paired differences and Shapley values.

An experiment whose grid switches k factors (each between the value that keeps an
imperfection and the value that removes it) over all 2^k combinations, with paired
seeds (``paired = true``: replicate r has one seed at every point), lets each
replicate be compared with itself. For a metric m and a set S of removed factors,
``v_r(S)`` is m of replicate r at the point removing exactly S. Then, per replicate,

* the one-at-a-time effect of factor i: ``v_r({i}) - v_r({})``;
* its last-one effect: ``v_r(N) - v_r(N minus {i})`` (everything else already removed);
* its Shapley value: the mean over all orders of removal of what removing i adds,
  ``sum over S not containing i of |S|! (k-|S|-1)! / k! * (v_r(S + i) - v_r(S))``;

and each is reported as the mean over replicates with its Student t 95 % interval
(a paired-difference interval). The Shapley values add up to ``v(N) - v({})`` in
every replicate, so they split the whole gain between the factors.
"""

from __future__ import annotations

import itertools
import math
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from runtime.sweep.stats import Interval, mean_t, proportion

Subset = frozenset[str]


@dataclass(frozen=True)
class Ablation:
    """The paired values of one metric: ``values[S]`` per replicate, S = removed factors."""

    factors: tuple[str, ...]
    values: dict[Subset, np.ndarray]  # each of length n (the complete replicates)
    #: the raw per-cell values (all replicates, also incomplete ones) for the cell table
    cells: dict[Subset, list[Any]]

    @property
    def n(self) -> int:
        return len(next(iter(self.values.values()))) if self.values else 0

    def v(self, removed: Sequence[str]) -> np.ndarray:
        return self.values[frozenset(removed)]

    def shapley(self, factor: str) -> np.ndarray:
        """Per replicate, the Shapley value of ``factor``."""
        k = len(self.factors)
        others = [f for f in self.factors if f != factor]
        out = np.zeros(self.n)
        for size in range(k):
            weight = math.factorial(size) * math.factorial(k - size - 1) / math.factorial(k)
            for subset in itertools.combinations(others, size):
                out += weight * (self.v([*subset, factor]) - self.v(subset))
        return out

    def one_at_a_time(self, factor: str) -> np.ndarray:
        return self.v([factor]) - self.v([])

    def last_one(self, factor: str) -> np.ndarray:
        rest = [f for f in self.factors if f != factor]
        return self.v(self.factors) - self.v(rest)


def build(
    points: list[dict[str, Any]],
    cols: dict[str, list[Any]],
    metric: str,
    removed: dict[str, Any],
) -> Ablation:
    """The ablation of ``metric`` over the factors of ``removed`` (parameter -> the value
    that removes the imperfection). Every point must set every factor; replicates
    missing (or failed) at any point are left out of the paired figures."""
    factors = tuple(removed)
    subset_of: dict[int, Subset] = {}
    for i, pt in enumerate(points):
        missing = [f for f in factors if f not in pt]
        if missing:
            raise ValueError(f"point {i} does not set the ablation factor(s) {missing}")
        subset_of[i] = frozenset(f for f in factors if pt[f] == removed[f])
    wanted = {
        frozenset(c) for r in range(len(factors) + 1) for c in itertools.combinations(factors, r)
    }
    if set(subset_of.values()) != wanted or len(subset_of) != len(wanted):
        raise ValueError(
            f"an ablation needs each of the {len(wanted)} on/off combinations of "
            f"{len(factors)} factors exactly once"
        )
    by_cell: dict[Subset, dict[int, float]] = {s: {} for s in wanted}
    cells: dict[Subset, list[Any]] = {s: [] for s in wanted}
    for i in range(len(cols["point"])):
        if cols["status"][i] != "ok":
            continue
        value = cols[metric][i]
        s = subset_of[cols["point"][i]]
        cells[s].append(value)
        by_cell[s][cols["replicate"][i]] = float(value)
    complete = sorted(set.intersection(*(set(d) for d in by_cell.values())))
    values = {s: np.array([d[r] for r in complete], dtype=float) for s, d in by_cell.items()}
    return Ablation(factors, values, cells)


def _pct(iv: Interval) -> str:
    return f"{100 * iv.estimate:+.1f} [{100 * iv.low:+.1f}, {100 * iv.high:+.1f}]"


def tables(
    ab: Ablation, labels: dict[str, str], metric: str = "success", word: str = "removed"
) -> tuple[list[str], list[dict[str, Any]]]:
    """Markdown for the cells and the per-factor effects, and the figures as data.
    ``word`` says what a factor's second value does (``removed``, ``switched on``)."""
    name = {f: labels.get(f, f) for f in ab.factors}
    base = ab.v([])
    lines = [
        f"Paired on {ab.n} replicates complete at every point. Differences are in "
        "percentage points with Student t 95 % intervals over the replicates.",
        "",
        f"| {word} | {metric} | paired difference to nothing {word} |",
        "|---|---|---|",
    ]
    summary: list[dict[str, Any]] = []
    order = sorted(ab.values, key=lambda s: (len(s), sorted(ab.factors.index(f) for f in s)))
    for s in order:
        iv = proportion(ab.cells[s])
        diff = mean_t(ab.values[s] - base)
        label = ", ".join(name[f] for f in ab.factors if f in s) or "nothing"
        shown = f"{round(iv.estimate * iv.n)}/{iv.n} = {100 * iv.estimate:.1f} % "
        shown += f"[{100 * iv.low:.1f}, {100 * iv.high:.1f}]"
        lines.append(f"| {label} | {shown} | {_pct(diff) if s else '–'} |")
        summary.append({"removed": sorted(s), "value": iv.as_dict(), "difference": diff.as_dict()})
    lines += [
        "",
        f"| factor | alone (from nothing {word}) | last (with all others {word}) | Shapley value |",
        "|---|---|---|---|",
    ]
    total = mean_t(ab.v(ab.factors) - base)
    for f in ab.factors:
        alone, last, sh = (
            mean_t(ab.one_at_a_time(f)),
            mean_t(ab.last_one(f)),
            mean_t(ab.shapley(f)),
        )
        lines.append(f"| {name[f]} | {_pct(alone)} | {_pct(last)} | {_pct(sh)} |")
        summary.append(
            {
                "factor": f,
                "alone": alone.as_dict(),
                "last": last.as_dict(),
                "shapley": sh.as_dict(),
            }
        )
    lines += ["", f"Sum of the Shapley values = all {word} - nothing {word} = {_pct(total)}."]
    summary.append({"total": total.as_dict()})
    return lines, summary


def plot(ab: Ablation, labels: dict[str, str], title: str, fig: Any, word: str = "removed") -> None:
    """Grouped bars per factor: alone, Shapley, last; 95 % intervals as error bars."""
    ax = fig.add_subplot(1, 1, 1)
    xs = np.arange(len(ab.factors))
    width = 0.27
    for j, (what, fn) in enumerate(
        (("alone", ab.one_at_a_time), ("Shapley value", ab.shapley), ("last", ab.last_one))
    ):
        ivs = [mean_t(fn(f)) for f in ab.factors]
        est = [100 * iv.estimate for iv in ivs]
        err = [
            [100 * max(0.0, iv.estimate - iv.low) for iv in ivs],
            [100 * max(0.0, iv.high - iv.estimate) for iv in ivs],
        ]
        ax.bar(xs + (j - 1) * width, est, width, yerr=err, capsize=3, label=what)
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.set_xticks(xs, [textwrap.fill(labels.get(f, f), 14) for f in ab.factors], fontsize=7)
    ax.set_ylabel(f"effect, {word} (percentage points)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, axis="y")
