"""The fuzzer's budgeted slice (issue 15): `CASES` cases, each in a child process with a time and
memory limit; none may raise anything but a CharliError, run over 5 s of CPU, reach 1 GB, or load
without round-tripping. The long campaign is `python bench/fuzz.py --cases 100000`."""

import os

from campaign import campaign, describe

CASES = int(os.environ.get("CHARLI_FUZZ_CASES", "2000"))


def test_a_slice_of_the_fuzz_campaign_finds_nothing():
    report = campaign(CASES, workers=2, seed=15)
    assert report.cases >= CASES * 0.9
    assert not report.failures, describe(report)
    # the mix reaches every path: scripts that realise, and scripts refused
    assert report.counts.get("loaded", 0) > CASES * 0.1 and report.counts.get("rejected", 0) > CASES * 0.1
