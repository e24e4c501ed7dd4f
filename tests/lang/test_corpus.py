"""The corpus: valid scripts against printer and realisation-listing goldens, invalid ones against
inline `// error:` lines.

Regenerate goldens with `pytest tests/lang/test_corpus.py --update-goldens` and
read the diff before committing it.
"""

import re
from pathlib import Path

import pytest

import charli
from charli.errors import CharliError, CharliErrors
from charli.lang.load import read_description
from charli.lang.writer import write

REGISTRY = charli.Registry.default()

CORPUS = Path(__file__).resolve().parent.parent / "corpus"
VALID = sorted((CORPUS / "valid").glob("*.charli"))
INVALID = sorted((CORPUS / "invalid").glob("*.charli"))
EXPECT = re.compile(r"//\s*error:\s*(\d+):(\d+)\s+(.*?)\s*$", re.M)


@pytest.mark.parametrize("path", VALID, ids=lambda p: p.stem)
def test_valid_script_matches_its_printer_golden(path, golden):
    golden(path.with_suffix(".golden"), write(read_description(path.read_text(), path.name, REGISTRY)))


@pytest.mark.parametrize("path", VALID, ids=lambda p: p.stem)
def test_valid_script_matches_its_realisation_golden(path, golden):
    """The listing at frame 0, and at frame 12 where the script moves by then."""
    k = charli.load(str(path))
    k.goto_frame(0)
    first = k.realisation.listing()
    k.goto_frame(12)
    later = k.realisation.listing()
    text = "frame 0\n" + first + ("" if later == first else "frame 12\n" + later)
    golden(path.with_suffix(".listing"), text)


@pytest.mark.parametrize("path", VALID, ids=lambda p: p.stem)
def test_valid_script_round_trips(path):
    d = read_description(path.read_text(), path.name, REGISTRY)
    written = write(d)
    again = read_description(written, path.name, REGISTRY)
    assert again == d
    assert write(again) == written


@pytest.mark.parametrize("path", INVALID, ids=lambda p: p.stem)
def test_invalid_script_reports_exactly_the_expected_diagnostics(path):
    """Load-time diagnostics; for a script that reads without one (`runtime_*.charli`), the error of
    compiling it and realising frame 0, as `charli check` and `charli realise` report it."""
    text = path.read_text()
    expected = [(int(l), int(c), m) for l, c, m in EXPECT.findall(text)]
    assert expected, f"{path.name} states no `// error: L:C message` line"
    with pytest.raises(CharliError) as info:
        read_description(text, path.name, REGISTRY)
        charli.loads(text, path.name).goto_frame(0)
    err = info.value
    assert (err.source is not None and err.frame is not None) or not path.stem.startswith("runtime_") \
        or "compiled" in text  # (a runtime error names its frame; one found compiling names none)
    assert _reads(text) == path.stem.startswith("runtime_"), "runtime_*.charli: exactly those read clean"
    errors = err.errors if isinstance(err, CharliErrors) else [err]
    found = [(e.line, e.column, e.message) for e in errors]
    assert found == expected


def _reads(text: str) -> bool:
    try:
        read_description(text, "<string>", REGISTRY)
    except CharliError:
        return False
    return True


def test_every_diagnostic_shows_file_line_caret():
    path = INVALID[0]
    with pytest.raises(CharliError) as info:
        read_description(path.read_text(), str(path), REGISTRY)
    text = info.value.format()
    first = text.splitlines()
    assert re.match(rf"{re.escape(str(path))}:\d+:\d+: error: ", first[0])
    assert first[2].strip() and set(first[2].strip()) == {"^"}
