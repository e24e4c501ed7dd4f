"""The language server: LSP requests over stdio in, Charli's diagnostics and knowledge of names out.

Diagnostics are published after every change, from `checker.IncrementalChecker`
(the errors `charli check` reports, kept up to date edit by edit). The other
features read an `analysis.Analysis` of the document's current text, made when
first asked for after a change. Hover on a shipped or plug-in name shows its
entry of the language reference (`charli.reference`).
"""

from __future__ import annotations

import re
from urllib.parse import unquote, urlparse

from lsprotocol import types as T
from pygls.lsp.server import LanguageServer

from ..errors import CharliError
from ..kernel.registry import Registry
from ..lang.lexer import KEYWORDS
from ..lang.writer import write, write_expr
from ..reference import entries, lookup
from ..reference.markdown import entry_markdown
from ..scene import description as D
from . import analysis as A
from .checker import IncrementalChecker
from .positions import Lines

IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _path(uri: str) -> str:
    parsed = urlparse(uri)
    return unquote(parsed.path) if parsed.scheme == "file" else uri


class Document:
    """One open document: its checker (and so its text) and the analysis of its current text."""

    def __init__(self, uri: str, text: str, registry: Registry) -> None:
        self.uri = uri
        self.registry = registry
        self.checker = IncrementalChecker(text, _path(uri), registry)
        self.lines = Lines(text)
        self._analysis: A.Analysis | None = None

    @property
    def text(self) -> str:
        return self.checker.text

    def change(self, changes) -> None:
        for c in changes:
            if getattr(c, "range", None) is None:  # the whole text
                self.checker = IncrementalChecker(c.text, _path(self.uri), self.registry)
            else:
                start = self.lines.offset(c.range.start.line, c.range.start.character)
                end = self.lines.offset(c.range.end.line, c.range.end.character)
                self.checker.replace(start, end, c.text)
            self.lines = Lines(self.checker.text)
        self._analysis = None

    @property
    def analysis(self) -> A.Analysis:
        if self._analysis is None:
            self._analysis = A.analyse(self.text, _path(self.uri), self.registry)
        return self._analysis

    def range(self, start: int, end: int) -> T.Range:
        (l0, c0), (l1, c1) = self.lines.position(start), self.lines.position(end)
        return T.Range(T.Position(l0, c0), T.Position(l1, c1))

    def offset(self, position: T.Position) -> int:
        return self.lines.offset(position.line, position.character)


class CharliLanguageServer(LanguageServer):
    def __init__(self) -> None:
        from importlib.metadata import version  # (the installed distribution's, as `charli --version` reads it)

        super().__init__("charli", version("charli"), text_document_sync_kind=T.TextDocumentSyncKind.Incremental)
        self.registry = Registry.default()
        self.documents: dict[str, Document] = {}
        self._entries = None

    @property
    def entries(self):
        if self._entries is None:
            self._entries = entries(self.registry)
        return self._entries

    def publish(self, doc: Document) -> None:
        out = []
        for d in doc.checker.diagnostics:
            message = d.message + (f"\nhint: {d.hint}" if d.hint else "")
            out.append(T.Diagnostic(doc.range(d.start, d.end), message, severity=T.DiagnosticSeverity.Error,
                                    source="charli", code=d.kind))
        self.text_document_publish_diagnostics(T.PublishDiagnosticsParams(doc.uri, out))


_FEATURES: list[tuple[str, object, object]] = []  # (method, options, handler), filled as this module loads


def _feature(method: str, options=None):
    def register(fn):
        _FEATURES.append((method, options, fn))
        return fn
    return register


def make_server() -> CharliLanguageServer:
    """A new server with every feature of this module registered."""
    ls = CharliLanguageServer()
    for method, options, fn in _FEATURES:
        ls.feature(method, options)(fn)
    return ls


@_feature(T.TEXT_DOCUMENT_DID_OPEN)
def did_open(ls: CharliLanguageServer, params: T.DidOpenTextDocumentParams) -> None:
    doc = Document(params.text_document.uri, params.text_document.text, ls.registry)
    ls.documents[doc.uri] = doc
    ls.publish(doc)


@_feature(T.TEXT_DOCUMENT_DID_CHANGE)
def did_change(ls: CharliLanguageServer, params: T.DidChangeTextDocumentParams) -> None:
    doc = ls.documents.get(params.text_document.uri)
    if doc is None:
        return
    doc.change(params.content_changes)
    ls.publish(doc)


