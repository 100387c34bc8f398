"""The CLI contract of issue 2 §6: rendered diagnostics, ``--output-format json`` on
every path (clean, problems, syntax errors, usage errors, unreadable paths), exit codes
0/1/2, ``--strict``, results on stdout and diagnostics on stderr, never a traceback.

Most cases run ``relbeh_cli.main`` in-process (fast); a few run the real console
entry point in a child process.
"""

from __future__ import annotations

import json
import shutil

import pytest
from comp_helpers import BEHAVIOURS, ERRORS, MINIMAL, SHIPPED, run_cli

from relbeh_cli import main


def cli(capsys, *args: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(list(args))
    out, err = capsys.readouterr()
    code = exc.value.code if isinstance(exc.value.code, int) else 0
    assert "Traceback" not in out + err
    return code, out, err


def as_json(out: str) -> dict:
    data = json.loads(out)
    assert isinstance(data, dict) and "ok" in data
    return data


# ------------------------------------------------------------------ text rendering


def test_rendered_diagnostic_has_location_source_line_carets_and_note(capsys, tmp_path):
    bad = tmp_path / "bad.rb"
    bad.write_text(MINIMAL.replace("request when has_ball", "request when has_bal"))
    code, out, err = cli(capsys, "validate", str(bad))
    assert code == 1
    assert err.splitlines() == [
        f"{bad}:6:18: error[RB104]: unknown predicate 'has_bal'",
        "   6 |     request when has_bal",
        "     |                  ^^^^^^^",
        "     = help: did you mean 'has_ball'?",
    ]
    assert out == "1 error(s), 0 warning(s) in 1 file(s)\n"


def test_syntax_error_rendering_names_what_was_expected(capsys, tmp_path):
    bad = tmp_path / "syntax.rb"
    bad.write_text(MINIMAL.replace("roles kicker, receiver", "roles kicker receiver"))
    code, _, err = cli(capsys, "validate", str(bad))
    assert code == 1
    first, src, carets = err.splitlines()[:3]
    assert first.startswith(f"{bad}:2:16: error[RB001]: unexpected 'receiver': expected ")
    assert "','" in first
    assert src == "   2 |   roles kicker receiver"
    assert carets == "     |                ^^^^^^^^"


def test_warning_rendering_and_strict(capsys):
    caveat = str(ERRORS / "RB171_caveat.rb")
    code, out, err = cli(capsys, "validate", caveat)
    assert code == 0 and "warning[RB171]" in err and "1 warning(s)" in out
    code, out, err = cli(capsys, "validate", "--strict", caveat)
    assert code == 1 and "warning[RB171]" in err
    code, out, _ = cli(capsys, "validate", "--strict", "--output-format", "json", caveat)
    data = as_json(out)
    assert code == 1 and data["ok"] is False and data["warnings"] == 1 and data["errors"] == 0


# ------------------------------------------------------------------ exit codes + json


def test_shipped_files_validate_clean_text_and_json(capsys):
    paths = [str(p) for p in SHIPPED]
    code, out, err = cli(capsys, "validate", "--strict", *paths)
    assert (code, err) == (0, "") and out == f"{len(paths)} file(s) ok\n"
    code, out, err = cli(capsys, "validate", "--output-format", "json", *paths)
    data = as_json(out)
    assert code == 0 and err == "" and data["ok"] is True and data["diagnostics"] == []
    assert [f["file"] for f in data["files"]] == paths
    assert all(f["readable"] and f["ok"] for f in data["files"])


def test_problems_found_json(capsys):
    path = str(ERRORS / "RB104_unknown_predicate.rb")
    code, out, err = cli(capsys, "validate", "--output-format", "json", path)
    data = as_json(out)
    assert code == 1 and err == ""
    (d,) = data["diagnostics"]
    assert d["code"] == "RB104" and d["severity"] == "error" and d["line"] == 7
    assert d["column"] == 18 and d["end_column"] == 25
    assert d["notes"] == ["help: did you mean 'has_ball'?"]


def test_syntax_error_json(capsys):
    path = str(ERRORS / "RB003_unexpected_eof.rb")
    code, out, _ = cli(capsys, "validate", "--output-format", "json", path)
    data = as_json(out)
    assert code == 1 and [d["code"] for d in data["diagnostics"]] == ["RB003"]
    assert data["files"][0]["readable"] is True


@pytest.mark.parametrize("kind", ["missing", "directory"])
@pytest.mark.parametrize("command", ["validate", "compile", "fmt"])
def test_unreadable_path_exits_2_in_text_and_json(capsys, tmp_path, kind, command):
    path = tmp_path / "nope.rb"
    if kind == "directory":
        path.mkdir()
    code, out, err = cli(capsys, command, str(path))
    assert code == 2 and "RB000" in err and str(path) in err
    code, out, err = cli(capsys, command, "--output-format", "json", str(path))
    data = as_json(out)
    assert code == 2 and data["ok"] is False
    assert [d["code"] for d in data["diagnostics"]] == ["RB000"]


def test_unreadable_path_among_good_ones_still_reports_all(capsys, tmp_path):
    good = str(BEHAVIOURS / "pass.rb")
    bad = str(ERRORS / "RB104_unknown_predicate.rb")
    code, out, _ = cli(capsys, "validate", "--output-format", "json", good, bad, "/nonexistent.rb")
    data = as_json(out)
    assert code == 2
    assert [f["readable"] for f in data["files"]] == [True, True, False]
    assert {d["code"] for d in data["diagnostics"]} == {"RB104", "RB000"}


@pytest.mark.parametrize(
    "args",
    [
        ["validate", "--bogus", "x.rb"],
        ["validate"],
        ["compile", "behaviours/pass.rb", "--format", "svg"],
        ["nosuchcommand"],
        ["fmt"],
    ],
)
def test_usage_errors_exit_2_text_and_json(capsys, args):
    code, out, err = cli(capsys, *args)
    assert code == 2 and out == "" and err.strip()
    code, out, err = cli(capsys, *args, "--output-format", "json")
    data = as_json(out)
    assert code == 2 and data["ok"] is False and data["error"]["kind"] == "usage"


def test_compile_outputs_on_stdout_and_file(capsys, tmp_path):
    path = str(BEHAVIOURS / "pass.rb")
    code, out, err = cli(capsys, "compile", path)
    assert code == 0 and err == "" and json.loads(out)["commitments"][0]["name"] == "pass"
    for fmt, head in (("dot", 'digraph "pass" {'), ("mermaid", "stateDiagram-v2")):
        code, out, _ = cli(capsys, "compile", path, "-f", fmt)
        assert code == 0 and out.startswith(head)
    target = tmp_path / "sub" / "pass.dot"
    code, out, err = cli(capsys, "compile", path, "-f", "dot", "-o", str(target))
    assert code == 0 and out == "" and target.read_text().startswith('digraph "pass" {')
    code, out, _ = cli(capsys, "compile", path, "-o", str(target), "--output-format", "json")
    assert code == 0 and as_json(out) == {
        "ok": True,
        "output": str(target),
        "format": "json",
        "diagnostics": [],
    }


def test_compile_to_an_unwritable_output_is_an_io_error(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    target = str(blocker / "out.dot")  # a path through a file cannot be created
    path = str(BEHAVIOURS / "pass.rb")
    code, out, err = cli(capsys, "compile", path, "-f", "dot", "-o", target)
    assert code == 2 and out == "" and "cannot write" in err
    code, out, _ = cli(capsys, "compile", path, "-o", target, "--output-format", "json")
    assert code == 2 and as_json(out)["error"]["kind"] == "usage"


def test_compile_with_errors_writes_nothing(capsys, tmp_path):
    target = tmp_path / "out.json"
    bad = str(ERRORS / "RB104_unknown_predicate.rb")
    code, out, err = cli(capsys, "compile", bad, "-o", str(target))
    assert code == 1 and not target.exists() and "RB104" in err
    code, out, _ = cli(capsys, "compile", bad, "--output-format", "json")
    assert code == 1 and as_json(out)["diagnostics"][0]["code"] == "RB104"


def test_compile_unknown_commitment_is_a_usage_error(capsys):
    path = str(BEHAVIOURS / "pass.rb")
    code, _, err = cli(capsys, "compile", path, "-c", "nope")
    assert code == 2 and "no commitment 'nope'" in err
    code, out, _ = cli(capsys, "compile", path, "-c", "nope", "--output-format", "json")
    assert code == 2 and as_json(out)["error"]["kind"] == "usage"


def test_fmt_check_and_rewrite(capsys, tmp_path):
    messy = tmp_path / "messy.rb"
    messy.write_text(MINIMAL.replace("\n\n", "\n").replace("  roles", "roles"))
    code, out, _ = cli(capsys, "fmt", "--check", str(messy))
    assert code == 1 and out == f"would reformat {messy}\n"
    code, out, _ = cli(capsys, "fmt", "--check", "--output-format", "json", str(messy))
    assert code == 1 and as_json(out)["changed"] == [str(messy)]
    code, out, _ = cli(capsys, "fmt", str(messy))
    assert code == 0 and messy.read_text() == MINIMAL
    code, out, _ = cli(capsys, "fmt", "--check", str(messy))
    assert code == 0 and "already formatted" in out


def test_fmt_of_a_syntax_error_reports_it_and_leaves_the_file(capsys, tmp_path):
    bad = tmp_path / "bad.rb"
    shutil.copy(ERRORS / "RB001_unexpected_token.rb", bad)
    before = bad.read_bytes()
    code, out, _ = cli(capsys, "fmt", "--output-format", "json", str(bad))
    assert code == 1 and as_json(out)["diagnostics"][0]["code"] == "RB001"
    assert bad.read_bytes() == before


def test_fmt_refuses_a_file_it_would_lose_text_of(capsys, tmp_path):
    """A section written twice is kept in the syntax tree only once: formatting would
    drop the second copy, so fmt reports RB120 and leaves the file alone."""
    dup = tmp_path / "dup.rb"
    shutil.copy(ERRORS / "RB120_duplicate_section.rb", dup)
    before = dup.read_bytes()
    code, _, err = cli(capsys, "fmt", str(dup))
    assert code == 1 and "RB120" in err and dup.read_bytes() == before


def test_schema_is_json(capsys):
    code, out, _ = cli(capsys, "schema")
    assert code == 0 and json.loads(out)["title"].startswith("relbeh IR")


# ------------------------------------------------------------------ real processes


def test_console_entry_point_end_to_end(tmp_path):
    ok = run_cli("validate", *[str(p) for p in SHIPPED])
    assert ok.returncode == 0 and ok.stderr == ""
    binary = tmp_path / "x.rb"
    binary.write_bytes(b"\x00\x01\x02behaviour")
    res = run_cli("validate", "--output-format", "json", str(binary))
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert json.loads(res.stdout)["diagnostics"][0]["code"] == "RB004"
    res = run_cli("validate", str(tmp_path / "missing.rb"))
    assert res.returncode == 2 and "RB000" in res.stderr and "Traceback" not in res.stderr


def test_a_variant_diagnostic_points_into_the_base_file(capsys, tmp_path):
    """An inherited state keeps its base file's span: the warning the variant causes is
    rendered with the base file's name, line and source text."""
    (tmp_path / "base.rb").write_text(MINIMAL)
    variant = tmp_path / "v.rb"
    variant.write_text(
        'import "base.rb"\n\nbehaviour v extends b {\n'
        "  switch {\n    done when me == kicker and has_ball\n  }\n}\n"
    )
    code, out, err = cli(capsys, "validate", str(variant))
    assert code == 0 and "1 warning(s)" in out
    assert err.splitlines()[:3] == [
        f"{tmp_path / 'base.rb'}:11:5: warning[RB171]: in state 'go' only kicker can "
        "switch on, but only receiver acts there",
        "  11 |     go after accept",
        "     |     ^^",
    ]


def test_compile_shows_warnings_and_still_succeeds(capsys, tmp_path):
    caveat = str(ERRORS / "RB171_caveat.rb")
    code, out, err = cli(capsys, "compile", caveat, "-f", "dot")
    assert code == 0 and out.startswith('digraph "b"') and "warning[RB171]" in err
    code, out, err = cli(capsys, "compile", caveat, "--output-format", "json")
    assert code == 0 and json.loads(out)["commitments"][0]["name"] == "b"
    assert json.loads(err)["diagnostics"][0]["code"] == "RB171"
    target = tmp_path / "b.dot"
    code, out, _ = cli(capsys, "compile", caveat, "-o", str(target), "--output-format", "json")
    assert code == 0 and [d["code"] for d in as_json(out)["diagnostics"]] == ["RB171"]
