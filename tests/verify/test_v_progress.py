"""A long search reports that it is alive, without changing what it finds."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import pytest
from v_helpers import ROOT, commitment_of

from relbeh_dsl.verify import CheckOptions, check_commitment
from relbeh_dsl.verify.explore import PROGRESS_EVERY


def test_progress_counts_grow_and_the_result_is_the_same() -> None:
    c = commitment_of(ROOT / "behaviours" / "pass.rb")
    options = CheckOptions(loss=2, dup=True, reorder=True)
    calls: list[tuple[int, int]] = []
    res = check_commitment(c, options, progress=lambda e, f: calls.append((e, f)))
    quiet = check_commitment(c, options)
    assert len(calls) == 1 + (res.states - 1) // PROGRESS_EVERY
    assert [e for e, _ in calls] == [k * PROGRESS_EVERY for k in range(len(calls))]
    assert all(e < f <= res.states for e, f in calls[1:])
    assert (res.states, res.transitions, res.ok) == (quiet.states, quiet.transitions, quiet.ok)


def test_the_n_robot_search_reports_progress_too() -> None:
    c = commitment_of(Path(__file__).parents[1] / "runtime" / "trio.rb")
    calls: list[tuple[int, int]] = []
    res = check_commitment(c, CheckOptions(loss=0), progress=lambda e, f: calls.append((e, f)))
    assert calls and calls[0] == (0, 1) and res.states > 1


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_cli_shows_a_live_line_only_on_a_terminal_and_never_in_json(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from relbeh_cli.cmd_check import _search_status
    from relbeh_cli.common import OutputFormat

    monkeypatch.setattr(sys, "stderr", io.StringIO())  # a pipe or a CI log
    with _search_status("pass", OutputFormat.text) as progress:
        assert progress is None
    monkeypatch.setattr(sys, "stderr", _Terminal())
    with _search_status("pass", OutputFormat.json) as progress:
        assert progress is None
    with _search_status("pass", OutputFormat.text) as progress:
        assert progress is not None
        progress(20_000, 25_000)


def test_the_trap_analysis_and_the_traces_get_a_line_too(monkeypatch: pytest.MonkeyPatch) -> None:
    """What comes after the search can take as long as it (issue 11): the live line
    says so, and the library reports each stage once, in order."""
    c = commitment_of(ROOT / "tests" / "verify" / "bugs" / "trap.rb")
    stages: list[str] = []
    res = check_commitment(c, CheckOptions(loss=0), stage=stages.append)
    assert res.prop("trap").status == "violated"
    assert stages == [
        f"{res.states:,} states; trap analysis",
        f"{res.states:,} states; verdicts and shortest traces",
    ]
    from relbeh_cli.cmd_check import _search_status
    from relbeh_cli.common import OutputFormat

    monkeypatch.setattr(sys, "stderr", _Terminal())
    with _search_status("trap", OutputFormat.text) as status:
        assert status is not None
        status.stage("130 states; trap analysis")
        assert status.line.status == "checking trap: 130 states; trap analysis"
