"""Inputs: devices, FIFOs, huge files, symlink loops, bad encodings, hand-edited IR,
imports that reach out of the project, CR line ends and terminal escapes (issue 10)."""

from __future__ import annotations

import json
import os
import shutil

import pytest
from hostile_cli_helpers import ROOT, no_crash, project, relbeh_here, strict_json

from relbeh_dsl.compiler import MAX_INPUT_BYTES


@pytest.fixture
def cli(capsys, monkeypatch):
    """``relbeh`` run in this process (see :func:`relbeh_here`)."""
    return lambda *args, cwd: relbeh_here(capsys, monkeypatch, *args, cwd=cwd)


def _special_inputs(tmp_path):
    fifo = tmp_path / "pipe.rb"
    os.mkfifo(fifo)
    huge = tmp_path / "huge.rb"
    with open(huge, "wb") as fh:  # sparse: no disk is spent on it
        fh.truncate(MAX_INPUT_BYTES + 1)
    return {
        "/dev/zero": "not a regular file",
        str(fifo): "not a regular file",
        str(huge): "larger than",
    }


@pytest.mark.parametrize(
    "command",
    [
        ("validate",),
        ("fmt",),
        ("compile",),
        ("check",),
        ("run",),
        ("run", "--from-trace"),
    ],
    ids=lambda c: " ".join(c),
)
def test_devices_fifos_and_huge_files_given_directly_are_refused_at_once(cli, tmp_path, command):
    special = _special_inputs(tmp_path)
    if command[0] in ("validate", "fmt", "check"):  # these take many files at once
        res = cli(*command, *special, "--output-format", "json", cwd=tmp_path)
        no_crash(res)
        messages = [d["message"] for d in strict_json(res.stdout)["diagnostics"]]
        assert res.returncode == 2 and len(messages) == len(special), res.stdout
        for message, reason in zip(messages, special.values(), strict=True):
            assert reason in message
        return
    for path, reason in special.items():
        res = cli(*command, path, "--output-format", "json", cwd=tmp_path)
        no_crash(res)
        assert res.returncode == 2, (path, res.stdout, res.stderr)
        assert reason in res.stdout, (path, res.stdout)


def test_a_symlink_loop_is_a_diagnostic_not_a_crash(cli, tmp_path):
    os.symlink("loop.rb", tmp_path / "loop.rb")
    (tmp_path / "a.rb").write_text('import "loop.rb"\n', encoding="utf-8")
    res = cli("validate", "a.rb", cwd=tmp_path)
    no_crash(res)
    assert (
        res.returncode == 1
        and "error[RB010]: cannot import 'loop.rb': a symlink loop" in res.stderr
    )
    res = cli("validate", "loop.rb", "--output-format", "json", cwd=tmp_path)
    assert res.returncode == 2 and strict_json(res.stdout)["diagnostics"][0]["code"] == "RB000"


def test_a_scenario_that_is_not_utf8_is_a_usage_error(cli, tmp_path):
    root = project(tmp_path)
    bad = root / "scenarios" / "latin1.toml"
    bad.write_bytes((root / "scenarios" / "pass.toml").read_bytes().replace(b"pass", b"p\xe4ss"))
    res = cli("run", "scenarios/latin1.toml", cwd=root)
    no_crash(res)
    assert res.returncode == 2 and "not UTF-8 text (byte 0xe4" in res.stderr, res.stderr
    res = cli("run", "scenarios/latin1.toml", "--output-format", "json", cwd=root)
    assert res.returncode == 2 and strict_json(res.stdout)["error"]["kind"] == "scenario"


@pytest.mark.parametrize(
    "mutation",
    ["initiator", "table_role", "predecessor", "one_role"],
)
def test_ir_json_naming_what_it_does_not_declare_is_refused_before_the_run(cli, tmp_path, mutation):
    root = project(tmp_path)
    res = cli("compile", "behaviours/pass.rb", cwd=root)
    doc = json.loads(res.stdout)
    c = doc["commitments"][0]
    if mutation == "initiator":
        c["initiator"] = "nobody"
    elif mutation == "table_role":
        c["table"][0]["role"] = "goalie"
    elif mutation == "predecessor":
        c["states"][-1]["predecessors"] = ["nowhere"]
    else:
        c["roles"] = [c["initiator"]]
    (root / "behaviours" / "pass.json").write_text(json.dumps(doc), encoding="utf-8")
    sc = (root / "scenarios" / "pass.toml").read_text(encoding="utf-8")
    (root / "scenarios" / "ir.toml").write_text(sc.replace("pass.rb", "pass.json"), "utf-8")
    res = cli("run", "scenarios/ir.toml", cwd=root)
    no_crash(res)
    assert res.returncode == 2 and "not an IR module" in res.stderr, res.stderr


