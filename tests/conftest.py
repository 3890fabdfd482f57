"""Shared fixtures: solved scenarios are cached for the whole session (the golden-solve tier)."""

import os
from pathlib import Path

import pytest

os.environ.setdefault("STS_CACHE_DIR", str(Path(__file__).resolve().parent.parent / ".sts-cache"))


@pytest.fixture(scope="session")
def solved():
    from solver.api import solve
    from solver.scenario import Scenario

    cache: dict[str, object] = {}

    def get(**fields):
        scenario = Scenario(**fields)
        key = scenario.canonical_json()
        if key not in cache:
            cache[key] = solve(scenario)
        return cache[key]

    return get
