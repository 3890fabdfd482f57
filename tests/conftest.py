"""Shared fixtures: solved scenarios are cached for the whole session (the golden-solve tier)."""

import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("STS_CACHE_DIR", str(Path(__file__).resolve().parent.parent / ".sts-cache"))


def _read_only(solution: object) -> object:
    """The session's solutions are shared by every test: their arrays are made read-only, so that a test that
    writes into one fails at once instead of changing what later tests see (a test changes a copy)."""
    for value in vars(solution).values():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return solution


@pytest.fixture(scope="session")
def solved():
    from solver.api import solve
    from solver.scenario import Scenario

    cache: dict[str, object] = {}

    def get(**fields):
        scenario = Scenario(**fields)
        key = scenario.canonical_json()
        if key not in cache:
            cache[key] = _read_only(solve(scenario))
        return cache[key]

    return get
