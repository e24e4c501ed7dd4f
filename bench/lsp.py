"""Diagnostics after a one-character change in a 10,000-statement file, through `charli lsp` over stdio.

A real client (pygls's) starts `charli lsp`, opens a generated script of
10,000 top-level statements (definitions, loops, interpolations among them),
then types: each edit changes one character of a statement in the middle of
the file — alternately making an error and undoing it — and the time from
sending the change to receiving its `publishDiagnostics` is measured.
The baseline, in this process, is a full check of the same text (the parse
and resolve of `charli check`), which is what the server would do without
its incremental checker.

    python bench/lsp.py [--statements 10000] [--edits 21]

Prints the median and 90th percentile of the round trips in ms (goal:
median <= 100 ms) and the full check's median, with their ratio.
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import sys
import time

from lsprotocol import types as T
from pygls.lsp.client import LanguageClient

from charli.kernel.registry import Registry
from charli.lsp.checker import check

URI = "file:///tmp/bench-lsp/scene.charli"


def script(statements: int) -> str:
    head = ["var spin = 12;", "control glider = path(2, 1, <-2, 1, 0>, <0, 2, -2>, <2, 1, 0>);",
            "def post(h)", "    cube(1) scale(0.2, h, 0.2) translatey(h / 2) rotatey(spin);", "end;",
            "def row(n)", "    for i = 1 to n post(i) translatex(i); end;", "end;"]
    body = []
    for k in range(statements):
        m = k % 5
        if m == 0:
            body.append(f"post({k % 7 + 1}) translate({k}, {k % 13}, 0) colour(0.5, 0.2, 0.1);")
        elif m == 1:
            body.append(f"row({k % 4 + 1}) translatez({k});")
        elif m == 2:
            body.append(f"sphere(0.5) translatey({{ 0 at 0 sec ease {k % 9} at 2 sec }}) translatex({k});")
        elif m == 3:
            body.append(f"for i = 1 to 2 cube(0.1) translate(i, {k}, glider.x); end;")
        else:
            body.append(f"if (spin > {k % 20}) cone(1, 2) translatex({k}); end;")
    return "\n".join(head + body) + "\n"


async def run(statements: int, edits: int) -> list[float]:
    text = script(statements)
    client = LanguageClient("bench", "1")
    received: asyncio.Queue = asyncio.Queue()

    @client.feature(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    def diagnostics(params: T.PublishDiagnosticsParams) -> None:
        received.put_nowait((time.perf_counter(), params))

    await client.start_io(sys.executable, "-m", "charli.cli", "lsp")
    await client.initialize_async(T.InitializeParams(capabilities=T.ClientCapabilities()))
    client.initialized(T.InitializedParams())
    client.text_document_did_open(T.DidOpenTextDocumentParams(
        T.TextDocumentItem(uri=URI, language_id="charli", version=1, text=text)))
    await received.get()
    lines = text.split("\n")
    line = len(lines) // 2
    while not lines[line].startswith("post("):
        line += 1
    times = []
    for k in range(edits):
        new = "q" if k % 2 == 0 else "p"  # qost(...) is an unknown name; post(...) again is clean
        change = T.TextDocumentContentChangePartial(
            range=T.Range(start=T.Position(line=line, character=0), end=T.Position(line=line, character=1)), text=new)
        sent = time.perf_counter()
        client.text_document_did_change(T.DidChangeTextDocumentParams(
            text_document=T.VersionedTextDocumentIdentifier(uri=URI, version=k + 2), content_changes=[change]))
        got, params = await received.get()
        assert (len(params.diagnostics) == 1) == (new == "q"), params.diagnostics
        times.append(got - sent)
    await client.shutdown_async(None)
    client.exit(None)
    await client.stop()
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--statements", type=int, default=10_000)
    ap.add_argument("--edits", type=int, default=21)
    ap.add_argument("--runs", type=int, default=5, help="full checks for the baseline")
    args = ap.parse_args()
    text = script(args.statements)
    reg = Registry.default()
    full = []
    for _ in range(args.runs):
        t = time.perf_counter()
        check(text, "scene.charli", reg)
        full.append(time.perf_counter() - t)
    times = asyncio.run(run(args.statements, args.edits))
    median = statistics.median(times)
    p90 = sorted(times)[int(0.9 * (len(times) - 1))]
    base = statistics.median(full)
    print(f"{args.statements} statements, {len(text) / 1e6:.2f} MB; {len(times)} one-character edits")
    print(f"diagnostics round trip through charli lsp: median {median * 1e3:.1f} ms, p90 {p90 * 1e3:.1f} ms "
          f"(goal: median <= 100 ms)")
    print(f"full check (parse + resolve) in this process: median {base * 1e3:.1f} ms; "
          f"round trip / full check = {median / base:.3f}")


if __name__ == "__main__":
    main()
