"""Versions that enter every cache key: change MODEL_VERSION whenever the numbers a scenario gives may
change."""

from solver.settings import SETTINGS

# 3.0.0: the rise in two phases, the seat-off time a decision of the NLP (solver/phased.py)
MODEL_VERSION = "3.0.0"

# What the solve used, reported in every result and hashed with the scenario: the transcription and every
# result-changing constant (solver/settings.py, the one source).
SOLVER_SETTINGS: dict[str, object] = {"transcription": "dmoc-two-phase", **SETTINGS.as_dict()}
