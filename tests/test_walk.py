"""Seeds from atlas points for other scenarios (solver/walk.py, solver.guess.transfer): an optimum moved to a
scenario keeps its inner shape and takes that scenario's fixed ends; the walk's waypoints lie between the two
scenarios, at most a stride apart, with the target's other fields."""

from __future__ import annotations

import numpy as np
import pytest

from solver import atlas, walk
from solver.conditions import shared_conditions
from solver.guess import STARTS, guess
from solver.problem import VariableViews
from solver.scenario import Scenario
from solver.strategy import CONTACT_WIDTHS_M

EPS = CONTACT_WIDTHS_M[-1]
N = 30


def _optimum_like(sc: Scenario) -> np.ndarray:
    # a guess stands in for an optimum: transfer works on any point of the grid
    return guess(shared_conditions(sc, EPS), STARTS["hold35"], EPS)


def test_a_point_moved_to_its_own_scenario_is_unchanged():
    sc = Scenario(num_nodes=N)
    w = _optimum_like(sc)
    seed = walk.Seed(w, np.zeros(1), np.zeros(1), 0.4)
    assert np.array_equal(walk.moved(seed, sc, sc).w, w)


def test_a_moved_point_takes_the_targets_fixed_ends():
    source = Scenario(num_nodes=N)
    target = Scenario(num_nodes=N, seat_height_pct=130, shank_angle_deg=20, trunk_flexion_deg=25, duration_s=2.5)
    w = _optimum_like(source) + 0.01  # not a guess: the difference must be carried, not the guess returned
    moved = walk.moved(walk.Seed(w, np.zeros(1), np.zeros(1), 0.35), source, target).w  # hold35's share
    views = VariableViews(N)
    r_w, u_w = views.split(w)
    r_m, u_m = views.split(moved)
    r_t, u_t = views.split(_optimum_like(target))
    # the ends: the target's seated and standing poses and their holding torques (the guess's ends), plus the
    # offset the point had there
    for k in (0, N):
        assert np.allclose(r_m[k], r_t[k] + 0.01)
        assert np.allclose(u_m[k], u_t[k] + 1.0)  # 0.01 of the scaled torque is 1 N m
    # the inside moved too, and kept its offset from the source's guess
    r_src, _ = views.split(_optimum_like(source))
    assert not np.allclose(r_m[N // 2], r_w[N // 2])
    assert np.allclose(r_m - r_t, r_w - r_src)


def test_waypoints_lie_between_the_scenarios_at_most_a_stride_apart():
    source = Scenario(num_nodes=N)
    target = Scenario(num_nodes=N, seat_height_pct=130, duration_s=3.2, knee_effort_weight=15, label="far")
    ways = walk.waypoints(source, target, 0.15)
    chain = [atlas.coordinates(s) for s in [source, *ways, target]]
    d = float(np.linalg.norm(chain[-1] - chain[0]))
    assert len(ways) == int(np.ceil(d / 0.15)) - 1 >= 2
    strides = [float(np.linalg.norm(b - a)) for a, b in zip(chain[:-1], chain[1:], strict=True)]
    assert max(strides) <= 0.15 + 1e-9 and sum(strides) == pytest.approx(d)
    # the target's other fields throughout, and the paper's body stays the paper's body
    assert all(w.label == "far" and w.num_nodes == N and w.body_model == "paper_table1" for w in ways)
    assert walk.waypoints(source, source.with_changes(duration_s=2.05), 0.15) == []


def test_a_de_leva_body_walks_its_mass_and_height():
    source = Scenario(num_nodes=N, body_mass_kg=70, body_height_m=1.75)
    target = Scenario(num_nodes=N, body_mass_kg=100, body_height_m=1.9, duration_s=3)
    ways = walk.waypoints(source, target, 0.05)
    masses = [w.body_mass_kg for w in ways]
    assert masses == sorted(masses) and 70 < masses[0] and masses[-1] < 100


def test_the_nearest_atlas_points_share_the_scenarios_body_model():
    shipped = atlas.shipped()
    if shipped is None:
        pytest.skip("no atlas ships")
    # a de Leva body with the paper subject's mass and height: the paper body's points lie at distance 0, but
    # they are another body
    sc = Scenario(body_mass_kg=67.08, body_height_m=1.75)
    near = shipped.nearest(sc, 3)
    assert near and all(e.scenario.body_model == "de_leva_1996" for _, e in near)
    assert all(e.scenario.body_model == "paper_table1" for _, e in shipped.nearest(Scenario(), 3))
