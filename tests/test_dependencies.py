"""Every import is declared and every declared package is locked: what the code, tests, bench and scripts import
from outside the standard library comes from a distribution named in pyproject.toml (the runtime list for app,
worker and solver; the runtime list or the [test] extra for the rest), and requirements.lock pins each of those at
one exact version that satisfies pyproject.toml, which is the version installed here (./scripts/install)."""

from __future__ import annotations

import ast
import importlib.metadata as md
import re
import sys
import tomllib
from pathlib import Path

from packaging.requirements import Requirement

REPO = Path(__file__).resolve().parents[1]
LOCAL = {"app", "worker", "solver", "tests", "bench", "scripts"}
RUNTIME_DIRS = ("app", "worker", "solver")
OTHER_DIRS = ("tests", "bench", "scripts")
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _declared(*groups: str) -> dict[str, Requirement]:
    reqs = []
    for group in groups:
        if group == "runtime":
            reqs += PYPROJECT["project"]["dependencies"]
        elif group == "build":
            reqs += PYPROJECT["build-system"]["requires"]
        else:
            reqs += PYPROJECT["project"]["optional-dependencies"][group]
    return {_norm(r.name): r for r in map(Requirement, reqs)}


def _lock() -> dict[str, str]:
    pins = {}
    for line in (REPO / "requirements.lock").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            m = re.fullmatch(r"([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;]+)", line.strip())
            assert m, f"requirements.lock: not an exact pin: {line!r}"
            pins[_norm(m.group(1))] = m.group(2)
    return pins


def _imports(path: Path) -> set[str]:
    """Top-level modules that `path` imports, anywhere in it (also inside functions), and names given to
    pytest.importorskip / importlib.import_module as a literal."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr in ("importorskip", "import_module")
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            found.add(node.args[0].value.split(".")[0])
    return found - LOCAL - set(sys.stdlib_module_names)


def _third_party(dirs: tuple[str, ...]) -> dict[str, set[str]]:
    """{top-level module: the files that import it} for every .py file under `dirs`."""
    out: dict[str, set[str]] = {}
    for d in dirs:
        for path in sorted((REPO / d).rglob("*.py")):
            for mod in _imports(path):
                out.setdefault(mod, set()).add(str(path.relative_to(REPO)))
    return out


def _undeclared(dirs: tuple[str, ...], declared: dict[str, Requirement]) -> list[str]:
    owners = md.packages_distributions()
    missing = []
    for mod, files in sorted(_third_party(dirs).items()):
        dists = {_norm(d) for d in owners.get(mod, [])}
        if not dists:
            missing.append(f"{mod} (imported by {sorted(files)}) is not installed: declare its distribution")
        elif not dists & set(declared):
            missing.append(
                f"{mod} (from {sorted(dists)}, imported by {sorted(files)}) is not in pyproject.toml"
            )
    return missing


def test_the_service_imports_only_runtime_dependencies() -> None:
    assert _undeclared(RUNTIME_DIRS, _declared("runtime")) == []


def test_tests_bench_and_scripts_import_only_declared_dependencies() -> None:
    assert _undeclared(OTHER_DIRS, _declared("runtime", "test")) == []


def test_the_lock_pins_every_declared_package_within_its_range() -> None:
    pins = _lock()
    for name, req in _declared("runtime", "test", "build").items():
        assert name in pins, f"{name} is declared in pyproject.toml but not locked: run ./scripts/lock"
        assert req.specifier.contains(pins[name], prereleases=True), (
            f"requirements.lock pins {name}=={pins[name]}, outside pyproject.toml's {req}: run ./scripts/lock"
        )
        for extra in req.extras:  # e.g. uvicorn[standard]: what the extra pulls in is locked too
            for sub in md.requires(req.name) or []:
                r = Requirement(sub)
                if r.marker and r.marker.evaluate({"extra": extra}) and not r.marker.evaluate({"extra": ""}):
                    assert _norm(r.name) in pins, f"{r.name} ({req.name}[{extra}]) is not locked"
    assert "pip" in pins and "setuptools" in pins, "the lock pins the installer and the build backend too"


def test_the_installed_packages_are_the_locked_versions() -> None:
    installed = {_norm(d.metadata["Name"]): d.version for d in md.distributions()}
    wrong = {n: (v, installed.get(n)) for n, v in _lock().items() if installed.get(n) != v}
    assert wrong == {}, f"(locked, installed) differ: run ./scripts/install (it rebuilds .venv): {wrong}"


def test_the_scripts_build_and_use_the_project_venv_from_the_lock() -> None:
    install = (REPO / "scripts" / "install").read_text()
    assert '--no-deps --only-binary=:all: -r "$LOCK"' in install and "LOCK=requirements.lock" in install
    assert "pip check" in install and "make_venv" in install
    code = [ln for ln in install.splitlines() if not ln.lstrip().startswith("#")]
    on_path = r"(^\s*|\$\(|&&\s*|\|\|\s*)(python3?|pip3?)\s"  # a command that is PATH's python or pip
    assert not [ln for ln in code if re.search(on_path, ln)], "install uses PATH's python or pip"
    test = (REPO / "scripts" / "test").read_text()
    assert "py=.venv/bin/python" in test and not re.search(r"^\s*python\b", test, re.M), (
        "test uses PATH's python"
    )
    assert "exec .venv/bin/sts serve" in (REPO / "scripts" / "run").read_text()
    ci = (REPO / ".ci" / "run").read_text()
    assert re.search(r"^rm -rf \.venv$", ci, re.M) and ci.index("rm -rf .venv") < ci.index("./scripts/test <")
    lock = REPO / "scripts" / "lock"
    assert lock.stat().st_mode & 0o111 and "--report" in lock.read_text(), "scripts/lock writes the lock"
    assert (
        "make_venv" in (REPO / "scripts" / "venv.sh").read_text()
        and "python3-venv" in (REPO / "scripts" / "venv.sh").read_text()
    )
