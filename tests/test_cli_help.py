"""Every `sts` subcommand answers --help (issue 12: `sts solve --help` crashed on the "%" of a unit)."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from solver.scenario import RANGES
from worker.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent


def _subcommands() -> list[str]:
    parser = build_parser()
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return sorted(actions[0].choices)


def test_the_subcommands_are_found() -> None:
    assert {"solve", "serve", "worker"} <= set(_subcommands())


@pytest.mark.parametrize(
    "command", [[], *[[name] for name in _subcommands()]], ids=lambda c: c[0] if c else "sts"
)
def test_help_runs_and_lists_every_flag(command: list[str]) -> None:
    # this checkout's code (an installed `sts` may belong to another checkout of the project)
    argv = [sys.executable, "-m", "worker.cli"]
    run = subprocess.run([*argv, *command, "--help"], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""
    assert "usage: sts" in run.stdout
    if command == ["solve"]:
        for name in RANGES:
            assert "--" + name.replace("_", "-") in run.stdout
        # the unit with its percent sign is printed as written, once per percent field
        assert "40 to 140 % of knee height" in " ".join(run.stdout.split())


def test_the_summary_counts_each_coarse_run_once_and_says_start_or_starts():
    from worker.cli import _coarse_runs, _count

    # a long rise: hold35 on the 30- and on the 50-node grid, each refined, one probe of the line search
    runs = ["hold35", "hold45", "hold35", "hold35@100", "hold45@100", "hold35@100/so42"]
    assert _coarse_runs(runs) == 3
    assert _count(1, "start") == "1 start" and _count(12, "start") == "12 starts"