@_feature(T.TEXT_DOCUMENT_DID_CLOSE)
def did_close(ls: CharliLanguageServer, params: T.DidCloseTextDocumentParams) -> None:
    ls.documents.pop(params.text_document.uri, None)
    ls.text_document_publish_diagnostics(T.PublishDiagnosticsParams(params.text_document.uri, []))


def _at(ls: CharliLanguageServer, params) -> tuple[Document | None, A.Use | None]:
    doc = ls.documents.get(params.text_document.uri)
    if doc is None:
        return None, None
    return doc, doc.analysis.use_at(doc.offset(params.position))


# ---------------------------------------------------------------------------------- hover
def _comments(lines: list[str]) -> str:
    out = []
    for c in lines:
        c = c.strip()
        c = c[2:] if c.startswith("//") else c[2:-2] if c.startswith("/*") else c
        out.append(c.strip())
    return "\n".join(out).strip()


def describe(ls: CharliLanguageServer, target) -> str:
    """Markdown for a hover: a reference entry, or what the script declares."""
    if isinstance(target, A.EntryRef):
        found = [e for e in lookup(ls.entries, target.name) if e.category == target.category]
        return entry_markdown(found[0], level=3) if found else f"`{target.name}`"
    t = type(target)
    if t is D.Node:
        head = f"def {target.name}" + (f"({', '.join(p.name for p in target.params)})" if target.params else "")
        doc = _comments(target.comments.leading)
        where = f"model `{target.path}`" + (f", limit `{write_expr(target.limit)}`" if target.limit is not None
                                            else "")
        return f"```charli\n{head}\n```\n\n{where}" + (f"\n\n{doc}" if doc else "")
    if t is D.Parameter:
        return f"parameter `{target.name}` of model `{target.node.path}` (argument {target.index + 1})"
    if t is D.Variable:
        init = f" = {write_expr(target.init)}" if target.init is not None else ""
        doc = _comments(target.comments.leading)
        return f"```charli\nvar {target.name}{init};\n```" + (f"\n\n{doc}" if doc else "")
    if t is D.LoopVar:
        return f"loop variable `{target.name}`: each integer of its `for`'s bounds"
    if t is D.Control:
        args = ", ".join(write_expr(a) for a in target.args)
        found = [e for e in lookup(ls.entries, target.kind_name) if e.category == "controller"]
        more = f"\n\n{found[0].summary} {found[0].notes[0] if found[0].notes else ''}" if found else ""
        return f"```charli\ncontrol {target.name} = {target.kind_name}({args});\n```{more}"
    return ""


@_feature(T.TEXT_DOCUMENT_HOVER)
def hover(ls: CharliLanguageServer, params: T.HoverParams) -> T.Hover | None:
    doc, use = _at(ls, params)
    if use is None:
        return None
    return T.Hover(T.MarkupContent(T.MarkupKind.Markdown, describe(ls, use.target)), doc.range(use.start, use.end))


# ---------------------------------------------------------------------------------- navigation
@_feature(T.TEXT_DOCUMENT_DEFINITION)
def definition(ls: CharliLanguageServer, params: T.DefinitionParams) -> T.Location | None:
    doc, use = _at(ls, params)
    if use is None or isinstance(use.target, A.EntryRef):
        return None
    decl = doc.analysis.declaration(use.target)
    if decl is not None:
        return T.Location(doc.uri, doc.range(decl.start, decl.end))
    return _elsewhere(A.declaration_elsewhere(doc.analysis, use.target))


def _elsewhere(e: A.Elsewhere | None) -> T.Location | None:
    """The location of a declaration in an included file."""
    if e is None:
        return None
    lines = Lines(e.text)
    (l0, c0), (l1, c1) = lines.position(e.start), lines.position(e.end)
    return T.Location(_uri(e.filename), T.Range(T.Position(l0, c0), T.Position(l1, c1)))


def _uri(path: str) -> str:
    """A file path as a file: URI (`charli:` library names as they are)."""
    if path.startswith("charli:") or path.startswith("<"):
        return path
    from pathlib import Path

    return Path(path).resolve().as_uri()


@_feature(T.TEXT_DOCUMENT_REFERENCES)
def references(ls: CharliLanguageServer, params: T.ReferenceParams) -> list[T.Location]:
    doc, use = _at(ls, params)
    if use is None:
        return []
    include = params.context.include_declaration if params.context else True
    found = [T.Location(doc.uri, doc.range(u.start, u.end)) for u in doc.analysis.uses_of(use.target)
             if include or not u.declaration]
    elsewhere = _elsewhere(A.declaration_elsewhere(doc.analysis, use.target)) if include else None
    return ([elsewhere] if elsewhere is not None else []) + found


