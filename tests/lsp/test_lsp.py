"""``relbeh lsp`` end to end (pytest-lsp drives the real server over stdio)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import pytest_lsp
from lsprotocol import types as T
from pytest_lsp import ClientServerConfig, LanguageClient

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.asyncio(loop_scope="module")

PASS = (ROOT / "behaviours" / "pass.rb").read_text(encoding="utf-8")


@pytest_lsp.fixture(
    scope="module",
    loop_scope="module",
    config=ClientServerConfig(server_command=[sys.executable, "-m", "relbeh_cli", "lsp"]),
)
async def client(lsp_client: LanguageClient):
    await lsp_client.initialize_session(
        T.InitializeParams(capabilities=T.ClientCapabilities(), root_uri=ROOT.as_uri())
    )
    yield
    await lsp_client.shutdown_session()


async def _open(client: LanguageClient, path: Path, text: str, version: int = 1) -> list:
    uri = path.resolve().as_uri()
    client.text_document_did_open(
        T.DidOpenTextDocumentParams(
            text_document=T.TextDocumentItem(
                uri=uri, language_id="relbeh", version=version, text=text
            )
        )
    )
    await client.wait_for_notification(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    return list(client.diagnostics[uri])


async def _change(client: LanguageClient, path: Path, text: str, version: int) -> list:
    uri = path.resolve().as_uri()
    client.text_document_did_change(
        T.DidChangeTextDocumentParams(
            text_document=T.VersionedTextDocumentIdentifier(uri=uri, version=version),
            content_changes=[T.TextDocumentContentChangeWholeDocument(text=text)],
        )
    )
    await client.wait_for_notification(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    return list(client.diagnostics[uri])


def _pos(text: str, needle: str, offset: int = 0) -> T.Position:
    i = text.index(needle) + offset
    line = text.count("\n", 0, i)
    return T.Position(line=line, character=i - (text.rfind("\n", 0, i) + 1))


async def test_diagnostics_as_you_type_match_validate(client, tmp_path):
    path = tmp_path / "typo.rb"
    bad = PASS.replace("has_ball and on_own_half", "has_bal and on_own_half")
    path.write_text(bad, encoding="utf-8")
    got = await _open(client, path, PASS)
    assert got == []
    got = await _change(client, path, bad, 2)
    done = subprocess.run(
        [sys.executable, "-m", "relbeh_cli", "validate", str(path), "--output-format", "json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    want = json.loads(done.stdout)["diagnostics"]
    assert want, done.stdout
    assert [
        (
            d.code,
            d.range.start.line + 1,
            d.range.start.character + 1,
            d.range.end.line + 1,
            d.range.end.character + 1,
        )
        for d in got
    ] == [(w["code"], w["line"], w["column"], w["end_line"], w["end_column"]) for w in want]
    assert "did you mean 'has_ball'?" in got[0].message
    assert got[0].severity == T.DiagnosticSeverity.Error and got[0].source == "relbeh"
    # the did-you-mean as a code action, which fixes the file
    actions = await client.text_document_code_action_async(
        T.CodeActionParams(
            text_document=T.TextDocumentIdentifier(uri=path.resolve().as_uri()),
            range=got[0].range,
            context=T.CodeActionContext(diagnostics=got),
        )
    )
    assert [a.title for a in actions] == ["Replace with 'has_ball'"]
    (edit,) = actions[0].edit.changes[path.resolve().as_uri()]
    lines = bad.split("\n")
    ln = lines[edit.range.start.line]
    lines[edit.range.start.line] = (
        ln[: edit.range.start.character] + edit.new_text + ln[edit.range.end.character :]
    )
    assert "\n".join(lines) == PASS
    assert await _change(client, path, PASS, 3) == []


async def test_hover_gives_docs_defaults_and_units(client, tmp_path):
    path = tmp_path / "pass.rb"
    await _open(client, path, PASS)
    uri = path.resolve().as_uri()

    async def hover(needle: str, offset: int = 0) -> str:
        h = await client.text_document_hover_async(
            T.HoverParams(
                text_document=T.TextDocumentIdentifier(uri=uri), position=_pos(PASS, needle, offset)
            )
        )
        return h.contents.value

    assert "the robot controls the ball between its springs" in await hover("has_ball and")
    assert "reads `ball.controlled`" in await hover("has_ball and")
    text = await hover("aimAndPass(pass_target)")
    assert "primitive aimAndPass(target: point)" in text
    text = await hover("contact.timeout", 3)
    assert "default 1.5s" in text and "in s" in text
    assert "a count" in await hover("repeat.max")
    assert "commitment state of `pass`, after preparing" in await hover("intercept after")
    assert "a commitment role of `pass`" in await hover("initiator kicker", 11)


async def test_completion_offers_states_roles_and_vocabulary(client, tmp_path):
    path = tmp_path / "pass.rb"
    await _open(client, path, PASS)
    got = await client.text_document_completion_async(
        T.CompletionParams(
            text_document=T.TextDocumentIdentifier(uri=path.resolve().as_uri()),
            position=_pos(PASS, "preparing when me"),
        )
    )
    kinds = {i.label: i.kind for i in got.items}
    assert kinds["preparing"] == kinds["done"] == T.CompletionItemKind.EnumMember
    assert kinds["kicker"] == T.CompletionItemKind.Field
    assert kinds["has_ball"] == T.CompletionItemKind.Function
    assert kinds["aimAndPass"] == T.CompletionItemKind.Method
    assert kinds["pass_target"] == T.CompletionItemKind.Variable
    assert kinds["ball_distance"] == T.CompletionItemKind.Property
    assert "contact.repeat" in kinds and "succeeded" in kinds


async def test_definition_across_import_and_extends(client, tmp_path):
    base = tmp_path / "base.rb"
    base.write_text(PASS, encoding="utf-8")
    child_text = (
        'import "base.rb"\n\nbehaviour quick extends pass {\n'
        "  switch {\n    preparing when me == kicker and has_ball\n  }\n}\n"
    )
    child = tmp_path / "child.rb"
    child.write_text(child_text, encoding="utf-8")
    assert await _open(client, child, child_text) == []
    uri = child.resolve().as_uri()

    async def where(needle: str, offset: int = 0) -> tuple[str, int, int]:
        loc = await client.text_document_definition_async(
            T.DefinitionParams(
                text_document=T.TextDocumentIdentifier(uri=uri),
                position=_pos(child_text, needle, offset),
            )
        )
        return loc.uri, loc.range.start.line, loc.range.start.character

    base_uri = base.resolve().as_uri()
    assert await where("pass {") == (base_uri, *_tuple(_pos(PASS, "pass {")))
    assert await where("preparing when") == (base_uri, *_tuple(_pos(PASS, "preparing after")))
    assert await where("kicker and") == (base_uri, *_tuple(_pos(PASS, "kicker, receiver")))
    assert (await where('"base.rb"', 2))[0] == base_uri
    uri_b, line, _ = await where("has_ball")
    assert uri_b.endswith("vocabularies/soccer.rb")
    soccer = Path(uri_b[len("file://") :]).read_text(encoding="utf-8").split("\n")
    assert "predicate has_ball" in soccer[line]


def _tuple(p: T.Position) -> tuple[int, int]:
    return p.line, p.character


async def test_formatting_is_fmt(client, tmp_path):
    messy = PASS.replace("  roles kicker, receiver", "roles   kicker,receiver")
    path = tmp_path / "messy.rb"
    await _open(client, path, messy)
    edits = await client.text_document_formatting_async(
        T.DocumentFormattingParams(
            text_document=T.TextDocumentIdentifier(uri=path.resolve().as_uri()),
            options=T.FormattingOptions(tab_size=2, insert_spaces=True),
        )
    )
    assert len(edits) == 1 and edits[0].new_text == PASS
    assert edits[0].range.start == T.Position(line=0, character=0)
    # a file that does not parse is left alone
    await _change(client, path, PASS.replace("behaviour pass {", "behaviour pass"), 2)
    edits = await client.text_document_formatting_async(
        T.DocumentFormattingParams(
            text_document=T.TextDocumentIdentifier(uri=path.resolve().as_uri()),
            options=T.FormattingOptions(tab_size=2, insert_spaces=True),
        )
    )
    assert not edits
