"""LSP positions count UTF-16 code units: offsets and positions round-trip past non-ASCII text."""

from hypothesis import given, strategies as st

from charli.lsp.positions import Lines


def test_columns_count_utf16_units():
    text = "// é and 𝄞\ncube(1);\n"
    lines = Lines(text)
    assert lines.position(text.index("and")) == (0, 5)       # "// é " is 5 units
    assert lines.position(text.index("\n")) == (0, 11)       # 9 units, and 𝄞 takes two
    assert lines.position(text.index("cube")) == (1, 0)
    assert lines.offset(0, 11) == text.index("\n") and lines.offset(9, 0) == len(text)


@given(st.text(alphabet=st.sampled_from("ab\né𝄞 ;"), max_size=40), st.data())
def test_offsets_round_trip(text, data):
    lines = Lines(text)
    i = data.draw(st.integers(0, len(text)))
    assert lines.offset(*lines.position(i)) == i