@pytest.mark.parametrize("mutation", ["not_embedded", "binding", "row", "misnamed"])
def test_ir_json_with_a_wrong_nested_cell_is_refused_before_the_run(cli, tmp_path, mutation):
    root = project(tmp_path)
    res = cli("compile", "behaviours/give_and_go.rb", cwd=root)
    doc = json.loads(res.stdout)
    c = doc["commitments"][0]
    if mutation == "not_embedded":
        c["inner"] = []
    elif mutation == "binding":
        c["table"][0]["commit"]["binding"] = [["kicker", "a"], ["kicker", "b"]]
    elif mutation == "row":
        c["table"][0]["commit"]["binding"] = [["kicker", "b"], ["receiver", "b"]]
    else:  # the embedded commitment is not the one the cells run
        c["inner"][0]["name"] = "pas"
    (root / "behaviours" / "gg.json").write_text(json.dumps(doc), encoding="utf-8")
    sc = (root / "scenarios" / "give_and_go.toml").read_text(encoding="utf-8")
    (root / "scenarios" / "ir.toml").write_text(sc.replace("give_and_go.rb", "gg.json"), "utf-8")
    res = cli("run", "scenarios/ir.toml", cwd=root)
    no_crash(res)
    assert res.returncode == 2 and "not an IR module" in res.stderr, res.stderr


def test_a_diagnostic_never_quotes_a_file_that_is_not_an_rb_source(cli, tmp_path):
    root = project(tmp_path)
    secret = tmp_path / "secret"
    secret.mkdir()
    (secret / "shadow").write_text("root:TOPSECRET:19000:0:99999:7:::\n", "utf-8")
    (secret / "shadow.rb").write_text("root:TOPSECRET:19000:0:99999:7:::\n", "utf-8")
    os.symlink(secret / "shadow", root / "behaviours" / "looks_fine.rb")
    cases = {
        "plain.rb": f'import "{secret / "shadow"}"\n',  # not a .rb file
        "outside.rb": f'import "{secret / "shadow.rb"}"\n',  # outside the project tree
        "linked.rb": 'import "looks_fine.rb"\n',  # a .rb symlink that leaves the tree
    }
    for name, text in cases.items():
        (root / "behaviours" / name).write_text(text, encoding="utf-8")
        for fmt in ("text", "json"):
            res = cli("validate", f"behaviours/{name}", "--output-format", fmt, cwd=root)
            no_crash(res)
            assert res.returncode == 1, (name, res.stderr)
            assert "TOPSECRET" not in res.stdout + res.stderr, (name, res.stdout + res.stderr)
    # a JSON file named where a .rb file belongs: reported, but its line is not shown
    (root / "ir.json").write_text('{"TOPSECRET": 1}\n', encoding="utf-8")
    res = cli("check", "ir.json", cwd=root)
    assert res.returncode == 1 and "error[RB001]" in res.stderr
    assert "TOPSECRET" not in res.stderr.split("error[RB001]")[0] + res.stderr.split("\n", 1)[1]


def test_imports_out_of_the_project_tree_need_the_opt_in(cli, tmp_path):
    lib = tmp_path / "shared"
    lib.mkdir()
    shutil.copy(ROOT / "behaviours" / "pass.rb", lib / "pass.rb")
    work = tmp_path / "work"
    work.mkdir()
    (work / ".git").mkdir()  # the root of the project tree
    (work / "sub").mkdir()
    shutil.copy(ROOT / "behaviours" / "pass.rb", work / "pass.rb")
    variant = (ROOT / "behaviours" / "integrated_pass.rb").read_text(encoding="utf-8")
    (work / "sub" / "inside.rb").write_text(variant.replace('"pass.rb"', '"../pass.rb"'), "utf-8")
    (work / "sub" / "outside.rb").write_text(
        variant.replace('"pass.rb"', '"../../shared/pass.rb"'), "utf-8"
    )
    assert cli("validate", "sub/inside.rb", cwd=work).returncode == 0
    res = cli("validate", "sub/outside.rb", "--output-format", "json", cwd=work)
    assert res.returncode == 1
    assert "RB012" in [d["code"] for d in strict_json(res.stdout)["diagnostics"]]
    for command in ("validate", "compile", "check"):
        res = cli(command, "sub/outside.rb", "--imports-anywhere", cwd=work)
        assert res.returncode == 0, (command, res.stderr)


