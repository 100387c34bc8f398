"""The language server: pygls 2 over stdio, answering from :mod:`.analysis`.

Documents are synchronised in full; each open or change compiles the document at once
(reparsing only the items that changed, :class:`relbeh_dsl.incremental.ItemParser`)
and publishes its diagnostics (the compile result is kept per document for hover,
completion, definition and code actions until the next change).
"""

from __future__ import annotations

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


def _range(sp: A.Span) -> T.Range:
    return T.Range(
        start=T.Position(line=max(0, sp.line), character=max(0, sp.character)),
        end=T.Position(line=max(0, sp.end_line), character=max(0, sp.end_character)),
    )


def to_lsp(d: Diagnostic, path: str) -> T.Diagnostic:
    """A compiler diagnostic as the protocol's: same code, same span, notes appended."""
    message = d.message + "".join(f"\n= {n}" for n in d.notes)
    return T.Diagnostic(
        range=_range(A.span_of(d.location, path)),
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
        diags = [to_lsp(d, path) for d in A.document_diagnostics(result, path)]
        self.text_document_publish_diagnostics(
            T.PublishDiagnosticsParams(uri=uri, diagnostics=diags, version=doc.version)
        )

    def result(self, uri: str) -> Any:
        if uri not in self.results:
            self.refresh(uri)
        return self.results[uri]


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
        uri, pos = params.text_document.uri, params.position
        text = ls.workspace.get_text_document(uri).source
        md = A.hover(ls.result(uri), text, pos.line, pos.character)
        if md is None:
            return None
        return T.Hover(contents=T.MarkupContent(kind=T.MarkupKind.Markdown, value=md))

    @server.feature(
        T.TEXT_DOCUMENT_COMPLETION, T.CompletionOptions(trigger_characters=[".", "(", " "])
    )
    def completion(ls: RelbehServer, params: T.CompletionParams) -> T.CompletionList:
        uri, pos = params.text_document.uri, params.position
        text = ls.workspace.get_text_document(uri).source
        items = [
            T.CompletionItem(label=label, kind=getattr(T.CompletionItemKind, kind), detail=detail)
            for label, kind, detail in A.completions(ls.result(uri), text, pos.line, pos.character)
        ]
        return T.CompletionList(is_incomplete=False, items=items)

    @server.feature(T.TEXT_DOCUMENT_DEFINITION)
    def definition(ls: RelbehServer, params: T.DefinitionParams) -> T.Location | None:
        uri, pos = params.text_document.uri, params.position
        text = ls.workspace.get_text_document(uri).source
        sp = A.definition(ls.result(uri), text, path_of(uri), pos.line, pos.character)
        if sp is None:
            return None
        return T.Location(uri=uri_of(sp.file), range=_range(sp))

    @server.feature(T.TEXT_DOCUMENT_FORMATTING)
    def formatting(ls: RelbehServer, params: T.DocumentFormattingParams) -> list[T.TextEdit]:
        doc = ls.workspace.get_text_document(params.text_document.uri)
        new = A.formatted(doc.source, path_of(doc.uri))
        if new is None or new == doc.source:
            return []
        lines = doc.source.split("\n")
        end = T.Position(line=len(lines) - 1, character=len(lines[-1]))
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
        want = params.range
        actions = []
        for title, sp, new_text, d in A.quick_fixes(
            A.document_diagnostics(ls.result(uri), path), path
        ):
            r = _range(sp)
            if r.end.line < want.start.line or r.start.line > want.end.line:
                continue
            actions.append(
                T.CodeAction(
                    title=title,
                    kind=T.CodeActionKind.QuickFix,
                    diagnostics=[to_lsp(d, path)],
                    is_preferred=True,
                    edit=T.WorkspaceEdit(changes={uri: [T.TextEdit(range=r, new_text=new_text)]}),
                )
            )
        return actions

    return server


def main() -> None:
    """Serve on stdin/stdout until the editor says exit."""
    build_server().start_io()
