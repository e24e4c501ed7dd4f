"""`charli lsp` end to end: pytest-lsp starts it as a subprocess and talks to it as a real client over stdio."""

import sys

import pytest
import pytest_lsp
from lsprotocol import types as T
from pytest_lsp import ClientServerConfig, LanguageClient

pytestmark = pytest.mark.asyncio

URI = "file:///tmp/reference-lsp/scene.charli"

SCRIPT = """var spin = 30;

// a post, as tall as it is told
def post(h)
    cube(1) scale(0.2, h, 0.2) translatey(h / 2) rotatey(spin);
end;

def row(n)
    for i = 1 to n
        post(i) translatex(i);
    end;
end;

row(3);
sphere(1) translatey({ 0 at 0 sec ease 2 at 1 sec });
spin = spin + 1;
"""


@pytest_lsp.fixture(config=ClientServerConfig(server_command=[sys.executable, "-m", "charli.cli", "lsp"]))
async def client(lsp_client: LanguageClient):
    await lsp_client.initialize_session(T.InitializeParams(
        capabilities=T.ClientCapabilities(), root_uri="file:///tmp/reference-lsp"))
    yield
    await lsp_client.shutdown_session()


def at(text: str, needle: str, shift: int = 0, nth: int = 0) -> T.Position:
    i = -1
    for _ in range(nth + 1):
        i = text.index(needle, i + 1)
    i += shift
    line = text.count("\n", 0, i)
    return T.Position(line, i - (text.rfind("\n", 0, i) + 1))


