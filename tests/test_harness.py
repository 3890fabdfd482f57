"""The test harness itself: plain `pytest` collects every tier (not only `python -m pytest`, which puts the
working directory on sys.path), and without Playwright the browser tier skips, saying why, instead of failing to
collect."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _pytest(args: list[str], tmp_path: Path, **env: str) -> subprocess.CompletedProcess:
    exe = shutil.which("pytest", path=str(Path(sys.executable).parent)) or shutil.which("pytest")
    if exe is None:
        pytest.skip("no `pytest` console script on PATH")
    environ = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    environ.update(env)
    return subprocess.run(
        [exe, "-p", "no:cacheprovider", *args], cwd=tmp_path, env=environ, capture_output=True, text=True,
        timeout=300,
    )  # fmt: skip


def test_plain_pytest_collects_every_tier_from_any_directory(tmp_path: Path) -> None:
    run = _pytest(["--collect-only", "-q", str(REPO / "tests")], tmp_path)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert " error" not in run.stdout.splitlines()[-1], run.stdout[-3000:]


def test_the_browser_tier_skips_cleanly_without_playwright(tmp_path: Path) -> None:
    shadow = tmp_path / "shadow" / "playwright"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text("raise ImportError('playwright hidden by the harness test')\n")
    run = _pytest(["-q", "-rs", str(REPO / "tests" / "browser")], tmp_path, PYTHONPATH=str(shadow.parent))
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    summary = run.stdout.splitlines()[-1]
    assert "skipped" in summary and "passed" not in summary and "error" not in summary, run.stdout[-3000:]
    assert "playwright" in run.stdout
