"""The seat-off line search (solver/shift.py): the warp moves a seat-off node where it is sent and keeps the
boundary poses; on a long rise where the refined coarse basin kept its coarse seat-off, the search reaches the
lowest ripple that a direct solve of each hold on the fine grid finds (bench/optimality.py found it 0.18 % lower
before the search existed)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from solver.guess import STARTS, start_named
from solver.scenario import Scenario
from solver.shift import warp
from solver.solution import Solution
from solver.solve import solve_raw
from solver.strategy import search


def test_the_warp_sends_a_node_where_asked_and_keeps_the_ends() -> None:
    n, width = 10, 3
    values = np.arange((n + 1) * width, dtype=float).reshape(n + 1, width) ** 1.5
    out = warp(values.ravel(), n, width, 4, 6).reshape(n + 1, width)
    np.testing.assert_allclose(out[6], values[4])  # the state at node 4 now sits at node 6
    np.testing.assert_allclose(out[[0, -1]], values[[0, -1]])
    assert np.all(np.diff(out[:, 0]) > 0)  # a monotone warp of a monotone column stays monotone
    np.testing.assert_allclose(warp(values.ravel(), n, width, 5, 5), values.ravel())


# bench/optimality.py's random scenario 2 (seed 11): refined from the coarse grid, seat-off stayed at 21 %;
# solved directly at 100 nodes from the 15 % hold, the rise leaves the seat at 19 % with J 0.18 % lower.
LONG_RISE = dict(
    duration_s=2.79,
    seat_height_pct=92.7,
    knee_effort_weight=4.63,
    trunk_flexion_deg=19.9,
    shank_angle_deg=1.0,
    model_variant="paper",
)


@pytest.mark.slow
def test_the_answer_is_as_low_as_a_direct_fine_grid_solve_of_each_nearby_hold() -> None:
    sc = Scenario(**LONG_RISE)
    raw = solve_raw(sc)
    direct = []
    for pct in (10, 15, 20):
        start = start_named(pct)
        direct.append(search(sc, None, time.perf_counter() + 120, table={start.name: start}).chosen.objective)
    assert raw.chosen.objective <= min(direct) * (1 + 1e-3), (raw.chosen.objective, direct)
    probes = [r for r in raw.starts if "/so" in r.name]
    assert probes and all(r.num_nodes == sc.num_nodes for r in probes)
    assert "/so" in raw.chosen.name  # the answer is a probe of the search, not the refined coarse basin
    basins = Solution(sc, raw).to_dict()["solver"]["strategy"]["basins"]
    chosen = [b for b in basins if b["chosen"]]
    assert len(chosen) == 1 and chosen[0]["run"] == raw.chosen.name and chosen[0]["start"] == "hold15"
    assert chosen[0]["seat_off_pct"] == float(chosen[0]["run"].split("/so")[1])  # it landed on the node it was sent to


# bench/atlas.py's random scenario (seed 15) whose cold scan on 30 nodes alone ended 16 % above the dense search:
# the 30-node step misranked its basins, and the best one's refinement ran out of its budget.
LONG_HEAVY_RISE = dict(
    duration_s=3.64,
    seat_height_pct=101.6,
    knee_effort_weight=4.98,
    trunk_flexion_deg=1.9,
    shank_angle_deg=4.6,
    model_variant="physical",
    body_mass_kg=77.9,
    body_height_m=1.869,
)


@pytest.mark.slow
def test_a_long_rise_scans_a_second_grid_and_is_as_low_as_the_dense_search() -> None:
    sc = Scenario(**LONG_HEAVY_RISE)
    raw = solve_raw(sc)  # the service's: far atlas seeds joined by the scan on 30 nodes
    cold = solve_raw(sc, starts=list(STARTS))  # the cold strategy: the scan on both coarse grids
    dense = solve_raw(sc, dense=True)
    for answer in (raw, cold):
        assert answer.chosen.objective <= dense.chosen.objective * (1 + 1e-3), (
            answer.path, answer.chosen.objective, dense.chosen.objective)
    assert {r.num_nodes for r in cold.starts} >= {30, 50, 100}  # both coarse grids were scanned


@pytest.mark.slow
def test_the_time_limit_in_a_probe_or_a_second_scan_keeps_the_answer_found(monkeypatch: pytest.MonkeyPatch) -> None:
    import solver.shift as shift
    import solver.solve as solve_mod
    from solver.exceptions import SolveFailed

    sc = Scenario(num_nodes=50)
    raw = solve_raw(sc)
    chosen = raw.chosen

    def out_of_time(*args: object, **kwargs: object) -> None:
        raise SolveFailed("timed_out", "the time limit was reached", solver_status="time limit")

    monkeypatch.setattr(shift, "search", out_of_time)  # narrow fake: every probe meets the deadline
    walked = shift.seat_off_search(raw, sc, None, time.perf_counter() + 60)
    assert walked.chosen is chosen and not any("/so" in r.name for r in walked.starts[len(raw.starts) :])
    monkeypatch.setattr(solve_mod, "search", out_of_time)
    assert solve_mod._scan_on(50, Scenario(duration_s=2.5), None, time.perf_counter() + 60, None) is None
