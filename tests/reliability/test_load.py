"""A bounded burst (the small edition of bench/load.py): 200 concurrent submissions of 4 distinct scenarios make
exactly one solve each, nothing is dropped, and cache hits made while the workers are busy are all answered. Outcomes
only: the cache hits' latency (target p99 < 50 ms) is bench/load.py's figure, from the same measurement."""

from __future__ import annotations

import pytest

from bench.load import distinct_scenarios, run_load
from tests.support.processes import Procs

pytestmark = pytest.mark.slow


def test_a_burst_of_200_submissions_makes_one_solve_per_scenario_and_cache_hits_are_answered(
    procs: Procs,
) -> None:
    r = procs.redis()
    for _ in range(2):
        procs.worker(r.url, prepare_nodes=100)
    base = procs.api(r.url)  # rate limit off: the burst stands for many clients
    report = run_load(base, r.client(), distinct_scenarios(4, num_nodes=100), submissions=200, timeout_s=120)
    print("\n".join(report.lines()))
    assert report.statuses == {202: 200}, report.statuses
    assert report.nothing_dropped
    assert report.one_solve_each, report.runs
    # cache hits kept being answered while the workers were busy, none with an error (a count, not a rate: how many
    # fit in the busy window depends on the machine's speed)
    assert len(report.hit_ms) >= 10 and report.hit_errors == 0, report.lines()
