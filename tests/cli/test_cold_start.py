"""The cold start of ``relbeh validate`` cannot regress silently.

Editors and CI hooks run ``relbeh validate`` on every save, so what it imports is part
of its contract: never the simulator's stack (numpy, pymunk, pyarrow, matplotlib), never
the runtime, and on a plain command line not even typer. A plain command line runs
without typer (``relbeh_cli.plain``), so its parser is checked here against click's:
whatever the plain path accepts, typer must have parsed to the same call.
"""

from __future__ import annotations

import contextlib
import inspect
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import relbeh_cli as cli
from relbeh_cli.plain import PLAIN_COMMANDS, PlainSpec, parse_plain

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = [str(p) for p in sorted((ROOT / "behaviours").glob("*.rb"))]
CAVEAT = str(ROOT / "tests" / "errors" / "RB171_caveat.rb")

#: what a command that only reads .rb files must never load
HEAVY = ("numpy", "pymunk", "pyarrow", "matplotlib", "runtime")
TYPER = ("typer", "click")

_PROBE = """\
import json, sys
from relbeh_cli import main
try:
    main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
sys.stderr.write("\\nMODULES " + json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


def imported_by(*args: str, full: bool = False) -> tuple[int, set[str]]:
    """Run ``relbeh ARGS`` in a fresh interpreter: its exit status and the top-level
    packages it had imported when it exited (``full``: every module's whole name)."""
    res = subprocess.run(
        [sys.executable, "-c", _PROBE, *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert "Traceback" not in res.stderr, res.stderr
    report = json.loads(res.stderr.rsplit("\nMODULES ", 1)[1])
    if full:
        return report["code"], set(report["modules"])
    return report["code"], {m.split(".")[0] for m in report["modules"]}


@pytest.mark.parametrize(
    "args",
    [
        ["validate", *SHIPPED],
        ["validate", "--strict", "--output-format", "json", CAVEAT],
        [
            "validate",
            "--output-format=text",
            str(ROOT / "tests" / "errors" / "RB104_unknown_predicate.rb"),
        ],
        ["fmt", "--check", *SHIPPED],
        ["compile", SHIPPED[0], "--format", "dot"],
    ],
    ids=["validate", "validate-json-strict", "validate-problems", "fmt-check", "compile"],
)
def test_a_plain_command_line_loads_neither_typer_nor_the_simulator(args):
    code, packages = imported_by(*args)
    assert code in (0, 1)
    assert not packages & {*HEAVY, *TYPER}, packages & {*HEAVY, *TYPER}
    assert "relbeh_dsl" in packages  # it did compile
    # the parser runs from shipped tables (relbeh_dsl.lalr): Lark is for generating them
    assert "lark" not in packages
    if args[0] == "validate":  # it checks in the plain IR: no pydantic (issue 10 §5)
        assert "pydantic" not in packages and "pydantic_core" not in packages


@pytest.mark.parametrize(
    "args",
    [
        ["validate", "--", *SHIPPED],  # not plain: typer parses it
        ["validate", "--help"],
        ["compile", SHIPPED[0]],
        ["compile", SHIPPED[0], "--format", "dot"],
        ["fmt", "--check", "--", SHIPPED[0]],
        ["schema"],
    ],
    ids=[
        "validate-via-typer",
        "validate-help",
        "compile",
        "compile-dot",
        "fmt-via-typer",
        "schema",
    ],
)
def test_commands_that_only_read_rb_files_never_load_the_simulator(args):
    code, packages = imported_by(*args)
    assert code == 0
    assert not packages & set(HEAVY), packages & set(HEAVY)


def test_typer_is_given_only_the_named_command():
    code, _ = imported_by("schema")
    assert code == 0
    res = subprocess.run(
        [
            sys.executable,
            "-c",
            _PROBE.replace(
                "sorted(sys.modules)", "sorted(m for m in sys.modules if 'relbeh_cli.cmd_' in m)"
            ),
            "schema",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    report = json.loads(res.stderr.rsplit("\nMODULES ", 1)[1])
    assert report["modules"] == ["relbeh_cli.cmd_schema"]


# ------------------------------------------------------------------ typer, lazily


def run_app(app, args: list[str]) -> tuple[int, str, str]:
    """Run a typer application as ``main`` does; exit status, stdout, stderr."""
    try:
        from typer import _click as click
    except ImportError:  # pragma: no cover - older typer
        import click  # type: ignore[no-redef]

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = app(args=args, prog_name="relbeh", standalone_mode=False)
        except click.exceptions.ClickException as exc:
            exc.show()
            code = exc.exit_code
    return (code if isinstance(code, int) else 0), out.getvalue(), err.getvalue()


@pytest.mark.parametrize(
    "args",
    [
        *([name, "--help"] for name in cli.COMMANDS),
        ["validate"],
        ["validate", "--bogus", "x.rb"],
        ["validate", "--output-format", "JSON", "x.rb"],
        ["compile", "x.rb", "--format", "svg"],
        ["fmt"],
        ["check", "--loss", "many", "x.rb"],
    ],
    ids=lambda a: " ".join(a),
)
def test_the_one_command_application_behaves_like_the_whole_one(args):
    assert run_app(cli.build_app(args), args) == run_app(cli.build_app(), args)


def test_without_a_command_name_every_command_is_listed(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    out = capsys.readouterr().out
    assert exc.value.code == 0
    listed = [line.split()[0] for line in out.split("Commands:\n", 1)[1].splitlines() if line]
    assert listed == list(cli.COMMANDS)


# ------------------------------------------------------------------ the plain parser


def _pieces(spec: PlainSpec) -> tuple[list[tuple[str, ...]], list[tuple[str, ...]]]:
    """What a command line for ``spec`` is made of: the pieces of a plain one (files,
    the spec's options with good values), and the rest (bad values, misspellings,
    words click reads in its own way)."""
    good: list[tuple[str, ...]] = [("a.rb",), ("b.rb",), ("json",), ("",)]
    bad: list[tuple[str, ...]] = [("-",), ("--",), ("--help",), ("-h",), ("--bogus",)]
    for flag in spec.flags:
        good += [(flag,)]
        bad += [(flag[:-1],), (f"{flag}=1",), (f"--no-{flag[2:]}",)]
    for option, (_, enum) in spec.choices.items():
        bad += [(option,), (option[:-2], "json"), (f"{option}=",), (option, "xml")]
        for member in enum:
            good += [(option, member.value), (f"{option}={member.value}",)]
            bad += [(option, member.value.upper())]
    for option in spec.values:
        good += [(option, "5"), (f"{option}=2.5",), (option, "out.json")]
        bad += [(option,), (option, "-1"), (option, "1e3"), (f"{option}=",), (option, " 7")]
    for option in spec.lists:
        good += [(option, "a.b=1"), (f"{option}=c=[2]",)]
        bad += [(option,), (option, "-x"), (f"{option}=",)]
    return good, bad


def _command_lines(spec: PlainSpec) -> st.SearchStrategy[list[str]]:
    """Command lines, half of them made of plain pieces only."""
    good, bad = _pieces(spec)
    pieces = st.one_of(
        st.lists(st.sampled_from(good), max_size=5),
        st.lists(st.sampled_from(good + bad), max_size=5),
    )
    if spec.single is not None:  # one argument exactly: most lines get one, somewhere
        pieces = st.one_of(
            pieces,
            st.tuples(pieces, st.integers(0, 5)).map(
                lambda p: [*p[0][: p[1]], ("a.toml",), *p[0][p[1] :]]
            ),
            st.tuples(pieces, st.integers(0, 5)).map(
                lambda p: [*p[0][: p[1]], ("a.toml",), *p[0][p[1] :]]
            ),
        )
    return pieces.map(lambda chosen: [word for piece in chosen for word in piece])


def _typer_call(command: str, args: list[str], monkeypatch) -> dict | None:
    """The arguments typer calls the command's ``run`` with, or None if it does not."""
    module = sys.modules[f"relbeh_cli.cmd_{command}"]
    calls: list[dict] = []
    original = module.run

    def record(*a, **k) -> int:
        calls.append(dict(inspect.signature(original).bind(*a, **k).arguments))
        return 0

    monkeypatch.setattr(module, "run", record)
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            cli._typer_main([command, *args])
    finally:
        monkeypatch.setattr(module, "run", original)
    assert len(calls) <= 1
    return calls[0] if calls else None


@pytest.mark.parametrize("command", PLAIN_COMMANDS)
def test_what_the_plain_path_accepts_typer_parses_the_same(command, monkeypatch):
    module = __import__(f"relbeh_cli.cmd_{command}", fromlist=["PLAIN"])
    spec: PlainSpec = module.PLAIN
    signature = inspect.signature(module.run)
    accepted = 0

    @settings(max_examples=200, deadline=None, database=None, derandomize=True)
    @given(_command_lines(spec))
    def agree(args: list[str]) -> None:
        nonlocal accepted
        plain = parse_plain(spec, args)
        if plain is None:
            return  # typer's to parse, and to report
        accepted += 1
        expected = dict(signature.bind(**plain).arguments)
        for name, param in signature.parameters.items():
            expected.setdefault(name, param.default)
        assert _typer_call(command, args, monkeypatch) == expected

    agree()
    assert accepted >= 20  # the property was exercised, not vacuous


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["a.rb"], {"files": ["a.rb"]}),
        (["--strict", "a.rb", "b.rb"], {"files": ["a.rb", "b.rb"], "strict": True}),
        (["a.rb", "--output-format", "json"], {"files": ["a.rb"], "output_format": "json"}),
        (["--output-format=text", "a.rb"], {"files": ["a.rb"], "output_format": "text"}),
        (["--output-format", "json", "json"], {"files": ["json"], "output_format": "json"}),
        ([], None),
        (["--strict"], None),
        (["--help"], None),
        (["--", "a.rb"], None),
        (["-", "a.rb"], None),
        (["--output-format"], None),
        (["--output-format", "JSON", "a.rb"], None),
        (["--output-format", "json", "--output-format", "text", "a.rb"], None),
        (["--strict=yes", "a.rb"], None),
        (["--stric", "a.rb"], None),
    ],
)
def test_the_plain_validate_command_line(args, expected):
    from relbeh_cli.cmd_validate import PLAIN

    got = parse_plain(PLAIN, args)
    if expected is None:
        assert got is None
    else:
        assert got is not None
        assert {k: getattr(v, "value", v) for k, v in got.items()} == expected


def test_shell_completion_always_goes_to_typer(monkeypatch):
    from relbeh_cli.plain import plain_command

    assert plain_command(["validate", "a.rb"]) is not None
    monkeypatch.setenv("_RELBEH_COMPLETE", "complete_bash")
    assert plain_command(["validate", "a.rb"]) is None


# ------------------------------------------------------------------ relbeh run

#: what a plain ``relbeh run`` never needs: the CLI framework, plots, Parquet, Dask
RUN_NEVER = (*TYPER, "matplotlib", "pyarrow", "rich", "dask", "distributed")


@pytest.mark.parametrize(
    "args",
    [
        ["run", "scenarios/pass.toml"],
        ["run", "scenarios/pass.toml", "--until", "1", "--seed=3", "--output-format", "json"],
        ["run", "--set", "noise.enabled=false", "scenarios/pass.toml", "--until=0.5"],
    ],
    ids=["run", "run-json-options", "run-set"],
)
def test_a_plain_run_loads_only_the_simulator(args):
    code, packages = imported_by(*args)
    assert code == 0
    assert not packages & set(RUN_NEVER), packages & set(RUN_NEVER)
    assert {"runtime", "pymunk", "numpy", "relbeh_dsl"} <= packages  # it did run


def test_a_plain_run_does_not_load_the_verifier():
    # it asks which radio the proofs cover (relbeh_dsl.proof_radio), not the verifier
    code, modules = imported_by("run", "scenarios/pass.toml", "--until", "0.5", full=True)
    assert code == 0
    assert "relbeh_dsl.proof_radio" in modules
    assert not {m for m in modules if m.startswith("relbeh_dsl.verify")}


@pytest.mark.parametrize(
    "args",
    [
        ["run", "scenarios/pass.toml", "--until", "0.5"],
        ["run", "scenarios/eight.toml", "--until=0.5", "--set", "radio.loss=0.1"],
    ],
    ids=["pass", "eight-set"],
)
def test_a_plain_run_of_rb_behaviours_never_imports_pydantic(args):
    # issue 17: the compiler hands the runtime its checked plain IR, and the scenario
    # loads into the plain models generated from the pydantic ones; the pydantic models
    # are for .json behaviour files, a bad scenario's problems, compile and the verifier
    code, modules = imported_by(*args, full=True)
    assert code == 0
    assert {"relbeh_dsl.ir_plain", "runtime.field.scenario_plain"} <= modules
    assert not {m for m in modules if m.split(".")[0] in ("pydantic", "pydantic_core")}
    assert "relbeh_dsl.ir" not in modules and "runtime.field.scenario" not in modules


_THREADS = """\
import os, sys
from relbeh_cli import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
sys.stderr.write(f"\\nTHREADS {len(os.listdir('/proc/self/task'))}")
"""


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="counts threads in /proc")
@pytest.mark.parametrize(("env", "threads"), [({}, 1), ({"OPENBLAS_NUM_THREADS": "2"}, 2)])
def test_a_run_starts_no_blas_threads_unless_asked(env, threads):
    # one run does no linear algebra: numpy's OpenBLAS workers would only cost start-up
    res = subprocess.run(
        [sys.executable, "-c", _THREADS, "run", "scenarios/pass.toml", "--until", "0.5"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, **env}
        if env
        else {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"},
    )
    assert res.stderr.rsplit("\nTHREADS ", 1)[1] == str(threads), res.stderr


def test_a_bad_scenario_still_gets_pydantics_problems(tmp_path):
    bad = tmp_path / "bad.toml"
    text = (ROOT / "scenarios" / "pass.toml").read_text("utf-8")
    bad.write_text(text.replace("duration = 20.0", 'duration = "20 furlongs"'), "utf-8")
    res = subprocess.run(
        [sys.executable, "-m", "relbeh_cli", "run", str(bad), "--output-format", "json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2
    error = json.loads(res.stdout)["error"]
    assert error["kind"] == "scenario"
    assert error["problems"] == [
        {"key": "duration", "message": "unit 'furlongs' is not a time unit (use s, ms)"}
    ]


def test_run_loads_matplotlib_only_for_a_plot(tmp_path):
    code, packages = imported_by(
        "run", "scenarios/pass.toml", "--until", "0.5", "--plot", str(tmp_path / "p.png")
    )
    assert code == 0 and (tmp_path / "p.png").stat().st_size > 0
    assert "matplotlib" in packages
    assert not packages & {"pyarrow", "dask", *TYPER}
