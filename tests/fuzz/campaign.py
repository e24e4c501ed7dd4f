"""A fuzz campaign: hypothesis draws the cases (`generate.cases`), a `harness.Pool` runs them.

Cases are drawn in rounds of `ROUND` (each round its own hypothesis run, seeded from the campaign's
seed and the round's number), so that what hypothesis keeps of the cases it drew stays bounded in a
campaign of a hundred thousand.
"""

from __future__ import annotations

from hypothesis import HealthCheck, Phase, given, seed as with_seed, settings

from generate import cases
from harness import Pool, Report

ROUND = 1000


def campaign(n: int, workers: int = 2, seed: int = 0, progress=None, stop=None) -> Report:
    """Run `n` cases; `progress(report)` is called after each round, and the campaign ends early,
    after a round, once `stop()` says so (a deadline)."""
    pool = Pool(workers)
    try:
        done = 0
        round_no = 0
        while done < n and not (stop is not None and stop()):
            size = min(ROUND, n - done)

            @with_seed(seed * 1_000_003 + round_no)
            @settings(max_examples=size, database=None, phases=[Phase.generate], deadline=None,
                      suppress_health_check=list(HealthCheck), derandomize=False)
            @given(cases())
            def feed(text):
                pool.submit(text)

            before = pool.index
            feed()
            done += pool.index - before or size  # (hypothesis may stop short of `size`: go on)
            round_no += 1
            if progress is not None:
                progress(pool.report)
    finally:
        report = pool.finish()
    return report


def describe(report: Report, limit: int = 10) -> str:
    """The failures as text: for each, its outcome, what went wrong and the case."""
    out = [report.summary()]
    for index, text, result in report.failures[:limit]:
        out.append(f"--- case {index}: {result['outcome']}: {result.get('detail', '')}\n{text[:2000]}")
    return "\n".join(out)