async def open_doc(client, text=SCRIPT, uri=URI):
    client.text_document_did_open(T.DidOpenTextDocumentParams(T.TextDocumentItem(uri=uri, language_id="charli", version=1, text=text)))
    await client.wait_for_notification(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    return client.diagnostics[uri]


async def test_diagnostics_as_you_type_with_ranges(client: LanguageClient):
    assert list(await open_doc(client)) == []
    pos = at(SCRIPT, "cube(1)")
    client.text_document_did_change(T.DidChangeTextDocumentParams(
        text_document=T.VersionedTextDocumentIdentifier(uri=URI, version=2),
        content_changes=[T.TextDocumentContentChangePartial(range=T.Range(pos, T.Position(pos.line, pos.character + 4)), text="cub")]))
    await client.wait_for_notification(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    d, = client.diagnostics[URI]
    assert d.message.startswith("unknown model or primitive `cub`") and "did you mean `cube`?" in d.message
    assert d.range == T.Range(pos, T.Position(pos.line, pos.character + 3))
    client.text_document_did_change(T.DidChangeTextDocumentParams(
        text_document=T.VersionedTextDocumentIdentifier(uri=URI, version=3),
        content_changes=[T.TextDocumentContentChangePartial(range=T.Range(pos, T.Position(pos.line, pos.character + 3)), text="cube")]))
    await client.wait_for_notification(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    assert list(client.diagnostics[URI]) == []


async def test_hover_shows_reference_entries_and_definitions(client: LanguageClient):
    await open_doc(client)
    h = await client.text_document_hover_async(T.HoverParams(text_document=T.TextDocumentIdentifier(uri=URI), position=at(SCRIPT, "cube(1)")))
    assert "`cube(size=1)`" in h.contents.value and "A cube centred on the origin" in h.contents.value
    h = await client.text_document_hover_async(T.HoverParams(text_document=T.TextDocumentIdentifier(uri=URI), position=at(SCRIPT, "post(i)")))
    assert "def post(h)" in h.contents.value and "a post, as tall as it is told" in h.contents.value
    h = await client.text_document_hover_async(T.HoverParams(text_document=T.TextDocumentIdentifier(uri=URI), position=at(SCRIPT, "ease")))
    assert "Slow in and slow out" in h.contents.value


async def test_definition_and_references(client: LanguageClient):
    await open_doc(client)
    loc = await client.text_document_definition_async(T.DefinitionParams(
        text_document=T.TextDocumentIdentifier(uri=URI), position=at(SCRIPT, "post(i)")))
    start = at(SCRIPT, "post(h)")
    assert loc.range == T.Range(start, T.Position(start.line, start.character + 4))
    refs = await client.text_document_references_async(T.ReferenceParams(
        text_document=T.TextDocumentIdentifier(uri=URI), position=at(SCRIPT, "spin", nth=1), context=T.ReferenceContext(include_declaration=True)))
    assert sorted((r.range.start.line, r.range.start.character) for r in refs) == sorted(
        (p.line, p.character) for p in (at(SCRIPT, "spin", nth=k) for k in range(4)))


async def test_rename_a_definition_and_a_variable(client: LanguageClient):
    await open_doc(client)
    edit = await client.text_document_rename_async(T.RenameParams(
        text_document=T.TextDocumentIdentifier(uri=URI), position=at(SCRIPT, "row(3)"), new_name="fence"))
    assert len(edit.changes[URI]) == 2 and all(e.new_text == "fence" for e in edit.changes[URI])
    edit = await client.text_document_rename_async(T.RenameParams(
        text_document=T.TextDocumentIdentifier(uri=URI), position=at(SCRIPT, "i)"), new_name="k"))
    assert len(edit.changes[URI]) == 3  # the for's variable, post(i) and translatex(i)


async def test_document_symbols_are_the_outline(client: LanguageClient):
    await open_doc(client)
    symbols = await client.text_document_document_symbol_async(T.DocumentSymbolParams(text_document=T.TextDocumentIdentifier(uri=URI)))
    assert [(s.name, s.kind) for s in symbols] == [("spin", T.SymbolKind.Variable), ("post", T.SymbolKind.Class),
                                                   ("row", T.SymbolKind.Class)]


async def test_completion_of_names_types_and_interpolation_functions(client: LanguageClient):
    text = SCRIPT + "ro\n"
    await open_doc(client, text)
    pos = T.Position(text.count("\n") - 1, 2)
    items = await client.text_document_completion_async(T.CompletionParams(text_document=T.TextDocumentIdentifier(uri=URI), position=pos))
    labels = {i.label: i for i in items.items}
    assert {"row", "post", "spin", "rotatey", "cube", "sin"} <= set(labels)
    assert labels["row"].insert_text == "row(${1:n})" and labels["cube"].detail == "cube(size=1)"
    cue = text.index("0 sec ease") + len("0 sec ")
    items = await client.text_document_completion_async(T.CompletionParams(
        text_document=T.TextDocumentIdentifier(uri=URI), position=at(text, "0 sec ease", len("0 sec "))))
    assert {i.label for i in items.items} == {"linear", "step", "ease", "easein", "easeout", "spline", "tcb",
                                              "bezier", "noise"}
    assert cue > 0


async def test_formatting_is_charli_fmt(client: LanguageClient):
    text = "def  a  sphere; end;\ncube(1)   translatex( 2 );\n"
    await open_doc(client, text)
    edits = await client.text_document_formatting_async(T.DocumentFormattingParams(
        text_document=T.TextDocumentIdentifier(uri=URI), options=T.FormattingOptions(tab_size=4, insert_spaces=True)))
    from charli.kernel.registry import Registry
    from charli.lang.load import read_description
    from charli.lang.writer import write
    assert edits[0].new_text == write(read_description(text, "<string>", Registry.default()))


async def test_semantic_tokens(client: LanguageClient):
    await open_doc(client)
    result = await client.text_document_semantic_tokens_full_async(T.SemanticTokensParams(text_document=T.TextDocumentIdentifier(uri=URI)))
    legend = client.capabilities  # the server's legend came with its capabilities
    data = result.data
    assert len(data) % 5 == 0
    tokens, line, char = [], 0, 0
    for i in range(0, len(data), 5):
        dl, dc, length, kind, mods = data[i:i + 5]
        line, char = line + dl, (char + dc if dl == 0 else dc)
        tokens.append((line, char, length, kind, mods))
    lines = SCRIPT.split("\n")
    words = {lines[t[0]][t[1]:t[1] + t[2]]: t[3] for t in tokens}
    from charli.lsp.analysis import TOKEN_TYPES
    assert TOKEN_TYPES[words["def"]] == "keyword" and TOKEN_TYPES[words["cube"]] == "type"
    assert TOKEN_TYPES[words["post"]] == "class" and TOKEN_TYPES[words["// a post, as tall as it is told"]] == "comment"
    assert TOKEN_TYPES[words["ease"]] == "enumMember" and legend is not None


async def test_definition_and_references_across_an_include(client: LanguageClient, tmp_path):
    """A name read from an included file goes to its declaration in that file; its references are
    that declaration and the uses in the document."""
    lib = "// a library\nvar height = 2;\ndef tower(n)\n    cube(1) scale(1, n, 1);\nend;\n"
    (tmp_path / "lib.charli").write_text(lib)
    main = 'include "lib.charli";\ntower(height) translatex(1);\ntower(3);\n'
    uri = (tmp_path / "main.charli").as_uri()
    lib_uri = (tmp_path / "lib.charli").resolve().as_uri()
    await open_doc(client, main, uri)
    loc = await client.text_document_definition_async(T.DefinitionParams(
        text_document=T.TextDocumentIdentifier(uri=uri), position=at(main, "tower", nth=1)))
    start = at(lib, "tower")
    assert loc.uri == lib_uri and loc.range == T.Range(start, T.Position(start.line, start.character + 5))
    loc = await client.text_document_definition_async(T.DefinitionParams(
        text_document=T.TextDocumentIdentifier(uri=uri), position=at(main, "height")))
    start = at(lib, "height")
    assert loc.uri == lib_uri and loc.range.start == start
    refs = await client.text_document_references_async(T.ReferenceParams(
        text_document=T.TextDocumentIdentifier(uri=uri), position=at(main, "tower"),
        context=T.ReferenceContext(include_declaration=True)))
    assert sorted((r.uri, r.range.start.line, r.range.start.character) for r in refs) == sorted(
        [(lib_uri, at(lib, "tower").line, at(lib, "tower").character)]
        + [(uri, p.line, p.character) for p in (at(main, "tower", nth=k) for k in range(2))])
    assert await client.text_document_prepare_rename_async(T.PrepareRenameParams(
        text_document=T.TextDocumentIdentifier(uri=uri), position=at(main, "tower"))) is None
