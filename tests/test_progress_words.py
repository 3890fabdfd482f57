"""Progress in human terms (worker/progress.py): words from the solver's keys, a fraction that never decreases, and
the generic word while the solver names no activity."""

from __future__ import annotations

from worker import progress as progress_mod
from worker.progress import ProgressWriter, human_text


def test_the_activities_in_words():
    assert human_text({"activity": "compiling", "num_nodes": 150}) == (
        "Compiling the solver for 150 nodes (once per node count)"
    )
    assert human_text({"activity": "searching", "starts": 1, "num_nodes": 30}) == (
        "Finding the rise on a coarse grid (30 nodes)"
    )
    assert (
        human_text({"activity": "starting", "starts": 1, "num_nodes": 30})
        == "Starting from a neighbouring solve"
    )
    assert human_text({"activity": "refining", "num_nodes": 100}) == "Refining the rise at 100 nodes"
    assert human_text({"iteration": 12, "stage": 1, "stages": 6}) == "Solving"  # before Model 2.0's keys
    assert human_text({"activity": "searching"}) == "Solving"  # a key it needs is missing


def test_the_fraction_only_moves_forward(monkeypatch):
    written = []
    monkeypatch.setattr(
        progress_mod.store, "write_progress", lambda conn, sid, report, ttl: written.append(report)
    )
    w = ProgressWriter(None, "x" * 64, interval_s=0.0, clock=iter(range(1000)).__next__)
    for report in (
        {"iteration": 1, "stage": 3, "stages": 6},  # stages done: 2/6
        {"iteration": 2, "stage": 1, "stages": 6},  # a later start back at stage 1: the bar stays
        {"iteration": 3, "activity": "refining", "num_nodes": 100, "fraction": 0.2},
        {"iteration": 4, "activity": "refining", "num_nodes": 100, "fraction": 0.9},
        {"iteration": 5, "fraction": 1.5},
    ):
        w(report)
    fractions = [r["fraction"] for r in written]
    assert fractions == sorted(fractions) and fractions[0] == 2 / 6 and fractions[-1] == 1.0
    assert written[1]["fraction"] == 2 / 6 and written[3]["text"] == "Refining the rise at 100 nodes"
    assert written[0]["iteration"] == 1 and written[0]["stage"] == 3  # the solver's keys stay
