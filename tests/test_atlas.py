"""The atlas of best-known optima (solver/atlas.py): the shipped file is the one the settings name and matches the
model and the compiled problem; its points are what the builder makes; solves start from it and fall back to the
cold scan when no atlas point carries over."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from solver import atlas
from solver.scenario import Scenario
from solver.version import MODEL_VERSION, SOLVER_SETTINGS

REPO = Path(__file__).resolve().parent.parent
needs_atlas = pytest.mark.skipif(
    SOLVER_SETTINGS["atlas"] is None, reason='no atlas ships yet (SOLVER_SETTINGS["atlas"] is None)'
)


def test_coordinates_map_each_range_onto_the_unit_interval():
    lo = Scenario(duration_s=0.8, seat_height_pct=65, knee_effort_weight=1, knee_strength_pct=20,
                  trunk_flexion_deg=0, shank_angle_deg=-10, body_mass_kg=30, body_height_m=1.2)
    c = atlas.coordinates(lo)
    assert np.allclose(c, 0.0)
    hi = Scenario(duration_s=4.0, seat_height_pct=140, knee_effort_weight=100, knee_strength_pct=100,
                  trunk_flexion_deg=60, shank_angle_deg=30, body_mass_kg=200, body_height_m=2.2,
                  assist_knee_pct=80, assist_hip_pct=80)
    assert np.allclose(atlas.coordinates(hi), 1.0)
    # the log axis: knee effort weight 10 is half way between 1 and 100
    mid = atlas.coordinates(Scenario(knee_effort_weight=10))[[a.field for a in atlas.AXES].index("knee_effort_weight")]
    assert mid == pytest.approx(0.5)
    # a null body is the paper's subject, a null shank angle the variant's own
    assert np.allclose(atlas.coordinates(Scenario()), atlas.coordinates(
        Scenario(body_mass_kg=67.08, body_height_m=1.75, shank_angle_deg=10)))


@needs_atlas
def test_the_shipped_atlas_is_the_one_the_settings_name_and_matches_the_model_and_the_compiled_problem():
    from solver.codegen import source_key
    from solver.solve import COARSE_NODES

    assert atlas.file_version() == SOLVER_SETTINGS["atlas"], (
        "solver/data/atlas.npz is not the atlas solver/version.py names: rebuild it with "
        "`python scripts/build_atlas.py` and set the version it prints")
    shipped = atlas.shipped()
    assert shipped is not None
    meta = shipped.meta
    assert meta["model_version"] == MODEL_VERSION, "the atlas was built for another model version: rebuild it"
    assert meta["coarse_nodes"] == COARSE_NODES
    assert meta["problem_key"] == source_key(COARSE_NODES), (
        "the compiled problem changed since the atlas was built: rebuild it (scripts/build_atlas.py)")
    assert set(shipped.variants) == {"physical", "paper"}
    # the paper's presets are atlas points
    names = {sc.canonical_json() for sc in shipped.scenarios}
    assert Scenario(duration_s=1.3).canonical_json() in names
    assert shipped.w.shape[1] == 12 * (COARSE_NODES + 1)
    # every point carries the seat-off its own line search reached, inside the range that search may visit
    lo, hi = SOLVER_SETTINGS["seat_off_search"]["range"]
    assert np.all((shipped.seat_off_pct >= 100 * lo) & (shipped.seat_off_pct <= 100 * hi))
    assert REPO.joinpath("solver", "data", "atlas.npz").stat().st_size < 8e6


@needs_atlas
@pytest.mark.parametrize("variant", ["physical", "paper"])
def test_a_one_field_change_of_the_default_lies_within_the_radius_of_an_atlas_point(variant):
    """The lines through the default (scripts/build_atlas.py --lines): a form user's or a one-field study's
    scenario starts from the atlas, anywhere along each axis (bodies within the sampled body-mass index)."""
    shipped = atlas.shipped()
    assert shipped is not None
    radius = SOLVER_SETTINGS["atlas_radius"]
    for axis in atlas.AXES:
        for u in np.linspace(0.0, 1.0, 41):
            fields = atlas.one_axis_fields(axis.field, round(axis.from_unit(float(u)), 6))
            if fields is None:
                continue
            sc = Scenario(model_variant=variant, **fields)
            assert shipped.nearest(sc, 1, radius), f"{fields}: no atlas point within {radius}"


@needs_atlas
def test_the_nearest_points_are_of_the_same_variant_and_sorted_by_distance():
    shipped = atlas.shipped()
    assert shipped is not None
    near = shipped.nearest(Scenario(duration_s=1.3, model_variant="paper"), 3)
    assert [e.scenario.model_variant for _, e in near] == ["paper"] * 3
    assert len({e.scenario.canonical_json() for _, e in near}) == 3  # each point once
    assert near[0][0] == 0.0  # a preset is its own nearest point
    assert [d for d, _ in near] == sorted(d for d, _ in near)


@pytest.mark.slow
@needs_atlas
def test_the_builder_reproduces_stored_points_exactly():
    out = subprocess.run([sys.executable, "scripts/build_atlas.py", "--check", "2"], cwd=REPO,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.count("reproduced") == 2


@pytest.mark.slow
@needs_atlas
def test_a_solve_starts_from_the_atlas_and_falls_back_to_the_cold_scan(monkeypatch):
    from solver import solve as solve_module
    from solver.api import solve

    near = Scenario(duration_s=1.32)  # 0.6 % of the duration's range from the 1.3 s preset
    sol = solve(near)
    strategy = sol.to_dict()["solver"]["strategy"]
    assert strategy["path"] == "atlas"
    assert strategy["starts"][0] == "atlas1" and strategy["chosen"]["start"].startswith("atlas")
    assert 1 <= len(strategy["atlas_neighbours"]) <= SOLVER_SETTINGS["atlas_neighbours"]
    assert all(n["distance"] <= SOLVER_SETTINGS["atlas_radius"] for n in strategy["atlas_neighbours"])
    assert sol.to_dict()["solver"]["settings"]["atlas"] == atlas.file_version()
    # far from every atlas point: the nearest points moved to it, and a walk from the nearest one through
    # waypoints, whose runs count in the solve's stages but are not among its starts
    far = solve(Scenario(duration_s=2.9, seat_height_pct=75, trunk_flexion_deg=12, num_nodes=30))
    strategy = far.to_dict()["solver"]["strategy"]
    assert strategy["path"] == "atlas_far"
    assert all(n["distance"] > SOLVER_SETTINGS["atlas_radius"] for n in strategy["atlas_neighbours"])
    assert "atlas1_path" in strategy["starts"] and far.raw.walk
    assert not {run.name for run in far.raw.walk} & set(strategy["starts"])
    walked = {st["start"] for st in far.to_dict()["solver"]["stages"]}
    assert {run.name for run in far.raw.walk} <= walked
    # with no iteration to spare, no atlas point carries over: the cold scan answers, and says so
    monkeypatch.setattr(solve_module, "SEED_MAX_ITER", 1)
    cold = solve(near)
    assert cold.to_dict()["solver"]["strategy"]["path"] == "cold_after_atlas"
    assert cold.raw.chosen.start.startswith("hold")
    assert cold.raw.chosen.objective <= sol.raw.chosen.objective * 1.03
    json.dumps(cold.to_dict(), allow_nan=False)


@pytest.mark.slow
@needs_atlas
def test_an_atlas_solve_begins_its_seat_off_walk_at_the_points_own_seat_off(monkeypatch):
    from solver import refine
    from solver.api import solve

    sc = Scenario()  # a preset: its own atlas point is the nearest
    hinted = solve(sc)
    entry = atlas.shipped().nearest(sc, 1)[0][1]
    strategy = hinted.to_dict()["solver"]["strategy"]
    assert strategy["path"] == "atlas"
    assert strategy["seat_off_hint_pct"] == entry.seat_off_pct
    assert hinted.to_dict()["phases"]["seat_off"]["pct"] == pytest.approx(entry.seat_off_pct)
    # the same walk without the hint: it reaches the same optimum, by more probes
    plain_search = refine.seat_off_search
    monkeypatch.setattr(refine, "seat_off_search", lambda cur, sc_, pr, dl, hint=None: plain_search(cur, sc_, pr, dl))
    plain = solve(sc)

    def probes(sol):
        return sum("/so" in run.name for run in sol.raw.starts)

    assert hinted.raw.chosen.objective == pytest.approx(plain.raw.chosen.objective, rel=1e-6)
    assert probes(hinted) < probes(plain)


# A random scenario (bench/optimality.py's seed 15, number 7), 0.51 from its nearest atlas points.
FAR_RISE = {"duration_s": 2.12, "seat_height_pct": 130.3, "knee_effort_weight": 15.42, "trunk_flexion_deg": 10.6,
            "shank_angle_deg": 19.0}


@pytest.mark.slow
@needs_atlas
def test_a_far_scenario_refines_the_walked_basin_that_the_first_refinement_rose_above():
    from solver.api import solve

    sol = solve(Scenario(**FAR_RISE))
    strategy = sol.to_dict()["solver"]["strategy"]
    assert strategy["path"] == "atlas_far"
    objectives = strategy["objectives"]
    # on the coarse grid the direct seed looks best by more than the basin tolerance, so it alone is refined
    assert objectives["atlas1_path"] > objectives["atlas1"] * (1 + SOLVER_SETTINGS["basin_tolerance"])
    # its refinement rose above the walked basin's coarse J: that one is refined too, and it is the lower
    assert objectives["atlas1@100"] > objectives["atlas1_path"]
    assert objectives["atlas1_path@100"] < objectives["atlas1@100"]
    assert strategy["chosen"]["start"] == "atlas1_path"
