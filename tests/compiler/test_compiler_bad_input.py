"""Bad input never crashes (issue 2 §7): each case gets a diagnostic and exit 1 — or 2
for a path that cannot be read — and never a traceback."""

from __future__ import annotations

import pytest
from comp_helpers import BEHAVIOURS, MINIMAL, SHIPPED

from relbeh_cli import main
from relbeh_dsl.compiler import SourceError, compile_bytes, compile_file, compile_source
from relbeh_dsl.diagnostics import Severity


def codes(result) -> list[str]:
    return [d.code for d in result.diagnostics]


def validate(capsys, path) -> tuple[int, str]:
    with pytest.raises(SystemExit) as exc:
        main(["validate", str(path)])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return exc.value.code, err


BIG_COMMENTS = ("# " + "x" * 97 + "\n") * 100_000  # 10 MB


CASES = {
    "empty": (b"", "RB006", 1),
    "whitespace only": (b"  \n\t\n\n", "RB006", 1),
    "comments only": (b"# nothing here\n", "RB006", 1),
    "binary": (bytes(range(256)) * 8, "RB004", None),
    "nul in text": (MINIMAL.encode().replace(b"has_ball", b"has\x00ball"), "RB004", None),
    "not utf-8": ("# café\n".encode("latin-1") + MINIMAL.encode(), "RB004", 1),
    "utf-16": (MINIMAL.encode("utf-16"), "RB004", None),
    "10 MB then a syntax error": ((BIG_COMMENTS + "behaviour {\n").encode(), "RB001", 100_001),
    "10 MB of one token soup": (b"x " * 5_000_000, "RB001", 1),
    "1,000-deep parentheses": (
        MINIMAL.replace("has_ball", "(" * 1000 + "has_ball" + ")" * 1000, 1).encode(),
        "RB005",
        6,
    ),
    "1,000 unclosed parentheses": (("(" * 1000).encode(), "RB005", 1),
    "10,000 nots": (
        MINIMAL.replace("has_ball", "not " * 10_000 + "has_ball", 1).encode(),
        "RB005",
        6,
    ),
    "10,000 nested calls": (
        MINIMAL.replace("has_ball", "near(" * 10_000 + "x" + ")" * 10_000, 1).encode(),
        "RB005",
        6,
    ),
    "a lone brace": (b"}", "RB001", 1),
    "an unterminated string": (b'import "pass.rb', "RB002", 1),
    "a BOM then text": ("\ufeff".encode() + MINIMAL.encode(), None, None),
    "CRLF line ends": (MINIMAL.replace("\n", "\r\n").encode(), None, None),
}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_bytes_give_a_diagnostic_not_a_crash(name):
    data, code, line = CASES[name]
    result = compile_bytes(data, "bad.rb", base_dir=BEHAVIOURS)
    if code is None:  # acceptable input after all: it must compile cleanly
        assert result.ok and result.diagnostics == (), codes(result)
        return
    assert not result.ok
    assert codes(result)[0] == code, codes(result)
    if line is not None:
        assert result.diagnostics[0].location.line == line
    assert all(d.severity is Severity.ERROR for d in result.diagnostics)


@pytest.mark.parametrize("name", ["empty", "binary", "not utf-8", "1,000-deep parentheses"])
def test_cli_exits_1_for_bad_content(capsys, tmp_path, name):
    path = tmp_path / "bad.rb"
    path.write_bytes(CASES[name][0])
    code, err = validate(capsys, path)
    assert code == 1 and CASES[name][1] in err


def test_cli_exits_2_for_a_directory_and_a_missing_path(capsys, tmp_path):
    code, err = validate(capsys, tmp_path)
    assert code == 2 and "is a directory" in err
    code, err = validate(capsys, tmp_path / "missing.rb")
    assert code == 2 and "no such file" in err


def test_cli_exits_2_for_a_path_that_cannot_be_read(capsys, tmp_path):
    """A path through a file (``a.rb/b.rb``) fails to open whatever the user's rights
    (a mode-000 file would not do: root reads it)."""
    (tmp_path / "a.rb").write_text(MINIMAL)
    code, err = validate(capsys, tmp_path / "a.rb" / "b.rb")
    assert code == 2 and "cannot read" in err and "RB000" in err


def test_compile_file_raises_source_error_only_for_paths(tmp_path):
    with pytest.raises(SourceError):
        compile_file(tmp_path)
    with pytest.raises(SourceError):
        compile_file(tmp_path / "missing.rb")
    with pytest.raises(SourceError):
        compile_file("bad\x00name.rb")


STRANGE_IMPORTS = {
    "empty": "",
    "dot": ".",
    "root": "/",
    "nul": "\x00",
    "nul inside": "a\x00b.rb",
    "dev null": "/dev/null",
    "dev zero": "/dev/zero",
    "far up": "../" * 50 + "x.rb",
    "too long": "x" * 5000,
}


@pytest.mark.parametrize("target", list(STRANGE_IMPORTS.values()), ids=list(STRANGE_IMPORTS))
def test_strange_import_paths_are_diagnostics(tmp_path, target):
    text = f'import "{target}"\n\n' + MINIMAL
    result = compile_source(text, str(tmp_path / "t.rb"), base_dir=tmp_path)
    assert "RB010" in codes(result) or "RB006" in codes(result) or "RB011" in codes(result)


def test_every_prefix_of_every_shipped_file():
    """Truncated files: each prefix compiles to a result, never an exception; a prefix
    cut inside a construct gets a syntax diagnostic located within the text."""
    for path in SHIPPED:
        text = path.read_text("utf-8")
        for end in range(len(text) + 1):
            prefix = text[:end]
            result = compile_source(prefix, path.name, base_dir=BEHAVIOURS)
            lines = prefix.split("\n")
            for d in result.diagnostics:
                if d.location is not None and d.file == path.name:
                    assert 1 <= d.location.line <= len(lines), (path.name, end, d)
        assert compile_source(text, path.name, base_dir=BEHAVIOURS).ok


def test_a_very_deep_import_chain_is_a_diagnostic(capsys, tmp_path):
    """Each import level recurses through the compiler: 300 files importing each other
    in a chain used to end in a RecursionError (an internal error, exit 3)."""
    n = 300
    for i in range(n):
        head = f'import "f{i + 1}.rb"\n\n' if i + 1 < n else ""
        body = MINIMAL.replace("behaviour b {", f"behaviour b{i} {{")
        (tmp_path / f"f{i}.rb").write_text(head + body)
    result = compile_file(tmp_path / "f0.rb")
    assert not result.ok
    assert any("nested deeper than" in d.message for d in result.diagnostics)
    code, err = validate(capsys, tmp_path / "f0.rb")
    assert code == 1 and "RB010" in err


def test_a_long_but_reasonable_import_chain_compiles(tmp_path):
    n = 30
    for i in range(n):
        head = f'import "f{i + 1}.rb"\n\n' if i + 1 < n else ""
        body = MINIMAL.replace("behaviour b {", f"behaviour b{i} {{")
        (tmp_path / f"f{i}.rb").write_text(head + body)
    assert compile_file(tmp_path / "f0.rb").ok
