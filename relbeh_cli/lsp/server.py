"""The language server: pygls 2 over stdio, answering from :mod:`.analysis`.

Documents are synchronised in full; each open or change compiles the document at once
(reparsing only the items that changed, :class:`relbeh_dsl.incremental.ItemParser`)
and publishes its diagnostics (the compile result is kept per document for hover,
completion, definition and code actions until the next change).

Columns: the compiler and :mod:`.analysis` count code points; the protocol counts
UTF-16 code units unless client and server agree on another encoding (LSP 3.17
``positionEncoding``: pygls picks the client's first of UTF-8, UTF-16, UTF-32). Every
position is converted at this boundary, in both directions, with the negotiated
encoding and the text of the file it refers to (the open document, or an imported file
read from disk), so a character outside the Basic Multilingual Plane (an emoji in a
``doc`` string) counts two columns for a UTF-16 client and shifts nothing after it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any
from urllib.parse import unquote, urlparse

from lsprotocol import types as T
from pygls.lsp.server import LanguageServer

from relbeh_cli.lsp import analysis as A
from relbeh_dsl.diagnostics import Diagnostic, Severity

_SEVERITY = {
    Severity.ERROR: T.DiagnosticSeverity.Error,
    Severity.WARNING: T.DiagnosticSeverity.Warning,
    Severity.NOTE: T.DiagnosticSeverity.Information,
}


def path_of(uri: str) -> str:
    """The file system path of a ``file:`` URI (other URIs are used as they are)."""
    u = urlparse(uri)
    return unquote(u.path) if u.scheme == "file" else uri


def uri_of(path: str) -> str:
    from pathlib import Path

    try:
        return Path(path).resolve().as_uri()
    except ValueError:
        return path


def lines_of(path: str) -> list[str]:
    """The lines of a file on disk (with their ends), or none if it cannot be read."""
    try:
        return Path(path).read_text(encoding="utf-8").splitlines(keepends=True)
    except (OSError, UnicodeDecodeError, ValueError):
        return []


def _position(codec: Any, lines: Sequence[str], line: int, character: int) -> T.Position:
    """A code-point position as the client counts it (unchanged past the text's end)."""
    line, character = max(0, line), max(0, character)
    if codec is None or line >= len(lines):
        return T.Position(line=line, character=character)
    return codec.position_to_client_units(lines, T.Position(line=line, character=character))


def _range(sp: A.Span, codec: Any = None, lines: Sequence[str] = ()) -> T.Range:
    return T.Range(
        start=_position(codec, lines, sp.line, sp.character),
        end=_position(codec, lines, sp.end_line, sp.end_character),
    )


def to_lsp(d: Diagnostic, path: str, codec: Any = None, lines: Sequence[str] = ()) -> T.Diagnostic:
    """A compiler diagnostic as the protocol's: same code, same span (in the client's
    units, given the document's ``codec`` and ``lines``), notes appended."""
    message = d.message + "".join(f"\n= {n}" for n in d.notes)
    return T.Diagnostic(
        range=_range(A.span_of(d.location, path), codec, lines),
        message=message,
        severity=_SEVERITY.get(d.severity, T.DiagnosticSeverity.Error),
        code=d.code,
        source="relbeh",
    )


class RelbehServer(LanguageServer):
    """The server, with the last compile result of each open document."""

    def __init__(self) -> None:
        super().__init__("relbeh", "0.1.0", text_document_sync_kind=T.TextDocumentSyncKind.Full)
        self.results: dict[str, Any] = {}
        self.parser = A.ItemParser()  # shared by every document: items are keyed by text

    def refresh(self, uri: str) -> None:
        doc = self.workspace.get_text_document(uri)
        path = path_of(uri)
        result = A.analyse(doc.source, path, self.parser)
        self.results[uri] = result
        codec, lines = doc.position_codec, doc.lines
        diags = [to_lsp(d, path, codec, lines) for d in A.document_diagnostics(result, path)]
        self.text_document_publish_diagnostics(
            T.PublishDiagnosticsParams(uri=uri, diagnostics=diags, version=doc.version)
        )

    def result(self, uri: str) -> Any:
        if uri not in self.results:
            self.refresh(uri)
        return self.results[uri]

    def at(self, uri: str, pos: T.Position) -> tuple[str, int, int]:
        """The document's text and a client position as (line, code point)."""
        doc = self.workspace.get_text_document(uri)
        p = doc.position_codec.position_from_client_units(
            doc.lines, T.Position(line=pos.line, character=pos.character)
        )
        return doc.source, p.line, p.character

    def client_range(self, uri: str, sp: A.Span) -> T.Range:
        """A span (code points) of the open document ``uri`` or of a file on disk, in the
        client's units."""
        codec = self.workspace.position_codec
        doc = self.workspace.get_text_document(uri)
        if uri_of(sp.file) == uri or sp.file == path_of(uri):
            return _range(sp, codec, doc.lines)
        return _range(sp, codec, lines_of(sp.file))


def build_server() -> RelbehServer:
    server = RelbehServer()

    @server.feature(T.TEXT_DOCUMENT_DID_OPEN)
    def did_open(ls: RelbehServer, params: T.DidOpenTextDocumentParams) -> None:
        ls.refresh(params.text_document.uri)

    @server.feature(T.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(ls: RelbehServer, params: T.DidChangeTextDocumentParams) -> None:
        ls.refresh(params.text_document.uri)

    @server.feature(T.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(ls: RelbehServer, params: T.DidCloseTextDocumentParams) -> None:
        ls.results.pop(params.text_document.uri, None)
        ls.text_document_publish_diagnostics(
            T.PublishDiagnosticsParams(uri=params.text_document.uri, diagnostics=[])
        )

    @server.feature(T.TEXT_DOCUMENT_HOVER)
    def hover(ls: RelbehServer, params: T.HoverParams) -> T.Hover | None:
        uri = params.text_document.uri
        text, line, character = ls.at(uri, params.position)
        md = A.hover(ls.result(uri), text, line, character)
        if md is None:
            return None
        return T.Hover(contents=T.MarkupContent(kind=T.MarkupKind.Markdown, value=md))

    @server.feature(
        T.TEXT_DOCUMENT_COMPLETION, T.CompletionOptions(trigger_characters=[".", "(", " "])
    )
    def completion(ls: RelbehServer, params: T.CompletionParams) -> T.CompletionList:
        uri = params.text_document.uri
        text, line, character = ls.at(uri, params.position)
        items = [
            T.CompletionItem(label=label, kind=getattr(T.CompletionItemKind, kind), detail=detail)
            for label, kind, detail in A.completions(ls.result(uri), text, line, character)
        ]
        return T.CompletionList(is_incomplete=False, items=items)

    @server.feature(T.TEXT_DOCUMENT_DEFINITION)
    def definition(ls: RelbehServer, params: T.DefinitionParams) -> T.Location | None:
        uri = params.text_document.uri
        text, line, character = ls.at(uri, params.position)
        sp = A.definition(ls.result(uri), text, path_of(uri), line, character)
        if sp is None:
            return None
        return T.Location(uri=uri_of(sp.file), range=ls.client_range(uri, sp))

    @server.feature(T.TEXT_DOCUMENT_FORMATTING)
    def formatting(ls: RelbehServer, params: T.DocumentFormattingParams) -> list[T.TextEdit]:
        doc = ls.workspace.get_text_document(params.text_document.uri)
        new = A.formatted(doc.source, path_of(doc.uri))
        if new is None or new == doc.source:
            return []
        lines = doc.source.split("\n")
        end = _position(doc.position_codec, doc.lines, len(lines) - 1, len(lines[-1]))
        return [
            T.TextEdit(range=T.Range(start=T.Position(line=0, character=0), end=end), new_text=new)
        ]

    @server.feature(
        T.TEXT_DOCUMENT_CODE_ACTION,
        T.CodeActionOptions(code_action_kinds=[T.CodeActionKind.QuickFix]),
    )
    def code_action(ls: RelbehServer, params: T.CodeActionParams) -> list[T.CodeAction]:
        uri = params.text_document.uri
        path = path_of(uri)
        doc = ls.workspace.get_text_document(uri)
        codec, lines = doc.position_codec, doc.lines
        want = params.range
        actions = []
        for title, sp, new_text, d in A.quick_fixes(
            A.document_diagnostics(ls.result(uri), path), path
        ):
            r = _range(sp, codec, lines)
            if r.end.line < want.start.line or r.start.line > want.end.line:
                continue
            actions.append(
                T.CodeAction(
                    title=title,
                    kind=T.CodeActionKind.QuickFix,
                    diagnostics=[to_lsp(d, path, codec, lines)],
                    is_preferred=True,
                    edit=T.WorkspaceEdit(changes={uri: [T.TextEdit(range=r, new_text=new_text)]}),
                )
            )
        return actions

    return server


def main() -> None:
    """Serve on stdin/stdout until the editor says exit."""
    build_server().start_io()
