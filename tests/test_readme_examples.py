"""The README's shell examples set every variable they use (issue 12: `$STUDY` was used and never set)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"
ENVIRONMENT = {"PWD", "HOME", "PATH"}


def _shell_lines() -> list[str]:
    lines, fence = [], False
    for line in README.read_text().splitlines():
        if line.startswith("```"):
            fence = not fence
            continue
        if not fence and line.startswith("    ") and not line.strip().startswith("#"):
            lines.append(line.strip())
    return lines


def test_every_variable_an_example_uses_is_set_before():
    assigned: set[str] = set()
    unset = []
    for line in _shell_lines():
        for name in re.findall(r"(?:^|[\s;(])([A-Z][A-Z0-9_]*)=", line):
            assigned.add(name)
        code = line.split("  #", 1)[0]
        for name in re.findall(r"\$\{?([A-Z][A-Z0-9_]*)", code):
            if name not in assigned and name not in ENVIRONMENT and not name.startswith("STS_"):
                unset.append((name, line))
    assert not unset, unset
    assert "STUDY" in assigned and "ID" in assigned
