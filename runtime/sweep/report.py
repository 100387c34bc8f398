"""Reports: the thesis' figure and ours side by side, with 95 % intervals, and PNG plots.

:func:`build_report` reads a results directory (manifest + table; nothing reruns) and
writes ``report.md`` and one PNG per plot of the experiment's ``[report]`` section.
Proportions carry Wilson intervals, means Student t intervals (:mod:`runtime.sweep.stats`).
Plots are drawn on ``matplotlib.figure.Figure`` with the Agg canvas: no pyplot, no
global state, no display needed.
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from runtime.sweep import ablation
from runtime.sweep.spec import ExperimentSpec, Plot, Row
from runtime.sweep.stats import Interval, mean_t, proportion, wilson
from runtime.sweep.store import MANIFEST, StoreError, _atomic_bytes, load_results

#: Points shown as columns of the comparison table; beyond this, points become rows.
WIDE_LIMIT = 4


@dataclass
class Report:
    """A built report: its Markdown, the files written, and the figures as data."""

    markdown: str
    files: list[Path] = field(default_factory=list)
    summary: list[dict[str, Any]] = field(default_factory=list)


class _Data:
    """Column access over the result table, split by point."""

    def __init__(self, table: Any, points: list[dict[str, Any]]) -> None:
        self.cols = {name: table.column(name).to_pylist() for name in table.column_names}
        self.points = points
        self.ok = [s == "ok" for s in self.cols["status"]]
        self.point = self.cols["point"]

    def values(self, metric: str, points: Sequence[int], where: str | None) -> list[Any]:
        pts = set(points)
        col = self.cols[metric]
        cond = self.cols[where] if where else None
        return [
            col[i]
            for i in range(len(col))
            if self.ok[i] and self.point[i] in pts and (cond is None or cond[i] is True)
        ]

    def counts(self, points: Sequence[int]) -> tuple[int, int]:
        pts = set(points)
        total = sum(1 for p in self.point if p in pts)
        ok = sum(1 for i, p in enumerate(self.point) if p in pts and self.ok[i])
        return total, ok


def _stat(values: list[Any], stat: str) -> Interval:
    if stat == "proportion":
        return proportion(values)
    return mean_t([math.nan if v is None else float(v) for v in values])


def _fmt_num(x: float) -> str:
    if not math.isfinite(x):
        return "–"
    a = abs(x)
    if a >= 100:
        return f"{x:.0f}"
    if a >= 10:
        return f"{x:.1f}"
    if a >= 1:
        return f"{x:.2f}"
    return f"{x:.3f}"


def _fmt(iv: Interval, stat: str, scale: float, unit: str) -> str:
    if iv.n == 0:
        return "no data"
    if stat == "proportion":
        k = round(iv.estimate * iv.n)
        return f"{k}/{iv.n} = {100 * iv.estimate:.1f} % [{100 * iv.low:.1f}, {100 * iv.high:.1f}]"
    u = f" {unit}" if unit else ""
    if iv.method == "none":
        return f"{_fmt_num(iv.estimate * scale)}{u} (n={iv.n})"
    return (
        f"{_fmt_num(iv.estimate * scale)}{u} [{_fmt_num(iv.low * scale)}, "
        f"{_fmt_num(iv.high * scale)}] (n={iv.n})"
    )


def _label(point: dict[str, Any], varied: Sequence[str]) -> str:
    if not varied:
        return "all trials"
    parts = []
    for name in varied:
        v = point.get(name)
        parts.append(f"{name}={_fmt_num(v) if isinstance(v, float) else v}")
    return ", ".join(parts)


def thesis_interval(row: Row, point: dict[str, Any] | None = None) -> Interval | None:
    """The thesis' own 95 % interval for a row (at a point): Wilson on k/n, or t on its
    samples."""
    if row.thesis_by and point is not None:
        for value in point.values():
            hit = row.thesis_by.get(str(value))
            if hit is not None:
                return wilson(*hit)
        return None
    if row.thesis_k is not None and row.thesis_n is not None:
        return wilson(row.thesis_k, row.thesis_n)
    if len(row.thesis_samples) >= 2:
        return mean_t(list(row.thesis_samples))
    return None


def _inside(ours: Interval, theirs: Interval | None) -> bool | None:
    if theirs is None or ours.n == 0 or not math.isfinite(ours.estimate):
        return None
    return theirs.low - 1e-12 <= ours.estimate <= theirs.high + 1e-12


def _thesis_cell(row: Row) -> str:
    iv = thesis_interval(row)
    text = row.thesis or "–"
    if iv is None:
        return text
    if row.stat == "proportion":
        return f"{text} [{100 * iv.low:.1f}, {100 * iv.high:.1f}]"
    return f"{text} [{_fmt_num(iv.low * row.scale)}, {_fmt_num(iv.high * row.scale)}]"


def _table(spec: ExperimentSpec, data: _Data, varied: list[str]) -> tuple[list[str], list[dict]]:
    rows: Sequence[Row] = spec.report.rows
    n_points = len(data.points)
    summary: list[dict[str, Any]] = []
    lines: list[str] = []
    if not rows:
        return lines, summary
    results = {
        (r_i, p): _stat(data.values(row.metric, [p], row.where), row.stat)
        for r_i, row in enumerate(rows)
        for p in range(n_points)
    }
    for (r_i, p), iv in results.items():
        row = rows[r_i]
        summary.append(
            {
                "label": row.label,
                "metric": row.metric,
                "stat": row.stat,
                "where": row.where,
                "point": p,
                "params": {k: data.points[p].get(k) for k in varied},
                "thesis": row.thesis,
                "thesis_value": row.thesis_value,
                "thesis_interval": (
                    ti.as_dict() if (ti := thesis_interval(row, data.points[p])) else None
                ),
                "inside_thesis_interval": _inside(iv, ti),
                **iv.as_dict(),
            }
        )
    if n_points <= WIDE_LIMIT:
        heads = ["Measure", "Thesis"] + [_label(data.points[p], varied) for p in range(n_points)]
        lines.append("| " + " | ".join(heads) + " |")
        lines.append("|" + "---|" * len(heads))
        for r_i, row in enumerate(rows):
            label = row.label + (f" (of trials with {row.where})" if row.where else "")
            cells = [label, _thesis_cell(row)]
            for p in range(n_points):
                iv = results[(r_i, p)]
                ti = thesis_interval(row, data.points[p])
                mark = {True: " ✓", False: " ✗", None: ""}[_inside(iv, ti)]
                cells.append(_fmt(iv, row.stat, row.scale, row.unit) + mark)
            lines.append("| " + " | ".join(cells) + " |")
    else:
        heads = [*varied] + [r.label + (f" (thesis {r.thesis})" if r.thesis else "") for r in rows]
        lines.append("| " + " | ".join(heads) + " |")
        lines.append("|" + "---|" * len(heads))
        for p in range(n_points):
            cells = [
                _fmt_num(v) if isinstance(v, float) else str(v)
                for v in (data.points[p].get(k) for k in varied)
            ]
            cells += [
                _fmt(results[(r_i, p)], row.stat, row.scale, row.unit)
                for r_i, row in enumerate(rows)
            ]
            lines.append("| " + " | ".join(cells) + " |")
    return lines, summary


# --------------------------------------------------------------------------- plots


def _figure(width: float = 6.4, height: float = 4.0):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None}, bbox_inches="tight")
    return buf.getvalue()


def _sorted_unique(values: list[Any]) -> list[Any]:
    try:
        return sorted(set(values))
    except TypeError:
        return list(dict.fromkeys(values))


def _series(
    plot: Plot, data: _Data, sel: list[int], xname: str | None
) -> list[tuple[Any, list[tuple[Any, list[int]]]]]:
    """Group the selected points by ``plot.group``, then by the x parameter value."""
    groups = _sorted_unique([data.points[i].get(plot.group) for i in sel]) if plot.group else [None]
    out = []
    for g in groups:
        members = [i for i in sel if plot.group is None or data.points[i].get(plot.group) == g]
        if xname is None:
            out.append((g, [(i, [i]) for i in members]))
            continue
        xs = _sorted_unique([data.points[i].get(xname) for i in members])
        out.append(
            (g, [(xv, [i for i in members if data.points[i].get(xname) == xv]) for xv in xs])
        )
    return out


def _plot(spec: ExperimentSpec, plot: Plot, data: _Data, varied: list[str]) -> tuple[bytes, str]:
    fig = _figure()
    ax = fig.add_subplot(1, 1, 1)
    scale = 100.0 if plot.stat == "proportion" else plot.scale
    ylabel = plot.ylabel or (f"{plot.metric} (%)" if plot.stat == "proportion" else plot.metric)
    sel = [
        i for i, pt in enumerate(data.points) if all(pt.get(k) == v for k, v in plot.fixed.items())
    ]
    notes = [f"{k}={v}" for k, v in plot.fixed.items()]
    if plot.kind == "line":
        pooled = [v for v in varied if v not in (plot.x, plot.group, *plot.fixed)]
        if pooled:
            notes.append("pooled over " + ", ".join(pooled))
    if plot.kind == "bar":
        labels, est, lo, hi = [], [], [], []
        for p in sel:
            iv = _stat(data.values(plot.metric, [p], plot.where), plot.stat)
            labels.append(_label(data.points[p], varied).replace(", ", "\n"))
            est.append(iv.estimate * scale)
            lo.append((iv.estimate - iv.low) * scale if math.isfinite(iv.low) else 0.0)
            hi.append((iv.high - iv.estimate) * scale if math.isfinite(iv.high) else 0.0)
        bars = np.arange(len(labels))
        ax.bar(bars, est, yerr=[lo, hi], capsize=4, color="#4C72B0", label="simulation (95 % CI)")
        ax.set_xticks(bars, labels, fontsize=7)
    elif plot.kind == "line":
        for g, by_x in _series(plot, data, sel, plot.x):
            xs: list[float] = []
            est, lo, hi = [], [], []
            for xv, pts in by_x:
                iv = _stat(data.values(plot.metric, pts, plot.where), plot.stat)
                xs.append(float(xv))
                est.append(iv.estimate * scale)
                lo.append(iv.low * scale)
                hi.append(iv.high * scale)
            label = f"{plot.group}={g}" if plot.group else "simulation"
            line = ax.plot(xs, est, marker="o", label=label)[0]
            ax.fill_between(xs, lo, hi, alpha=0.2, color=line.get_color())
        ax.set_xlabel(plot.x or "")
    elif plot.kind == "tradeoff":
        assert plot.x_metric is not None
        for g, by_point in _series(plot, data, sel, None):
            xs = []
            ys, yerr_lo, yerr_hi = [], [], []
            for _, pts in by_point:
                xi = mean_t(data.values(plot.x_metric, pts, plot.where))
                yi = _stat(data.values(plot.metric, pts, plot.where), plot.stat)
                xs.append(xi.estimate)
                ys.append(yi.estimate * scale)
                yerr_lo.append(max(0.0, (yi.estimate - yi.low) * scale) if yi.n > 1 else 0.0)
                yerr_hi.append(max(0.0, (yi.high - yi.estimate) * scale) if yi.n > 1 else 0.0)
            label = f"{plot.group}={g}" if plot.group else "simulation"
            ax.errorbar(xs, ys, yerr=[yerr_lo, yerr_hi], fmt="o", capsize=3, label=label)
        ax.set_xlabel(plot.x_metric)
    else:  # hist: shared bins, so the points compare; constant data gets one bin
        series = []
        for p in sel:
            vals = [v for v in data.values(plot.metric, [p], plot.where) if v is not None]
            vals = [float(v) * plot.scale for v in vals if math.isfinite(float(v))]
            if vals:
                series.append((p, vals))
        if series:
            lo_v = min(min(v) for _, v in series)
            hi_v = max(max(v) for _, v in series)
            span = hi_v - lo_v
            edges = (
                np.linspace(lo_v, hi_v, 31)
                if span > 1e-12 * max(1.0, abs(hi_v))
                else np.array(
                    [lo_v - 0.5 * (abs(lo_v) or 1.0) * 0.01, lo_v + 0.5 * (abs(lo_v) or 1.0) * 0.01]
                )
            )
            for p, vals in series:
                ax.hist(vals, bins=edges, alpha=0.5, label=_label(data.points[p], varied))
        ylabel = plot.ylabel or "trials"
        ax.set_xlabel(plot.metric)
    if plot.thesis_value is not None:
        if plot.kind == "hist":
            ax.axvline(
                plot.thesis_value * plot.scale, color="#C44E52", linestyle="--", label="thesis"
            )
        else:
            ax.axhline(plot.thesis_value * scale, color="#C44E52", linestyle="--", label="thesis")
    ax.set_ylabel(ylabel)
    caption = "; ".join(notes)
    title = plot.title or f"{spec.title}: {plot.metric}"
    ax.set_title(title + (f"\n({caption})" if caption else ""), fontsize=9)
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _png(fig), caption


# --------------------------------------------------------------------------- report


def _ablation(
    spec: ExperimentSpec, data: _Data, files: list[tuple[str, bytes]], summary: list[dict]
) -> list[str]:
    """The ablation section: cells, per-factor effects with paired intervals, a plot."""
    ab_spec = spec.report.ablation
    assert ab_spec is not None
    md = ["## Ablation: paired differences and Shapley values", ""]
    if not spec.paired:
        md += ["*The experiment is not paired: the differences below are not paired.*", ""]
    try:
        ab = ablation.build(data.points, data.cols, ab_spec.metric, dict(ab_spec.removed))
    except (ValueError, KeyError) as exc:
        return [*md, f"*The ablation could not be computed: {exc}*", ""]
    lines, figures = ablation.tables(ab, ab_spec.labels, ab_spec.metric, ab_spec.word)
    summary.extend({"ablation": ab_spec.metric, **f} for f in figures)
    md += [*lines, ""]
    fig = _figure()
    title = ab_spec.title or f"{spec.title}: {ab_spec.metric}"
    ablation.plot(ab, ab_spec.labels, title, fig, ab_spec.word)
    name = f"{spec.name}-ablation-{ab_spec.metric}.png"
    files.append((name, _png(fig)))
    return [*md, f"![ablation of {ab_spec.metric}]({name})", ""]


def render(manifest: dict[str, Any], table: Any) -> tuple[str, list[tuple[str, bytes]], list[dict]]:
    """Markdown text, PNG files (name, bytes) and the table's figures as data."""
    spec = ExperimentSpec.model_validate(manifest["spec"])
    points: list[dict[str, Any]] = manifest["points"]
    varied = list(spec.vary.params)
    data = _Data(table, points)
    total, ok = data.counts(range(len(points)))
    md = [f"# {spec.title}", ""]
    if spec.description:
        md += [spec.description.strip(), ""]
    expected = len(points) * spec.trials
    md += [
        f"- Thesis reference: {spec.thesis or '–'}",
        f"- Trial kind: `{spec.kind}`; {spec.trials} trials per point x {len(points)} point(s)"
        f" = {expected} planned, {total} recorded ({total - ok} error rows)",
        f"- Root seed: {spec.seed}; status: {manifest.get('status', '?')}",
    ]
    last = manifest.get("last_run") or {}
    if last:
        md.append(
            f"- Last run: executor {last.get('executor')}, {last.get('workers')} worker(s), "
            f"{last.get('ran')} trials in {float(last.get('elapsed_s', 0)):.1f} s"
        )
    vers = manifest.get("versions", {})
    if vers:
        md.append("- Versions: " + ", ".join(f"{k} {v}" for k, v in vers.items()))
    if spec.params:
        fixed = ", ".join(f"`{k}` = {v}" for k, v in spec.params.items())
        md.append(f"- Fixed parameters: {fixed}")
    md.append("")
    lines, summary = _table(spec, data, varied)
    if lines:
        md += ["## Thesis and simulation side by side", ""]
        md.append(
            "Intervals are 95 %: Wilson for proportions, Student t for means. Where the thesis"
            " gives its counts or values, its own interval follows its figure, and ✓ / ✗ marks"
            " whether our estimate lies inside it."
        )
        md += ["", *lines, ""]
    files: list[tuple[str, bytes]] = []
    if spec.report.ablation is not None:
        md += _ablation(spec, data, files, summary)
    if spec.report.notes:
        md += ["## Notes", "", spec.report.notes.strip(), ""]
    if spec.report.plots:
        md += ["## Plots", ""]
        for i, plot in enumerate(spec.report.plots, 1):
            try:
                png, caption = _plot(spec, plot, data, varied)
            except (ValueError, TypeError) as exc:  # a plot must not cost the report
                md += [f"*Plot {i} ({plot.kind} of {plot.metric}) could not be drawn: {exc}*", ""]
                continue
            name = f"{spec.name}-{i}-{plot.metric}.png"
            files.append((name, png))
            title = plot.title or plot.metric
            md += [f"![{title}]({name})", ""]
            if caption:
                md += [f"*{caption}*", ""]
    errors = [
        (data.cols["error"][i], data.point[i], data.cols["replicate"][i], data.cols["seed"][i])
        for i in range(len(data.point))
        if not data.ok[i]
    ]
    if errors:
        md += [
            "## Errors",
            "",
            "| count | error | first (point, replicate, seed) |",
            "|---|---|---|",
        ]
        seen: dict[str, list[Any]] = {}
        for err, p, r, s in errors:
            seen.setdefault(err, [0, (p, r, s)])[0] += 1
        for err, (count, first) in sorted(seen.items(), key=lambda kv: -kv[1][0])[:10]:
            md.append(f"| {count} | {err.replace('|', '/')} | {first} |")
        md.append("")
    md += [
        "## Reproduce",
        "",
        "```",
        f"relbeh experiment experiments/{spec.name}.toml --trials {spec.trials} --out DIR",
        "relbeh report DIR",
        "```",
        "",
    ]
    return "\n".join(md), files, summary


