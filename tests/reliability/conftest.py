"""Real processes for the reliability tests, one set per test (`procs`): redis-server started with the service's
own arguments, RQ workers with fast liveness settings and the API as `sts serve` runs it (tests/support)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.support.polling import horse_pids, poll_until_done, wait_status  # noqa: F401 - imported from here
from tests.support.processes import (  # noqa: F401 - by tests written before tests/support
    FAST_LIVENESS,
    REPO,
    Procs,
    env_for,
)
from tests.support.processes import RedisServer as RedisProc  # noqa: F401


@pytest.fixture()
def procs(tmp_path: Path) -> Iterator[Procs]:
    p = Procs(tmp_path, missing=pytest.skip)
    try:
        yield p
    finally:
        p.close()