@_feature(T.TEXT_DOCUMENT_PREPARE_RENAME)
def prepare_rename(ls: CharliLanguageServer, params: T.PrepareRenameParams):
    doc, use = _at(ls, params)
    if use is None or not isinstance(use.target, A.USER):
        return None
    if A.declaration_elsewhere(doc.analysis, use.target) is not None:
        return None  # (declared in an included file: renamed there, with every file that uses it)
    return doc.range(use.start, use.end)


@_feature(T.TEXT_DOCUMENT_RENAME)
def rename(ls: CharliLanguageServer, params: T.RenameParams) -> T.WorkspaceEdit | None:
    doc, use = _at(ls, params)
    if use is None or not isinstance(use.target, A.USER):
        return None
    elsewhere = A.declaration_elsewhere(doc.analysis, use.target)
    if elsewhere is not None:
        raise ValueError(f"`{use.target.name}` is declared in {elsewhere.filename}: rename it there")
    new = params.new_name
    if not IDENTIFIER.match(new) or new in KEYWORDS:
        raise ValueError(f"`{new}` is not a name Charli accepts (letters, digits and _, not a keyword)")
    edits = [T.TextEdit(doc.range(u.start, u.end), new) for u in doc.analysis.uses_of(use.target)]
    return T.WorkspaceEdit(changes={doc.uri: edits})


# ---------------------------------------------------------------------------------- outline
def _symbol(doc: Document, a: A.Analysis, target, kind: T.SymbolKind, start: int, end: int,
            children=None, detail: str = "") -> T.DocumentSymbol | None:
    decl = a.declaration(target)
    if decl is None:
        return None
    return T.DocumentSymbol(target.name, kind, doc.range(start, max(end, decl.end)), doc.range(decl.start, decl.end),
                            detail=detail or None, children=children or None)


def _node_symbols(doc: Document, a: A.Analysis, node: D.Node) -> list[T.DocumentSymbol]:
    out = []
    for v in node.variables:
        s = _symbol(doc, a, v, T.SymbolKind.Variable, v.start, v.end)
        if s:
            out.append(s)
    for c in node.controls:
        s = _symbol(doc, a, c, T.SymbolKind.Event, c.start, c.end, detail=c.kind_name)
        if s:
            out.append(s)
    for child in node.definitions:
        end = a.extents.get(child.start, child.end)
        params = ", ".join(p.name for p in child.params)
        s = _symbol(doc, a, child, T.SymbolKind.Class, child.start, end, _node_symbols(doc, a, child),
                    detail=f"({params})" if params else "")
        if s:
            out.append(s)
    return out


