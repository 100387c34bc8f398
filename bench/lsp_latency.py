"""Benchmark: diagnostics of a 1,000-line file after an edit (issue 15 §5, target 100 ms).

    python bench/lsp_latency.py [--edits N]

Starts ``relbeh lsp`` as editors do (a process on stdio), opens a 1,000-line file (18
behaviours, each the simple pass), then makes N edits, alternately adding and removing
a misspelt predicate in one behaviour, and times each from the ``didChange``
notification sent to the ``publishDiagnostics`` received (the wall time an editor
waits). Prints the median and the worst, and the compile time alone in this process.
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import sys
import tempfile
import time
from pathlib import Path

from lsprotocol import types as T
from pygls.lsp.client import LanguageClient

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def big_file() -> str:
    src = (ROOT / "behaviours" / "pass.rb").read_text(encoding="utf-8")
    return "\n".join(src.replace("behaviour pass", f"behaviour pass{i}") for i in range(18))


async def run(edits: int) -> list[float]:
    client = LanguageClient("relbeh-bench", "1")
    got: asyncio.Queue = asyncio.Queue()

    @client.feature(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    def diagnostics(params: T.PublishDiagnosticsParams) -> None:
        got.put_nowait((time.perf_counter(), params))

    await client.start_io(sys.executable, "-m", "relbeh_cli", "lsp", cwd=str(ROOT))
    await client.initialize_async(T.InitializeParams(capabilities=T.ClientCapabilities()))
    client.initialized(T.InitializedParams())
    text = big_file()
    path = Path(tempfile.mkdtemp(prefix="relbeh-lsp-")) / "big.rb"
    path.write_text(text, encoding="utf-8")
    uri = path.as_uri()
    client.text_document_did_open(
        T.DidOpenTextDocumentParams(
            text_document=T.TextDocumentItem(uri=uri, language_id="relbeh", version=1, text=text)
        )
    )
    await got.get()
    times = []
    marker = "has_ball and on_own_half"
    at = text.index(marker, len(text) // 2)
    for k in range(edits):
        bad = k % 2 == 0
        new = text[:at] + ("has_bal and on_own_half" if bad else marker) + text[at + len(marker) :]
        t0 = time.perf_counter()
        client.text_document_did_change(
            T.DidChangeTextDocumentParams(
                text_document=T.VersionedTextDocumentIdentifier(uri=uri, version=k + 2),
                content_changes=[T.TextDocumentContentChangeWholeDocument(text=new)],
            )
        )
        t1, params = await got.get()
        assert len(params.diagnostics) == (1 if bad else 0), params.diagnostics
        times.append(t1 - t0)
    await client.shutdown_async(None)
    client.exit(None)
    await client.stop()
    return times


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--edits", type=int, default=20)
    args = ap.parse_args()
    from relbeh_cli.lsp.analysis import analyse
    from relbeh_dsl.incremental import ItemParser

    text = big_file()
    analyse(text, "/tmp/big.rb")
    t0 = time.process_time()
    for _ in range(5):
        analyse(text, "/tmp/big.rb")
    compile_ms = (time.process_time() - t0) / 5 * 1000
    parser = ItemParser()
    analyse(text, "/tmp/big.rb", parser)
    at = text.index("has_ball", len(text) // 2)
    edited = text[:at] + "has_bal" + text[at + len("has_ball") :]
    t0 = time.process_time()
    for k in range(10):
        analyse(edited if k % 2 else text, "/tmp/big.rb", parser)
    item_ms = (time.process_time() - t0) / 10 * 1000
    times = asyncio.run(run(args.edits))
    ms = sorted(1000 * t for t in times)
    print(
        f"{len(text.splitlines())} lines; compile alone {compile_ms:.0f} ms CPU, "
        f"{item_ms:.0f} ms CPU when only the edited item is reparsed"
    )
    print(
        f"edit -> diagnostics: median {statistics.median(ms):.0f} ms, worst {ms[-1]:.0f} ms "
        f"over {len(ms)} edits (target 100 ms)"
    )


if __name__ == "__main__":
    main()
