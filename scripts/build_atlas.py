"""Build the atlas of best-known optima: python scripts/build_atlas.py [--points N] [--workers W] [--check K]
[--lines L] [--hints]

Design, per model variant: a scrambled Sobol sequence (fixed seed) over solver.atlas.AXES, the paper's
presets, the range corners (each axis at its low and its high end, the other fields at their defaults), and the
lines through the default (each axis at every 1/L of its range, the other fields at their defaults: a scenario
that changes one field of the default, as a form user or a one-field study does, then lies within the atlas
radius of a point). Each
point is solved at the compare grid by the dense search (solver.solve.solve_raw(dense=True)), and the coarse
optimum of the lineage that won there is stored, with the seat-off its own line search reaches from that stored
optimum (solver.solve.seat_off_of_atlas_point: where an online solve begins its walk). Points whose dense search
fails (no rise exists, or none was found) are left out and counted. Prints the run time and the file's size and
version; `--check K` re-solves K points of the shipped atlas and compares them with what is stored (exact, as
float32); `--hints` recomputes only the stored seat-offs of an existing file (a minute, not the dense search).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import qmc

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from app.presets import EXPERIMENTS  # noqa: E402
from solver import atlas  # noqa: E402
from solver.codegen import source_key  # noqa: E402
from solver.exceptions import SolveFailed  # noqa: E402
from solver.scenario import MODEL_VARIANTS, Scenario  # noqa: E402
from solver.solve import COARSE_NODES, seat_off_of_atlas_point, solve_raw  # noqa: E402
from solver.strategy import StartRun  # noqa: E402
from solver.version import MODEL_VERSION, SOLVER_SETTINGS  # noqa: E402

FORMAT_VERSION = 2  # 2: each point's seat-off (seat_off_pct) is stored
SOBOL_SEED = 20261217
BMI_RANGE = atlas.BMI_RANGE
SIGNIFICANT = 4  # sampled values are rounded to this many significant digits: readable, reproducible scenarios


def _round(x: float) -> float:
    return float(f"{x:.{SIGNIFICANT}g}")


def sobol_points(variant: str, count: int) -> list[Scenario]:
    sampler = qmc.Sobol(d=len(atlas.AXES), scramble=True, seed=SOBOL_SEED)
    out: list[Scenario] = []
    while len(out) < count:
        for u in sampler.random(64):
            fields = {ax.field: _round(ax.from_unit(float(v))) for ax, v in zip(atlas.AXES, u, strict=True)}
            if not BMI_RANGE[0] <= fields["body_mass_kg"] / fields["body_height_m"] ** 2 <= BMI_RANGE[1]:
                continue
            out.append(Scenario(model_variant=variant, **fields))
            if len(out) == count:
                break
    return out


def preset_points(variant: str) -> list[Scenario]:
    seen: dict[str, Scenario] = {}
    for _, field, values, _ in EXPERIMENTS.values():
        for v in values:
            sc = Scenario(model_variant=variant, **{field: v})
            seen.setdefault(sc.canonical_json(), sc)
    return list(seen.values())


def _one_axis(variant: str, field: str, value: float, bmi_filter: bool = True) -> Scenario | None:
    fields = atlas.one_axis_fields(field, value, bmi_filter)
    return None if fields is None else Scenario(model_variant=variant, **fields)


def corner_points(variant: str) -> list[Scenario]:
    return [sc for ax in atlas.AXES for value in ax.bounds if (sc := _one_axis(variant, ax.field, value, False))]


def line_points(variant: str, steps: int) -> list[Scenario]:
    """Each axis at u = 1/steps ... (steps-1)/steps of its range (its ends are the corners), rounded to SIGNIFICANT
    digits: at steps 16 the points lie 0.0625 apart, so every one-field change of the default is within 0.031 of
    one, inside the online radius (SOLVER_SETTINGS["atlas_radius"], 0.05)."""
    return [
        sc
        for ax in atlas.AXES
        for j in range(1, steps)
        if (sc := _one_axis(variant, ax.field, _round(ax.from_unit(j / steps))))
    ]


def design(points_per_variant: int, lines: int) -> list[Scenario]:
    out: dict[str, Scenario] = {}  # a corner or a line point that is a preset (the default itself) is solved once
    for variant in MODEL_VARIANTS:
        for sc in (
            preset_points(variant)
            + corner_points(variant)
            + (line_points(variant, lines) if lines > 1 else [])
            + sobol_points(variant, points_per_variant)
        ):
            out.setdefault(sc.canonical_json(), sc)
    return list(out.values())


def best_coarse_lineage(scenario: Scenario) -> StartRun | None:
    """The coarse optimum whose refinement won the dense search at the compare grid, with that J."""
    try:
        raw = solve_raw(scenario.with_changes(num_nodes=int(SOLVER_SETTINGS["compare_nodes"])), dense=True)  # type: ignore[call-overload]
    except SolveFailed:
        return None
    coarse = next(r for r in raw.starts if r.num_nodes == COARSE_NODES and r.name == raw.chosen.start)
    return StartRun(coarse.name, [], coarse.w, raw.chosen.objective, True, coarse.lam_x, coarse.lam_g,
                    COARSE_NODES)


def as_stored(run: StartRun) -> StartRun:
    """The run as the file holds it (float32): what an online solve starts from, so what s_off is computed from."""
    def f32(a: Any) -> np.ndarray:
        return np.asarray(a, dtype=np.float32).astype(float)

    return StartRun(run.name, [], f32(run.w), run.objective, True, f32(run.lam_x), f32(run.lam_g), run.num_nodes)


def _solve_point(sc_json: str) -> tuple[str, StartRun | None, float | None, float]:
    t0 = time.perf_counter()
    scenario = Scenario.model_validate(json.loads(sc_json))
    run = best_coarse_lineage(scenario)
    seat_off = None if run is None else seat_off_of_atlas_point(scenario, as_stored(run))
    return sc_json, run, seat_off, time.perf_counter() - t0


def _seat_off_of(item: tuple[str, StartRun]) -> float | None:
    sc_json, run = item
    return seat_off_of_atlas_point(Scenario.model_validate(json.loads(sc_json)), run)


def entry_run(entry: atlas.Entry) -> StartRun:
    return StartRun(entry.start, [], entry.w, entry.objective, True, entry.lam_x, entry.lam_g, COARSE_NODES)


def build(points_per_variant: int, lines: int, workers: int, path: Path) -> None:
    scenarios = design(points_per_variant, lines)
    t0 = time.perf_counter()
    entries: list[tuple[Scenario, StartRun]] = []
    seat_off: list[float | None] = []
    failed = 0
    with Pool(workers) as pool:
        for i, (sc_json, run, s_off, dt) in enumerate(
            pool.imap(_solve_point, [s.canonical_json() for s in scenarios])
        ):
            if run is None:
                failed += 1
            else:
                entries.append((Scenario.model_validate(json.loads(sc_json)), run))
                seat_off.append(s_off)
            if i % 20 == 0:
                print(f"{i + 1}/{len(scenarios)} points, {failed} without a rise, last {dt:.1f} s", flush=True)
    wall = time.perf_counter() - t0
    atlas.save(path, _meta(points_per_variant, lines, len(entries), failed), entries, seat_off)
    size = path.stat().st_size
    print(f"atlas: {len(entries)} points ({failed} design points without a rise) in {wall:.0f} s on {workers} "
          f"workers; {size / 1e6:.2f} MB; version {atlas.file_version(path)}")
    print(f'set SOLVER_SETTINGS["atlas"] = "{atlas.file_version(path)}" in solver/version.py')


def _meta(points_per_variant: int, lines: int, points: int, failed: int) -> dict[str, Any]:
    return {
        "format": FORMAT_VERSION,
        "model_version": MODEL_VERSION,
        "coarse_nodes": COARSE_NODES,
        "problem_key": source_key(COARSE_NODES),
        "dense_holds_pct": list(atlas.DENSE_HOLDS_PCT),
        "design": {"sobol_seed": SOBOL_SEED, "points_per_variant": points_per_variant, "lines": lines,
                   "bmi_range": BMI_RANGE, "significant_digits": SIGNIFICANT},
        "axes": [{"field": ax.field, "log": ax.log, "range": list(ax.bounds)} for ax in atlas.AXES],
        "points": points,
        "without_rise": failed,
        "seat_off": "seat_off_pct: the seat-off, % of the movement, its own line search reaches on the compare grid",
    }


def hints(workers: int, path: Path) -> None:
    """Recompute the stored seat-offs of an existing atlas from its stored optima, keeping everything else."""
    old = atlas.read(path)
    t0 = time.perf_counter()
    entries = [(old.scenarios[i], entry_run(old.entry(i))) for i in range(len(old.scenarios))]
    with Pool(workers) as pool:
        seat_off = pool.map(_seat_off_of, [(sc.canonical_json(), run) for sc, run in entries])
    design_meta = old.meta["design"]
    meta = _meta(int(design_meta["points_per_variant"]), int(design_meta.get("lines", 0)), len(entries),
                 int(old.meta["without_rise"]))
    meta["design"] = design_meta
    atlas.save(path, meta, entries, seat_off)
    print(f"atlas: seat-offs of {len(entries)} points ({sum(s is None for s in seat_off)} without) in "
          f"{time.perf_counter() - t0:.0f} s on {workers} workers; {path.stat().st_size / 1e6:.2f} MB; "
          f"version {atlas.file_version(path)}")
    print(f'set SOLVER_SETTINGS["atlas"] = "{atlas.file_version(path)}" in solver/version.py')


def check(count: int, path: Path) -> int:
    """Re-solve `count` stored points (spread over the file) and compare them with the stored ones."""
    shipped = atlas.read(path)
    picks = np.linspace(0, len(shipped.scenarios) - 1, count).round().astype(int)
    bad = 0
    for i in picks:
        entry = shipped.entry(int(i))
        run = best_coarse_lineage(entry.scenario)
        same = run is not None and all(
            np.array_equal(np.asarray(getattr(run, k), dtype=np.float32), getattr(shipped, k)[i])
            for k in ("w", "lam_x", "lam_g")
        )
        # s_off from the stored optimum, as the builder computed it
        same = same and seat_off_of_atlas_point(entry.scenario, entry_run(entry)) == entry.seat_off_pct
        print(f"point {i}: {'reproduced' if same else 'DIFFERS'} ({entry.start}, J {entry.objective:.1f}, "
              f"seat-off {entry.seat_off_pct} %)")
        bad += not same
    return 1 if bad else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    # the defaults are the shipped atlas' design
    ap.add_argument("--points", type=int, default=32, help="Sobol points per model variant (default 32)")
    ap.add_argument("--lines", type=int, default=16,
                    help="points per axis line through the default: every 1/L of the range (default 16; 0: none)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--output", type=Path, default=atlas.ATLAS_PATH)
    ap.add_argument("--check", type=int, default=0, help="re-solve this many stored points instead of building")
    ap.add_argument("--hints", action="store_true",
                    help="recompute only the stored seat-offs of the file (from its stored optima)")
    args = ap.parse_args()
    if args.check:
        return check(args.check, args.output)
    if args.hints:
        hints(args.workers, args.output)
        return 0
    build(args.points, args.lines, args.workers, args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
