"""``relbeh lsp`` counts columns as the protocol does: UTF-16 code units by default, or
the encoding the client negotiates (LSP 3.17 ``positionEncoding``), never code points
behind the client's back. A line with characters outside the Basic Multilingual Plane
(two UTF-16 units each) before a diagnostic, a hover and a fix is the test."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import pytest_lsp
from lsprotocol import types as T
from pytest_lsp import ClientServerConfig, LanguageClient

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.asyncio(loop_scope="module")

PASS = (ROOT / "behaviours" / "pass.rb").read_text(encoding="utf-8")
DOC = '  doc "Simple pass between a defender (kicker) and an attacker (receiver), Tables 6.1/6.2"'
# the doc string holds two emoji (U+1F60B, U+1F916: two UTF-16 units each) and the
# initiator (misspelt) follows on the same line
LINE = '  doc "😋 pass 🤖" initiator kickr'
assert DOC in PASS and "\n  initiator kicker\n" in PASS
BAD = PASS.replace(DOC, LINE).replace("\n  initiator kicker\n", "\n")
GOOD = BAD.replace("initiator kickr", "initiator kicker")
ROW = BAD.split("\n").index(LINE)
COL = LINE.index("kickr")  # in code points
UTF16 = COL + 2  # each emoji before it is two UTF-16 code units


def _config() -> ClientServerConfig:
    return ClientServerConfig(server_command=[sys.executable, "-m", "relbeh_cli", "lsp"])


@pytest_lsp.fixture(scope="module", loop_scope="module", config=_config())
async def client(lsp_client: LanguageClient):
    await lsp_client.initialize_session(
        T.InitializeParams(capabilities=T.ClientCapabilities(), root_uri=ROOT.as_uri())
    )
    yield
    await lsp_client.shutdown_session()


async def _open(client: LanguageClient, path: Path, text: str) -> list:
    uri = path.resolve().as_uri()
    client.text_document_did_open(
        T.DidOpenTextDocumentParams(
            text_document=T.TextDocumentItem(uri=uri, language_id="relbeh", version=1, text=text)
        )
    )
    await client.wait_for_notification(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    return list(client.diagnostics[uri])


def _edit(text: str, edit: T.TextEdit) -> str:
    """Apply ``edit`` counting columns in UTF-16 code units, as an editor does."""
    lines = text.split("\n")
    units = lines[edit.range.start.line].encode("utf-16-le")
    s, e = 2 * edit.range.start.character, 2 * edit.range.end.character
    new = units[:s].decode("utf-16-le") + edit.new_text + units[e:].decode("utf-16-le")
    lines[edit.range.start.line] = new
    return "\n".join(lines)


async def test_diagnostic_hover_and_fix_count_utf16_units(client, tmp_path):
    path = tmp_path / "emoji.rb"
    path.write_text(BAD, encoding="utf-8")
    [d] = [d for d in await _open(client, path, BAD) if d.code == "RB191"]
    assert (d.range.start.line, d.range.start.character) == (ROW, UTF16)
    assert d.range.end.character == UTF16 + len("kickr")
    uri = path.resolve().as_uri()
    # the fix, applied in UTF-16 units, gives the right file
    actions = await client.text_document_code_action_async(
        T.CodeActionParams(
            text_document=T.TextDocumentIdentifier(uri=uri),
            range=d.range,
            context=T.CodeActionContext(diagnostics=[d]),
        )
    )
    [fix] = [a for a in actions if a.title == "Replace with 'kicker'"]
    [edit] = fix.edit.changes[uri]
    assert _edit(BAD, edit) == GOOD
    # a position after the emoji is read in UTF-16 units: a hover on the role `kicker`
    good = tmp_path / "emoji_good.rb"
    assert await _open(client, good, GOOD) == []

    async def hover(character: int) -> T.Hover | None:
        return await client.text_document_hover_async(
            T.HoverParams(
                text_document=T.TextDocumentIdentifier(uri=good.resolve().as_uri()),
                position=T.Position(line=ROW, character=character),
            )
        )

    # on its last letter: read as code points, that column would be past the line's end
    assert len(GOOD.split("\n")[ROW]) < UTF16 + 5
    h = await hover(UTF16 + 5)
    assert h is not None and "a commitment role of `pass`" in h.contents.value


@pytest_lsp.fixture(scope="module", loop_scope="module", config=_config())
async def utf32_client(lsp_client: LanguageClient):
    caps = T.ClientCapabilities(
        general=T.GeneralClientCapabilities(position_encodings=[T.PositionEncodingKind.Utf32])
    )
    result = await lsp_client.initialize_session(
        T.InitializeParams(capabilities=caps, root_uri=ROOT.as_uri())
    )
    assert result.capabilities.position_encoding == T.PositionEncodingKind.Utf32
    yield
    await lsp_client.shutdown_session()


async def test_a_client_that_negotiates_utf32_gets_code_points(utf32_client, tmp_path):
    path = tmp_path / "emoji32.rb"
    path.write_text(BAD, encoding="utf-8")
    [d] = [d for d in await _open(utf32_client, path, BAD) if d.code == "RB191"]
    assert (d.range.start.line, d.range.start.character) == (ROW, COL)
