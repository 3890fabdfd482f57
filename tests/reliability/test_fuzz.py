"""Schemathesis against the live API (uvicorn + a throwaway redis-server, no worker): every check (enabled in
schemathesis.toml, with the per-operation exceptions it names and why), examples,
coverage, fuzzing and stateful phases, bounded in time. No 5xx; every response matches its documented schema,
status code, content type and headers; API keys are enforced (ignored_auth).

The SSE operation is left out: with no worker a queued solve's stream stays open until its maximum duration,
which a fuzzer reads as a hang; tests/service covers the stream.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support.processes import Procs

pytestmark = pytest.mark.slow
CONFIG = Path(__file__).with_name("schemathesis.toml")
HOOKS = Path(__file__).with_name("schemathesis_hooks.py")  # the rules JSON Schema cannot state
BUDGET_S = 40
# 40 s and 30 s (60 and 45 until 2026-12-21): on a slow day the suite ran 16 minutes; every phase still runs,
# with about 1500 and 1100 cases instead of 3200 and 2200 (measured with -s).


# Both runs are kept: the first as it has run since the API had a fuzz test (every check through the config
# file); the second with `--checks all` on the command line (issue 13), another seed and another example count.
RUNS = {
    "seed-20261214": {"seed": "20261214", "max_examples": "150", "checks_all": False, "max_time": BUDGET_S},
    "seed-20261315-checks-all": {
        "seed": "20261315",
        "max_examples": "90",
        "checks_all": True,
        "max_time": 30,
    },
}


@pytest.mark.parametrize("run", list(RUNS))
def test_schemathesis_finds_no_server_error_and_no_schema_mismatch(
    procs: Procs, tmp_path: Path, run: str
) -> None:
    # beside this python first (the project's .venv, when it is not activated), then on PATH
    here = str(Path(sys.executable).parent)
    exe = shutil.which("schemathesis", path=here) or shutil.which("schemathesis") or shutil.which("st")
    if exe is None:
        pytest.skip("schemathesis is not installed (./scripts/install installs the locked test tools)")
    settings = RUNS[run]
    r = procs.redis()
    base = procs.api(
        r.url,
        STS_API_KEYS="fuzz-key",
        STS_RATE_LIMIT_PER_MIN="100000",
        STS_CLIENT_MAX_QUEUED_JOBS="0",  # no worker drains the queue: the caps would answer 429 after 100 solves
        STS_MAX_QUEUED_JOBS="0",
    )
    cmd = [
        exe, "--config-file", str(CONFIG), "run", f"{base}/openapi.json",
        *(["--checks", "all"] if settings["checks_all"] else []),
        "--phases", "examples,coverage,fuzzing,stateful",
        "--max-examples", settings["max_examples"],
        "--max-time", str(settings["max_time"]),
        "--exclude-path-regex", "/events$",
        "--header", "X-API-Key: fuzz-key",
        "--request-timeout", "10",
        "--seed", settings["seed"],
        "--generation-database", "none",
        "--no-color",
        "--report", "junit", "--report-dir", str(tmp_path / "report"),
    ]  # fmt: skip
    env = dict(os.environ, SCHEMATHESIS_HOOKS=str(HOOKS))
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=BUDGET_S + 90)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-8000:]
    assert "Test cases:" in out
    print(out[out.rfind("SUMMARY") :])
