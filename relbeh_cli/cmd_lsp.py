"""``relbeh lsp``: the language server for ``.rb`` files, on stdin and stdout.

Editors start it (see ``editors/``); it publishes the same diagnostics as ``relbeh
validate`` as you type and answers hover, completion, go-to-definition, formatting and
did-you-mean code actions. See :mod:`relbeh_cli.lsp`.
"""

from __future__ import annotations

import typer


def lsp() -> None:
    """Run the language server on stdio (for editors)."""
    from relbeh_cli.lsp.server import main

    main()


def register(app: typer.Typer) -> None:
    app.command("lsp")(lsp)
