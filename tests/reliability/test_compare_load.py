"""No request type starves the others: 40 concurrent compares (seconds of CPU each, in the API process) are all
answered, and /health is answered throughout, in between the compares' answers, because compare figure builds are
bounded in concurrency (app/limits.py). Real uvicorn, worker and redis-server. Outcomes only: how fast /health
answers is bench/compare_load.py's figure (the same measurement), not an assertion here."""

from __future__ import annotations

import pytest

from bench.compare_load import run_compare_load
from tests.support.processes import Procs

pytestmark = pytest.mark.slow
CONCURRENT = 40


def test_forty_concurrent_compares_are_all_answered_and_health_is_answered_in_between(procs: Procs) -> None:
    r = procs.redis()
    procs.worker(r.url, prepare_nodes=100)
    report = run_compare_load(procs.api(r.url, STS_COMPARE_QUEUE_WAIT_S="60"), CONCURRENT)
    print("\n".join(report.lines()))
    assert len(report.codes) == CONCURRENT and set(report.codes) <= {200, 503}, report.codes
    assert 200 in report.codes, "no compare was built"
    assert all(report.retry_after_ok)
    assert report.health_statuses == {200}, report.lines()
    # Starved (all threads taken by figure builds, as before app/limits.py), /health would be answered only after
    # the last compare; bounded, it is answered again and again while they are.
    assert report.probes_in_between >= 3, report.lines()
