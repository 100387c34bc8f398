"""``relbeh check``: exit codes 0/1/2, text and JSON on every path, the saved trace."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from v_helpers import BUGS, SHIPPED

from relbeh_cli import main


def cli(capsys, *args: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(list(args))
    out, err = capsys.readouterr()
    code = exc.value.code if isinstance(exc.value.code, int) else 0
    assert "Traceback" not in out + err
    return code, out, err


def test_all_proved_exits_0_and_prints_the_statistics(capsys):
    code, out, err = cli(capsys, "check", str(SHIPPED["pass"]), "--loss", "1")
    assert code == 0, out + err
    assert "states" in out and "transitions" in out and "depth" in out and "=> all proved" in out
    for prop in ("completeness", "agreement", "inform", "spurious", "solitude", "trap"):
        assert f"proved         {prop}" in out
    assert err == ""


def test_a_violation_exits_1_with_trace_on_stdout_and_diagnostic_on_stderr(capsys):
    code, out, err = cli(capsys, "check", str(BUGS["no_tiebreak"]), "--loss", "0")
    assert code == 1
    assert "violated       agreement" in out and "counterexample for agreement (7 ticks)" in out
    assert "tick 6" in out and "left(done)" in out and "left(failed)" in out
    # the rules involved are inherited from the shipped pass: the diagnostic points there
    assert "error[RB605]" in err and "behaviours/pass.rb:" in err and "^" in err
    assert "tiebreak" in err


def test_json_output_on_a_violation(capsys):
    code, out, _ = cli(
        capsys, "check", str(BUGS["repeat_max_low"]), "--loss", "2", "--output-format", "json"
    )
    assert code == 1
    doc = json.loads(out)
    assert doc["ok"] is False
    (res,) = doc["results"]
    assert res["commitment"] == "repeat_max_low" and res["options"]["loss"] == 2 and res["complete"]
    assert res["states"] > 0 and res["transitions"] >= res["states"] - 1 and res["depth"] > 0
    props = {p["property"]: p for p in res["properties"]}
    assert props["inform"]["status"] == "violated" and props["inform"]["length"] == 6
    assert len(props["inform"]["trace"]) == 6 and props["agreement"]["status"] == "proved"
    assert any(d["code"] == "RB606" for d in doc["diagnostics"])


def test_budget_exceeded_exits_2_and_says_so(capsys):
    code, out, err = cli(capsys, "check", str(SHIPPED["pass"]), "--max-states", "50")
    assert code == 2
    assert "STATE BUDGET EXCEEDED" in out and "RB609" in err
    code, out, _ = cli(
        capsys, "check", str(SHIPPED["pass"]), "--max-states", "50", "--output-format", "json"
    )
    doc = json.loads(out)
    assert code == 2 and doc["ok"] is False and doc["results"][0]["complete"] is False


@pytest.mark.parametrize(
    "args",
    [
        ["--loss", "-1"],
        ["--tick", "0"],
        ["--max-states", "0"],
        ["--commitment", "nope"],
        ["--bogus"],
    ],
)
def test_usage_errors_exit_2(capsys, args):
    code, out, err = cli(capsys, "check", str(SHIPPED["pass"]), *args)
    assert code == 2 and (err or out)
    code, out, _ = cli(capsys, "check", str(SHIPPED["pass"]), *args, "--output-format", "json")
    assert code == 2 and json.loads(out)["ok"] is False


def test_unreadable_file_exits_2(capsys, tmp_path):
    code, _, err = cli(capsys, "check", str(tmp_path / "missing.rb"))
    assert code == 2 and "missing.rb" in err


def test_file_with_compile_errors_exits_1(capsys, tmp_path):
    bad = tmp_path / "bad.rb"
    bad.write_text("behaviour b { roles a }\n")
    code, _, err = cli(capsys, "check", str(bad))
    assert code == 1 and "error[" in err


def test_dup_reorder_crash_flags_reach_the_checker(capsys):
    code, out, _ = cli(
        capsys,
        "check",
        str(SHIPPED["integrated_pass"]),
        "--loss",
        "1",
        "--dup",
        "--reorder",
        "--crash",
        "--output-format",
        "json",
    )
    res = json.loads(out)["results"][0]
    assert code == 0 and res["options"] == {
        "loss": 1,
        "dup": True,
        "reorder": True,
        "crash": True,
        "tick": 0.1,
        "max_states": 2000000,
        "symmetry": True,
    }


def test_save_trace_writes_a_replayable_document(capsys, tmp_path):
    path = tmp_path / "cex.json"
    code, _, _ = cli(
        capsys, "check", str(BUGS["no_tiebreak"]), "--loss", "0", "--save-trace", str(path)
    )
    assert code == 1
    doc = json.loads(path.read_text())
    assert (
        doc["relbeh_trace"] == 1
        and doc["commitment"] == "no_tiebreak"
        and doc["property"] == "agreement"
    )
    assert len(doc["ticks"]) == 7 and set(doc["ticks"][0]["robots"]) == {"kicker", "receiver"}


def test_tolerance_report(capsys):
    code, out, _ = cli(capsys, "check", str(BUGS["timeout_short"]), "--tolerance", "--loss", "1")
    assert code == 0
    assert "spurious      largest loss: L <= 0" in out
    assert "smallest contact.timeout 0.8s" in out
    code, out, _ = cli(
        capsys,
        "check",
        str(BUGS["timeout_short"]),
        "--tolerance",
        "--loss",
        "1",
        "--output-format",
        "json",
    )
    tol = json.loads(out)["tolerance"][0]
    assert tol["largest_loss"]["spurious"] == 0 and tol["min_contact_timeout_s"] == pytest.approx(
        0.8
    )


THREE_ROLES = """
behaviour trio {
  roles a, b, c
  initiator a
  setup {
    request when has_ball
    accept when a.state == request
  }
  loop {
    work after accept
  }
  switch {
    work when me == a and b.state == accept
    done from work when me == a and succeeded(standBy)
    failed from * when failed and not succeeded(standBy)
  }
  table {
    states: work
    a: standBy
    b: standBy
    c: standBy
  }
}
"""


def test_a_three_role_commitment_is_verified(capsys, tmp_path):
    """Three roles used to be outside the model (exit 2, RB610); now they are checked:
    this one ends a in done while b and c fail in the same tick (no tiebreak)."""
    f = tmp_path / "trio.rb"
    f.write_text(THREE_ROLES)
    code, out, err = cli(capsys, "check", str(f), "--loss", "0")
    assert code == 1 and "violated       agreement" in out and "error[RB605]" in err
    assert "RB610" not in err and "NOT VERIFIED" not in out
    # robots are named A (the initiator), B, C, each with the role it took
    assert "      A:a        idle -> request" in out and "C:" in out
    code, out, _ = cli(capsys, "check", str(f), "--loss", "0", "--output-format", "json")
    (res,) = json.loads(out)["results"]
    trace = next(p for p in res["properties"] if p["property"] == "agreement")["trace"]
    assert set(trace[0]["robots"]) == {"A", "B", "C"} and len(trace[0]["channels"]) == 6
    ends = {r["after"]["state"] for r in trace[-1]["robots"].values()}
    assert ends == {"left(done)", "left(failed)"}


def test_compile_promela_takes_the_options_of_check(capsys, tmp_path):
    code, out, _ = cli(
        capsys,
        "compile",
        str(SHIPPED["pass"]),
        "--format",
        "promela",
        "--loss",
        "2",
        "--dup",
        "--crash",
    )
    assert code == 0 and "loss <= 2 consecutive per channel, delay=1, crash=1, tick=0.1s" in out
    assert "#define LOSS 2" in out and "#define DELAY 1" in out and "#define CRASH 1" in out
    code, out, _ = cli(
        capsys, "compile", str(SHIPPED["pass"]), "--format", "promela", "--tick", "0.05"
    )
    assert code == 0 and "tick=0.05s" in out and "#define TTO 30" in out
    # three roles: the N-robot model, written atomically to a file, JSON on stdout
    f = tmp_path / "trio.rb"
    f.write_text(THREE_ROLES)
    pml = tmp_path / "trio.pml"
    code, out, _ = cli(
        capsys,
        "compile",
        str(f),
        "--format",
        "promela",
        "--loss",
        "0",
        "--reorder",
        "-o",
        str(pml),
        "--output-format",
        "json",
    )
    assert code == 0 and json.loads(out)["output"] == str(pml)
    text = pml.read_text()
    assert "3 robots" in text and "delay=1" in text and "channels: 0=A->B" in text


@pytest.mark.parametrize("args", [["--loss", "-1"], ["--tick", "0"]])
def test_compile_promela_bad_options_exit_2(capsys, args):
    code, out, err = cli(capsys, "compile", str(SHIPPED["pass"]), "--format", "promela", *args)
    assert code == 2 and "error" in err
    code, out, _ = cli(
        capsys,
        "compile",
        str(SHIPPED["pass"]),
        "--format",
        "promela",
        *args,
        "--output-format",
        "json",
    )
    assert code == 2 and json.loads(out)["ok"] is False


def test_compile_promela_of_a_model_it_cannot_encode_is_a_usage_error(capsys, tmp_path):
    slow = tmp_path / "slow.rb"
    (tmp_path / "pass.rb").write_text(Path(SHIPPED["pass"]).read_text())  # imports stay in the tree
    slow.write_text(
        'import "pass.rb"\nbehaviour slow extends pass {\n  params { contact.timeout = 9000s }\n}\n'
    )
    code, _, err = cli(capsys, "compile", str(slow), "--format", "promela")
    assert code == 2 and "raise --tick" in err


def test_a_violation_found_before_the_budget_ran_out_exits_1(capsys):
    """The budget stops the proof, not the finding: the shortest counterexample is
    real, so the exit code says 'problem found' (1), not 'not decided' (2)."""
    code, out, err = cli(
        capsys, "check", str(BUGS["no_tiebreak"]), "--loss", "1", "--max-states", "400"
    )
    assert code == 1, out
    assert "STATE BUDGET EXCEEDED" in out and "violated       agreement" in out
    assert "RB609" in err and "RB605" in err
