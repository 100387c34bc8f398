"""``relbeh check FILE... [--loss L] [--dup] [--reorder] [--crash] [--max-states N]
[--tick S] [--no-symmetry] [--tolerance] [--save-trace PATH] [--output-format text|json]``.

Exhaustive verification of every commitment of every file under message loss
(:mod:`relbeh_dsl.verify`). Exit 0 when every property is proved, 1 when one is
violated (or a file does not compile), 2 on a usage or I/O error, when the state budget
is exceeded (never a silent partial proof) or when a commitment cannot be modelled.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import typer

from relbeh_cli.common import (
    EXIT_OK,
    EXIT_PROBLEMS,
    EXIT_USAGE,
    OutputFormat,
    dumps,
    emit_json,
    output_problem,
    usage_error,
    write_atomic,
)
from relbeh_cli.files import IMPORTS_ANYWHERE_HELP


def register(app: typer.Typer) -> None:
    @app.command()
    def check(
        files: list[str] = typer.Argument(..., help=".rb files to verify"),
        loss: int = typer.Option(
            1, "--loss", "-L", help="at most L consecutive losses per direction"
        ),
        dup: bool = typer.Option(False, "--dup", help="messages may be duplicated"),
        reorder: bool = typer.Option(
            False, "--reorder", help="messages may arrive late / out of order"
        ),
        crash: bool = typer.Option(
            False, "--crash", help="one robot may crash (go silent for good)"
        ),
        max_states: int = typer.Option(
            2_000_000, "--max-states", help="state budget per commitment"
        ),
        tick: float = typer.Option(0.1, "--tick", help="decision period in seconds"),
        tolerance: bool = typer.Option(
            False,
            "--tolerance",
            help="print the largest L each property survives and the timer minima",
        ),
        commitment: str | None = typer.Option(
            None, "--commitment", "-c", help="only this commitment"
        ),
        save_trace: str | None = typer.Option(
            None,
            "--save-trace",
            help="write the first counterexample (JSON) here, for `relbeh run --from-trace`",
        ),
        output_format: OutputFormat = typer.Option(
            OutputFormat.text, "--output-format", help="text or json"
        ),
        imports_anywhere: bool = typer.Option(
            False, "--imports-anywhere", help=IMPORTS_ANYWHERE_HELP
        ),
        no_symmetry: bool = typer.Option(
            False,
            "--no-symmetry",
            help="explore every renaming of interchangeable robots (the full graph, as "
            "SPIN counts it); the verdicts are the same",
        ),
    ) -> None:
        """Prove every commitment sound under loss, or print the shortest run where it breaks."""
        if loss < 0:
            raise typer.Exit(usage_error("--loss must be >= 0", output_format))
        if not tick > 0:
            raise typer.Exit(usage_error("--tick must be > 0", output_format))
        if max_states < 1:
            raise typer.Exit(usage_error("--max-states must be >= 1", output_format))
        from relbeh_dsl.verify import CheckOptions

        opts = CheckOptions(
            loss=loss,
            dup=dup,
            reorder=reorder,
            crash=crash,
            max_states=max_states,
            tick=tick,
            symmetry=not no_symmetry,
        )
        raise typer.Exit(
            _run(files, opts, tolerance, commitment, save_trace, output_format, imports_anywhere)
        )


class _Status:
    """The live line of one search: ``status(expanded, found)`` during the search,
    ``status.stage(what)`` for what comes after it."""

    def __init__(self, name: str, line: Any) -> None:
        self.name, self.line = name, line

    def __call__(self, expanded: int, found: int) -> None:
        self.line.update(f"checking {self.name}: {found:,} states found, {expanded:,} expanded")

    def stage(self, what: str) -> None:
        self.line.update(f"checking {self.name}: {what}")


@contextmanager
def _search_status(name: str, fmt: OutputFormat) -> Iterator[_Status | None]:
    """A live line on a terminal's stderr while a search runs (proofs of three-role
    commitments take tens of seconds), then while the trap analysis and the traces are
    built; nothing when stderr is not a terminal or the output is JSON, so pipes, CI
    logs and JSON documents stay clean."""
    if fmt is not OutputFormat.text or not sys.stderr.isatty():
        yield None
        return
    from rich.console import Console

    with Console(stderr=True).status(f"checking {name}") as line:
        yield _Status(name, line)


def _run(
    files,
    opts,
    tolerance: bool,
    only: str | None,
    save_trace: str | None,
    fmt: OutputFormat,
    imports_anywhere: bool = False,
) -> int:
    from relbeh_cli.files import all_diagnostics, compile_paths, report
    from relbeh_dsl.diagnostics import Severity, render_text
    from relbeh_dsl.verify import check_commitment
    from relbeh_dsl.verify import tolerance as tolerance_search
    from relbeh_dsl.verify.compose import bound_variants, check_nested
    from relbeh_dsl.verify.rolesets import fixed_sizes
    from relbeh_dsl.verify.tolerance import nested_tolerance

    outcomes = compile_paths(files, imports_anywhere)
    if any(o.result is None or not o.result.ok for o in outcomes):
        return report(outcomes, fmt, strict=False)
    compiled = [(o.path, o.result) for o in outcomes if o.result is not None]
    sources: dict[str, str] = {}
    for _, result in compiled:
        sources.update(result.sources)
    if save_trace:
        problem = output_problem(save_trace, sources)
        if problem is not None:
            return usage_error(problem, fmt)
    diags = list(all_diagnostics(outcomes))
    results: list[tuple[str, Any]] = []
    nested: dict[str, Any] = {}  # bound inner commitment -> its Outcomes
    composed: dict[str, list[Any]] = {}  # --tolerance: outer -> its levels' Tolerances
    found = False
    for path, result in compiled:
        module = result.module
        assert module is not None  # every outcome compiled without errors
        for c in module.commitments:
            if only is not None and c.name != only:
                continue
            found = True
            for sized in fixed_sizes(c):  # a role set S[a..b]: each size it may form at
                if tolerance:  # a nested commitment: the outer and each bound inner
                    tols = [tolerance_search(sized, opts, module.vocabulary)]
                    for bound in bound_variants(sized):
                        tols.append(tolerance_search(bound, opts, module.vocabulary))
                    results += [(path, t) for t in tols]
                    if len(tols) > 1:
                        composed[sized.name] = tols
                    continue
                with _search_status(sized.name, fmt) as progress:
                    res = check_commitment(
                        sized,
                        opts,
                        path,
                        progress,
                        module.vocabulary,
                        stage=progress.stage if progress is not None else None,
                    )
                diags.extend(res.diagnostics)
                results.append((path, res))
                # nested cells (IR 1.3): every inner commitment on its own, bound
                for inner_res, summary in check_nested(sized, opts, path, module.vocabulary):
                    diags.extend(inner_res.diagnostics)
                    results.append((path, inner_res))
                    nested[inner_res.commitment] = summary
    if only is not None and not found:
        return usage_error(f"no commitment '{only}' in the given files", fmt)
    if tolerance:
        code = EXIT_OK if all(t.complete for _, t in results) else EXIT_USAGE
        if fmt is OutputFormat.json:
            tdoc: dict[str, Any] = {
                "ok": code == EXIT_OK,
                "tolerance": [dict(file=f, **t.to_json()) for f, t in results],
            }
            if composed:
                tdoc["nested"] = [
                    {
                        "commitment": name,
                        "levels": [t.commitment for t in tols],
                        "largest_loss": nested_tolerance(tols),
                    }
                    for name, tols in composed.items()
                ]
            emit_json(tdoc)
        else:
            for f, t in results:
                sys.stdout.write(_tolerance_text(f, t))
            for name, tols in composed.items():
                sys.stdout.write(_nested_tolerance_text(name, tols))
            if code != EXIT_OK:
                sys.stderr.write(
                    "relbeh: error: state budget exceeded during the tolerance search\n"
                )
        return code
    unmodelled = any(p.status == "not applicable" for _, r in results for p in r.properties)
    budget = any(not r.complete for _, r in results)
    violated = any(r.violated for _, r in results)
    # a violation is a finding even when the budget ran out later: exit 1, not 2
    code = EXIT_PROBLEMS if violated else EXIT_USAGE if (budget or unmodelled) else EXIT_OK
    if save_trace:
        doc = _first_trace(results)
        if doc is not None:
            try:
                write_atomic(Path(save_trace), dumps(doc, indent=1) + "\n")
            except OSError as exc:
                return usage_error(f"cannot write {save_trace}: {exc.strerror or exc}", fmt)
    if fmt is OutputFormat.json:
        doc = {
            "ok": code == EXIT_OK,
            "results": [dict(file=f, **r.to_json()) for f, r in results],
            "diagnostics": [d.to_json() for d in diags],
        }
        if nested:
            doc["nested"] = [o.to_json() for o in nested.values()]
        emit_json(doc)
        return code
    for f, r in results:
        sys.stdout.write(_result_text(f, r))
        if r.commitment in nested:
            sys.stdout.write(f"  as its outer's cell: {nested[r.commitment].text(opts.tick)}\n")
    for d in diags:
        if d.severity in (Severity.ERROR, Severity.WARNING):
            sys.stderr.write(render_text(d, sources.get(d.file)) + "\n")
    if not results:
        sys.stdout.write("no commitment to check\n")
    return code


def _opts_text(o) -> str:
    bits = [f"loss <= {o.loss if o.loss is not None else 'any'}"]
    bits += [
        name for name, on in (("dup", o.dup), ("reorder", o.reorder), ("crash", o.crash)) if on
    ]
    return ", ".join(bits) + f", tick {o.tick:g}s"


def _result_text(file: str, r) -> str:
    from relbeh_dsl.proof_radio import covered
    from relbeh_dsl.verify.properties import TITLES
    from relbeh_dsl.verify.trace import render_text as trace_text

    out = [
        f"{r.commitment} ({file}; {_opts_text(r.options)}): {r.states} states"
        + (" (one per renaming of the acceptors)" if r.reduced else "")
        + ", "
        f"{r.transitions} transitions, depth {r.depth}, {r.seconds:.2f}s"
        + ("" if r.complete else " -- STATE BUDGET EXCEEDED, not a proof"),
        f"  {covered(r.options)}",
    ]
    for p in r.properties:
        length = f" ({p.length} ticks)" if p.length is not None else ""
        out.append(f"  {p.status:<14} {p.name:<13} {TITLES.get(p.name, '')}: {p.message}{length}")
    for p in r.violated:
        if p.trace:
            out.append(f"  counterexample for {p.name} ({p.length} ticks):")
            out.append(trace_text(p.trace))
    if any(p.status == "not applicable" for p in r.properties):
        verdict = "NOT VERIFIED (outside the model)"
    elif not r.complete:
        verdict = "NOT PROVED"
    else:
        verdict = "all proved" if r.ok else f"{len(r.violated)} violated"
    out.append(f"  => {verdict}")
    return "\n".join(out) + "\n"


def _nested_tolerance_text(name: str, tols: list) -> str:
    """What the nested commitment as a whole survives: each property holds where it
    holds at every level (the compositional proof needs both; docs/verification.md)."""
    from relbeh_dsl.verify.tolerance import nested_tolerance

    levels = ", ".join(t.commitment for t in tols)
    out = [f"{name} with its inner commitments ({levels}): the smallest of the levels"]
    for prop, val in nested_tolerance(tols).items():
        v = (
            "fails even without loss"
            if val == -1
            else ("any loss" if val == "any" else f"L <= {val}")
        )
        out.append(f"  {prop:<13} largest loss: {v}")
    return "\n".join(out) + "\n"


def _tolerance_text(file: str, t) -> str:
    out = [f"{t.commitment} ({file}): tolerance ({t.checks} checks, {t.seconds:.1f}s)"]
    for name, val in t.largest_loss.items():
        v = (
            "fails even without loss"
            if val == -1
            else ("any loss" if val == "any" else f"L <= {val}")
        )
        mark = " (state budget ran out: a lower bound)" if name in t.limited else ""
        out.append(f"  {name:<13} largest loss: {v}{mark}")
    L = t.options.loss
    ct = f"{t.min_contact_timeout:g}s" if t.min_contact_timeout is not None else "none found"
    rm = str(t.min_repeat_max) if t.min_repeat_max is not None else "none found"
    for key, what in (("contact.timeout", "ct"), ("repeat.max", "rm")):
        if key in t.limited:
            note = " (state budget ran out: an upper bound)"
            ct, rm = (ct + note, rm) if what == "ct" else (ct, rm + note)
    out.append(
        f"  for L = {L}: smallest contact.timeout {ct} (spurious), smallest repeat.max {rm} (inform)"
    )
    return "\n".join(out) + "\n"


def _first_trace(results) -> dict[str, Any] | None:
    from relbeh_dsl.verify.trace import TRACE_VERSION

    for f, r in results:
        for p in r.violated:
            if p.trace:
                o = r.options
                return {
                    "relbeh_trace": TRACE_VERSION,
                    "file": f,
                    "commitment": r.commitment,
                    "property": p.name,
                    "message": p.message,
                    "options": {
                        "loss": o.loss,
                        "dup": o.dup,
                        "reorder": o.reorder,
                        "crash": o.crash,
                        "tick": o.tick,
                    },
                    "ticks": p.trace,
                }
    return None
