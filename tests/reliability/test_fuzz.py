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
from pathlib import Path

import pytest

from tests.reliability.conftest import Procs

pytestmark = pytest.mark.slow
CONFIG = Path(__file__).with_name("schemathesis.toml")
HOOKS = Path(__file__).with_name("schemathesis_hooks.py")  # the rules JSON Schema cannot state
BUDGET_S = 60


def test_schemathesis_finds_no_server_error_and_no_schema_mismatch(procs: Procs, tmp_path: Path) -> None:
    exe = shutil.which("schemathesis") or shutil.which("st")
    if exe is None:
        pytest.skip("schemathesis is not installed (pip install -e '.[test]')")
    r = procs.redis()
    base = procs.api(r.url, STS_API_KEYS="fuzz-key", STS_RATE_LIMIT_PER_MIN="100000")
    cmd = [
        exe, "--config-file", str(CONFIG), "run", f"{base}/openapi.json",
        "--phases", "examples,coverage,fuzzing,stateful",
        "--max-examples", "150",
        "--max-time", str(BUDGET_S),
        "--exclude-path-regex", "/events$",
        "--header", "X-API-Key: fuzz-key",
        "--request-timeout", "10",
        "--seed", "20261214",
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
