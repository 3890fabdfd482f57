"""Seeds from atlas points for a scenario that is not one: each point's optimum moved to the target
(guess.transfer), and, from a far point, a walk to the target through waypoints on the straight line between
their coordinates, each solved warm from the last.

| symbol | meaning                                                                          | unit |
|--------|----------------------------------------------------------------------------------|------|
| c0, c1 | the atlas point's and the target's coordinates (solver/atlas.py)                 | 1    |
| d      | their distance, norm(c1 - c0)                                                    | 1    |
| step   | the longest stride of the walk: m = ceil(d / step) strides, waypoints j/m, j < m  | 1    |
| w, lam | an optimum (primal) and its multipliers (lam_x, lam_g) on the coarse grid         | -    |
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import ValidationError

from solver import atlas
from solver.conditions import shared_conditions
from solver.guess import TRANSFER_HOLD_SHARE, transfer
from solver.ipopt import ProgressFn
from solver.refine import duals_on, primal_on
from solver.scenario import Scenario
from solver.strategy import CONTACT_WIDTHS_M, Seeds, StartRun, search_or_none


@dataclass
class Seed:
    """A primal-dual point on the target's grid, and the seat-off share it is taken to rise at."""

    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    hold_share: float


def at_entry(entry: atlas.Entry, n_atlas: int, n: int) -> tuple[Seed, Scenario]:
    """An atlas point's optimum on an n-node grid (interpolated from the atlas' own), and its scenario there."""
    run = StartRun("atlas", [], entry.w, entry.objective, True, entry.lam_x, entry.lam_g, n_atlas)
    lam_x, lam_g = duals_on(run, n_atlas, n)
    hold = TRANSFER_HOLD_SHARE if entry.seat_off_pct is None else entry.seat_off_pct / 100.0
    return Seed(primal_on(run.w, n_atlas, n), lam_x, lam_g, hold), entry.scenario.with_changes(num_nodes=n)


def moved(seed: Seed, source: Scenario, target: Scenario) -> Seed:
    """The seed, an optimum of source, moved to target (guess.transfer; the multipliers as they are)."""
    eps = CONTACT_WIDTHS_M[-1]
    w = transfer(seed.w, shared_conditions(source, eps), shared_conditions(target, eps), seed.hold_share, eps)
    return Seed(w, seed.lam_x, seed.lam_g, seed.hold_share)


def waypoints(source: Scenario, target: Scenario, step: float) -> list[Scenario]:
    """The scenarios between source and target (both excluded), at most `step` apart in coordinates; the
    target's other fields throughout. Empty when the two are near, or when a waypoint is not a valid scenario."""
    c0, c1 = atlas.coordinates(source), atlas.coordinates(target)
    strides = max(1, math.ceil(float(np.linalg.norm(c1 - c0)) / step))
    # a paper body has no mass or height of its own to move (the filter keeps both ends on the same body model)
    axes = [a for a in atlas.AXES if target.body_model != "paper_table1" or not a.field.startswith("body_")]
    out = []
    for j in range(1, strides):
        c = c0 + (j / strides) * (c1 - c0)
        fields = {}
        for k, axis in enumerate(atlas.AXES):
            if axis in axes:
                lo, hi = axis.bounds
                fields[axis.field] = min(max(axis.from_unit(float(c[k])), lo), hi)
        try:
            out.append(target.with_changes(**fields))
        except ValidationError:
            return []
    return out


def walk(
    seed: Seed,
    source: Scenario,
    target: Scenario,
    step: float,
    budget: int,
    name: str,
    progress: ProgressFn | None,
    deadline: float,
) -> tuple[Seed, list[StartRun]] | None:
    """The seed carried through the waypoints from source to target, each a warm start of the last optimum moved
    to it, within `budget` iterations: the seed for the target (moved to it), and the waypoints' runs; None when
    a waypoint does not converge within its budget."""
    runs: list[StartRun] = []
    at = source
    for j, way in enumerate(waypoints(source, target, step), 1):
        seed = moved(seed, at, way)
        label = f"{name}.{j}"
        seeds = Seeds({label: seed.w}, {label: (seed.lam_x, seed.lam_g)}, budget=budget)
        out = search_or_none(way, progress, deadline, seeds=seeds, activity="starting")
        if out is None:
            return None
        run = out.chosen
        assert run.lam_x is not None and run.lam_g is not None
        runs.append(run)
        seed, at = Seed(run.w, run.lam_x, run.lam_g, seed.hold_share), way
    return moved(seed, at, target), runs