def build_report(
    out: str | Path, dest: str | Path | None = None, experiment: ExperimentSpec | None = None
) -> Report:
    """Write ``report.md`` and the PNGs for results in ``out`` into ``dest`` (default ``out``).

    ``experiment`` (the experiment file, possibly edited since the run) replaces the
    stored presentation (title, description, thesis figures, report rows and plots); it
    must describe the same trials, else :class:`StoreError`. The manifest then records
    the new presentation. Raises :class:`runtime.sweep.store.StoreError` when ``out``
    holds no results.
    """
    manifest, table = load_results(Path(out))
    if experiment is not None:
        stored = ExperimentSpec.model_validate(manifest["spec"])
        if stored.digest() != experiment.digest():
            raise StoreError(
                f"{out}: the experiment file describes other trials than these results "
                "(kind, seed, trials, params, behaviours or vary differ)"
            )
        manifest["spec"] = stored.with_presentation(experiment).canonical()
        manifest["spec_sha256"] = experiment.digest()
        _atomic_bytes(Path(out) / MANIFEST, (json.dumps(manifest, indent=1) + "\n").encode())
    text, files, summary = render(manifest, table)
    target = Path(dest) if dest is not None else Path(out)
    written = []
    for name, png in files:
        _atomic_bytes(target / name, png)
        written.append(target / name)
    _atomic_bytes(target / "report.md", text.encode())
    written.append(target / "report.md")
    return Report(markdown=text, files=written, summary=summary)
