"""Monte Carlo experiments over the simulator: specs, seeding, executors, results, reports.

Public API (what the CLI and other engineers call)::

    from runtime.sweep import load_spec, run_experiment, build_report
    spec = load_spec("experiments/aimandpass.toml")          # SpecError names bad keys
    outcome = run_experiment(spec, "out/aimandpass", executor="pool", workers=None,
                             dask=None, resume=False,         # dask: "local" | "tcp://..."
                             modules=None)                    # alias -> ir.Module, if needed
    report = build_report("out/aimandpass")                   # Markdown + PNGs, no rerun
    manifest, table = load_results("out/aimandpass")          # dict, pyarrow.Table

Trial kinds (``trial(params: dict, seed: int, context) -> dict[str, scalar]``) live in a
:class:`runtime.sweep.kinds.KindRegistry` passed to ``run_experiment(kinds=...)``
(default: :func:`runtime.sweep.kinds.default_kinds`); kinds that run ``.rb`` behaviours get the compiled modules
(compiled by the CLI: ``relbeh_cli.cmd_experiment.compile_behaviours``) as
``params["_modules"]``. Seeds: :func:`runtime.sweep.seeding.trial_seed`. Intervals:
:mod:`runtime.sweep.stats`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from runtime.sweep.context import TrialContext
from runtime.sweep.kinds import KindRegistry, TrialKind, default_kinds, get_kind
from runtime.sweep.runner import RunOutcome, run_experiment
from runtime.sweep.spec import ExperimentSpec, SpecError, load_spec, parse_spec
from runtime.sweep.store import StoreError, load_results

if TYPE_CHECKING:
    from runtime.sweep.report import Report

__all__ = [
    "ExperimentSpec",
    "KindRegistry",
    "RunOutcome",
    "SpecError",
    "StoreError",
    "TrialContext",
    "TrialKind",
    "build_report",
    "default_kinds",
    "get_kind",
    "load_results",
    "load_spec",
    "parse_spec",
    "run_experiment",
]


def build_report(
    out: str | Path, dest: str | Path | None = None, experiment: ExperimentSpec | None = None
) -> Report:
    """Regenerate the Markdown report and PNG plots of a results directory."""
    from runtime.sweep.report import build_report as _build

    return _build(out, dest, experiment)