def test_cr_only_and_crlf_line_ends_are_line_breaks(cli, tmp_path):
    text = (ROOT / "behaviours" / "pass.rb").read_text(encoding="utf-8")
    for name, end in (("cr.rb", "\r"), ("crlf.rb", "\r\n")):
        (tmp_path / name).write_bytes(text.replace("\n", end).encode("utf-8"))
        res = cli("validate", name, cwd=tmp_path)
        assert res.returncode == 0, res.stderr
        broken = text.replace("has_ball and", "has_bal and", 1)
        (tmp_path / name).write_bytes(broken.replace("\n", end).encode("utf-8"))
        res = cli("validate", name, "--output-format", "json", cwd=tmp_path)
        (diag,) = strict_json(res.stdout)["diagnostics"]
        line = broken.split("\n").index(next(x for x in broken.split("\n") if "has_bal " in x))
        assert (diag["code"], diag["line"]) == ("RB104", line + 1)
        res = cli("fmt", "--check", name, cwd=tmp_path)
        assert res.returncode == 1  # fmt writes \n line ends


ESC = "\x1b]0;owned\x07\x1b[31m"


def test_terminal_escape_sequences_in_names_are_shown_escaped(cli, tmp_path):
    root = project(tmp_path)
    res = cli("validate", f"{ESC}.rb", cwd=root)
    assert res.returncode == 2 and "\x1b" not in res.stderr and "\\x1b]0;owned" in res.stderr
    (root / "behaviours" / "esc.rb").write_text(f'import "{ESC}.rb"\n', encoding="utf-8")
    res = cli("validate", "behaviours/esc.rb", cwd=root)
    assert res.returncode == 1 and "\x1b" not in res.stderr and "\\x1b[31m" in res.stderr
    sc = (root / "scenarios" / "pass.toml").read_text(encoding="utf-8")
    sc = sc.replace('"defender"', json.dumps(f"def{ESC}")).replace('"pass"', json.dumps(ESC))
    (root / "scenarios" / "esc.toml").write_text(sc, encoding="utf-8")
    res = cli("run", "scenarios/esc.toml", "--until", "1", cwd=root)
    assert res.returncode == 0, res.stderr
    assert (
        "\x1b" not in res.stdout and "\x07" not in res.stdout and "def\\x1b]0;owned" in res.stdout
    )
    res = cli("run", "scenarios/esc.toml", "--until", "1", "--output-format", "json", cwd=root)
    assert strict_json(res.stdout)["scenario"] == ESC  # JSON keeps the value, escaped


@pytest.mark.parametrize("until", ["1e308", "inf", "nan", "-1", "0", "86401"])
def test_until_must_be_a_sane_number_of_seconds(cli, tmp_path, until):
    root = project(tmp_path)
    res = cli("run", "scenarios/pass.toml", "--until", until, "--output-format", "json", cwd=root)
    no_crash(res)
    assert res.returncode == 2 and strict_json(res.stdout)["ok"] is False


def test_version_and_schema_take_the_output_format(cli, tmp_path):
    res = cli("--version", cwd=tmp_path)
    assert res.returncode == 0 and res.stdout.startswith("relbeh ")
    res = cli("--version", "--output-format", "json", cwd=tmp_path)
    version = strict_json(res.stdout)["version"]
    assert res.returncode == 0 and version
    text = cli("schema", cwd=tmp_path)
    as_json = cli("schema", "--output-format", "json", cwd=tmp_path)
    assert text.returncode == as_json.returncode == 0
    assert strict_json(text.stdout) == strict_json(as_json.stdout)
    assert strict_json(text.stdout)["title"].startswith("relbeh IR")
    res = cli("schema", "--output-format", "json", "-o", "/dev/null", cwd=tmp_path)
    assert res.returncode == 2 and strict_json(res.stdout)["error"]["kind"] == "usage"
    res = cli("schema", "-o", "s.json", "--output-format", "json", cwd=tmp_path)
    assert res.returncode == 0 and strict_json(res.stdout) == {"ok": True, "output": "s.json"}
    assert strict_json((tmp_path / "s.json").read_text(encoding="utf-8"))["title"].startswith(
        "relbeh IR"
    )
