"""Versions that enter every cache key: change MODEL_VERSION whenever the numbers a scenario gives may
change."""

MODEL_VERSION = "1.1.0"

# Solver settings that change results; they are hashed with the scenario.
SOLVER_SETTINGS: dict[str, object] = {
    "transcription": "dmoc-midpoint",
    "contact_widths_m": [0.004, 0.0005],
    "starts": ["hold35", "hold25", "hold10"],
    "coarse_nodes": 50,
    "refinement": "warm-started, multipliers interpolated; basins within 5 % compared at 100 nodes",
    "tol": 1e-8,
    "torque_rate_weight_s2": 0.01,
}
