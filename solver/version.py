"""Versions that enter every cache key: change MODEL_VERSION whenever the numbers a scenario gives may
change."""

MODEL_VERSION = "2.0.0"

# Solver settings that change results; they are hashed with the scenario, and solver/ reads them from here (the
# one source): solve.py takes its tolerance, grids and basin tolerance, guess.py its scan of starts.
SOLVER_SETTINGS: dict[str, object] = {
    "transcription": "dmoc-midpoint",
    "contact_widths_m": [0.004, 0.0005],
    # the seat-off scan: each start holds the thighs on the seat for this % of the movement, then rises; tried in
    # this order (middle out, so that a good optimum is known early and worse basins are dropped on the way)
    "start_holds_pct": [35, 45, 25, 55, 15, 5],
    "coarse_nodes": 30,
    # a rise longer than this has its cold scan run on a second coarse grid as well, each grid's basins refined
    # and walked, the lower answer kept (each grid alone misranked the basins of some long rises: docs/decisions.md)
    "long_rise": {"above_duration_s": 1.8, "second_coarse_nodes": 50},
    "compare_nodes": 100,
    # distinct coarse basins within this share of the best are refined and compared on the compare grid
    "basin_tolerance": 0.03,
    "refinement": "warm-started, multipliers interpolated per node and scaled by the step ratio",
    "tol": 1e-6,
    # the seat-off line search on the compare grid (solver/shift.py): the chosen optimum warped to other seat-off
    # nodes within this share of the movement, each probe within max_iter IPOPT iterations, at most max_probes
    "seat_off_search": {"range": [0.02, 0.8], "max_iter": 60, "max_probes": 16},
    # the atlas of best-known optima (solver/atlas.py): the version of the file that ships (its sha256, 12 hex
    # digits; None: no atlas, every solve scans cold), how many of its nearest points start a solve, and how near
    # (in unit coordinates) a point must be to be used: farther ones led to worse basins (docs/decisions.md)
    "atlas": "48ade7013d8c",
    "atlas_neighbours": 2,
    "atlas_radius": 0.05,
    # beyond the radius: the nearest points' optima moved to the scenario, a walk from the nearest `walks` of them
    # in strides of at most `step` (solver/walk.py), joined by the cold scan when `with_scan` (docs/decisions.md)
    "atlas_far": {"step": 0.15, "walks": 1, "with_scan": True},
    "atlas_seed": "moved to the scenario by the difference of the two scenarios' guesses (solver/guess.py)",
    "torque_rate_weight_s2": 0.01,
}
