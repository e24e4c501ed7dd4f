"""Every script of `tests/corpus/` (where the fuzzer's failures are kept, minimised) passes the fuzz
case: load, frames, the incremental update, `to_script()` and a re-load realising alike, within the
time and memory limits, with nothing but CharliErrors on the way."""

from pathlib import Path

from campaign import describe
from harness import Pool

CORPUS = Path(__file__).resolve().parent.parent / "corpus"
SCRIPTS = sorted(CORPUS.glob("*/*.charli"))


def test_every_corpus_script_passes_the_fuzz_case():
    pool = Pool(2)
    for path in SCRIPTS:
        pool.submit(path.read_text(encoding="utf-8"))
    report = pool.finish()
    assert report.cases == len(SCRIPTS) > 40
    assert not report.failures, describe(report)