@_feature(T.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
def document_symbols(ls: CharliLanguageServer, params: T.DocumentSymbolParams) -> list[T.DocumentSymbol]:
    doc = ls.documents.get(params.text_document.uri)
    if doc is None or doc.analysis.description is None:
        return []
    return _node_symbols(doc, doc.analysis, doc.analysis.description.root)


# ---------------------------------------------------------------------------------- formatting
@_feature(T.TEXT_DOCUMENT_FORMATTING)
def formatting(ls: CharliLanguageServer, params: T.DocumentFormattingParams) -> list[T.TextEdit] | None:
    doc = ls.documents.get(params.text_document.uri)
    if doc is None or doc.checker.diagnostics or doc.analysis.description is None:
        return None  # as `charli fmt`, a script with errors is not formatted
    try:
        text = write(doc.analysis.description)
    except (CharliError, ValueError):
        return None
    if text == doc.text:
        return []
    return [T.TextEdit(doc.range(0, len(doc.text)), text)]


# ---------------------------------------------------------------------------------- completion
def _snippet(name: str, params) -> str:
    if not params:
        return name
    return name + "(" + ", ".join(f"${{{i + 1}:{p}}}" for i, p in enumerate(params)) + ")"


def _entry_items(ls: CharliLanguageServer, categories) -> list[T.CompletionItem]:
    kinds = {"primitive": T.CompletionItemKind.Class, "transform": T.CompletionItemKind.Function,
             "attribute": T.CompletionItemKind.Property, "operation": T.CompletionItemKind.Method,
             "interpolation": T.CompletionItemKind.EnumMember, "builtin": T.CompletionItemKind.Function,
             "controller": T.CompletionItemKind.Class}
    out = []
    for e in ls.entries:
        if e.category in categories:
            names = [p.name + ("..." if p.variadic else "") for p in e.params if not p.default]
            out.append(T.CompletionItem(e.name, kind=kinds[e.category], detail=e.signature,
                                        documentation=T.MarkupContent(T.MarkupKind.Markdown, e.summary),
                                        insert_text=_snippet(e.name, names),
                                        insert_text_format=T.InsertTextFormat.Snippet))
    return out


def completion_context(a: A.Analysis, offset: int) -> str:
    """What may be written at `offset`: "interpolation" after a cue, "primitive" after `cast to`,
    "controller" in a `control` declaration, else "any"."""
    import bisect

    kinds, starts, texts = a.tokens.kinds, a.tokens.starts, a.tokens.texts
    j = bisect.bisect_left(starts, offset) - 1
    if j >= 0 and kinds[j] == "NAME" and starts[j] + len(texts[j]) >= offset:
        j -= 1  # the word being typed
    prev = kinds[j] if j >= 0 else ""
    if prev == "sec" or (j >= 2 and kinds[j - 1] == "frame" and kinds[j - 2] == "at"):
        return "interpolation"
    if prev == "to" and j >= 1 and kinds[j - 1] == "cast":
        return "primitive"
    if prev == "=" and j >= 2 and kinds[j - 2] == "control":
        return "controller"
    return "any"


@_feature(T.TEXT_DOCUMENT_COMPLETION, T.CompletionOptions(trigger_characters=[" ", "."]))
def completion(ls: CharliLanguageServer, params: T.CompletionParams) -> T.CompletionList:
    doc = ls.documents.get(params.text_document.uri)
    if doc is None:
        return T.CompletionList(False, [])
    a = doc.analysis
    offset = doc.offset(params.position)
    context = completion_context(a, offset)
    if context != "any":
        return T.CompletionList(False, _entry_items(ls, (context,)))
    items = []
    for name, binding in A.visible_names(a, offset):
        kind = type(binding)
        if kind is D.Node:
            items.append(T.CompletionItem(name, kind=T.CompletionItemKind.Module, detail=f"model {binding.path}",
                                          insert_text=_snippet(name, [p.name for p in binding.params]),
                                          insert_text_format=T.InsertTextFormat.Snippet))
        else:
            ck = T.CompletionItemKind.Event if kind is D.Control else T.CompletionItemKind.Variable
            items.append(T.CompletionItem(name, kind=ck, detail=A.KIND.get(kind, "")))
    items += _entry_items(ls, ("primitive", "transform", "attribute", "operation", "builtin"))
    items += [T.CompletionItem(k, kind=T.CompletionItemKind.Keyword) for k in sorted(KEYWORDS)]
    return T.CompletionList(False, items)


# ---------------------------------------------------------------------------------- semantic tokens
LEGEND = T.SemanticTokensLegend(token_types=list(A.TOKEN_TYPES), token_modifiers=list(A.TOKEN_MODIFIERS))


def encode_tokens(doc: Document, tokens) -> list[int]:
    """The protocol's relative encoding; a token over several lines (a comment) is one per line."""
    data: list[int] = []
    last_line = last_char = 0
    types = {t: i for i, t in enumerate(A.TOKEN_TYPES)}
    mods = {m: 1 << i for i, m in enumerate(A.TOKEN_MODIFIERS)}
    text = doc.text
    for start, end, kind, modifiers in tokens:
        bits = sum(mods[m] for m in modifiers)
        pos = start
        while pos < end:
            nl = text.find("\n", pos, end)
            stop = end if nl < 0 else nl
            line, char = doc.lines.position(pos)
            _, stop_char = doc.lines.position(stop)
            if stop_char > char:
                data += [line - last_line, char - last_char if line == last_line else char, stop_char - char,
                         types[kind], bits]
                last_line, last_char = line, char
            pos = stop + 1
    return data


@_feature(T.TEXT_DOCUMENT_SEMANTIC_TOKENS_FULL, LEGEND)
def semantic_tokens(ls: CharliLanguageServer, params: T.SemanticTokensParams) -> T.SemanticTokens:
    doc = ls.documents.get(params.text_document.uri)
    if doc is None:
        return T.SemanticTokens(data=[])
    return T.SemanticTokens(data=encode_tokens(doc, A.semantic_tokens(doc.analysis)))


def main() -> None:
    """Serve over standard input and output until the client exits."""
    make_server().start_io()
