"""Import directions: app/ never imports casadi or solver modules other than solver.scenario/solver.version (it
enqueues the task by name), nor worker modules other than the Redis layout (worker.store, worker.settings);
worker/ never imports app/; solver/ imports neither, nor the web stack; worker.store/settings stay light. Only
JSON crosses Redis (no pickle)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
# solver.capability: the capability questions' names and limits (light: it imports solver.scenario only at import);
# solver.strength: the measured-strength ranges and mapping (pure Python: the form's fields and the plain words);
# solver.result: the typed result the app serves as ResultPublic and reads (pydantic only, test below)
# solver.settings: the result-changing settings (a frozen dataclass, no numpy): the grid rule's step in the schema
APP_MAY_IMPORT = {"solver", "solver.scenario", "solver.version", "solver.capability", "solver.strength",
                  "solver.time_limit", "solver.result", "solver.settings", "worker",
                  "worker.store", "worker.settings"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f"{node.module}.{alias.name}" for alias in node.names)
    return out


def _modules(package: str) -> list[Path]:
    return sorted((REPO / package).rglob("*.py"))


def test_app_imports_no_casadi_and_only_light_solver_and_worker_modules():
    for path in _modules("app"):
        for name in _imports(path):
            top = name.split(".")[0]
            assert top != "casadi", f"{path} imports casadi"
            if top in ("solver", "worker"):
                # `from solver.scenario import Scenario` records solver.scenario and solver.scenario.Scenario
                assert name in APP_MAY_IMPORT or name.rsplit(".", 1)[0] in APP_MAY_IMPORT - {"solver", "worker"}, (
                    f"{path} imports {name}")


def test_worker_never_imports_app():
    for path in _modules("worker"):
        for name in _imports(path):
            assert name.split(".")[0] != "app", f"{path} imports {name}"


# solver/ is pure numerics (numpy, casadi, pydantic for the scenario and the result): nothing of HTTP, Redis,
# the queue, the figures or the other two packages.
SOLVER_MUST_NOT_IMPORT = ("app", "worker", "fastapi", "starlette", "uvicorn", "redis", "rq", "plotly", "httpx")


def test_solver_imports_neither_worker_nor_app_nor_the_web_stack():
    bad = {
        f"{path.relative_to(REPO)}: {name}"
        for path in _modules("solver")
        for name in _imports(path)
        if name.split(".")[0] in SOLVER_MUST_NOT_IMPORT
    }
    assert not bad, sorted(bad)


def test_the_result_type_is_light():
    """solver/result.py is what the app shares with the numerics: pydantic and the standard library only."""
    tops = {name.split(".")[0] for name in _imports(REPO / "solver" / "result.py")}
    assert tops <= {"__future__", "json", "typing", "pydantic"}, tops


# The one solver module the shared worker modules may read: the time limit's single definition, which imports nothing.
SHARED_MAY_IMPORT = "solver.time_limit"


def test_the_shared_worker_modules_are_light():
    assert _imports(REPO / "solver" / "time_limit.py") == set()
    for mod in ("worker/store.py", "worker/settings.py"):
        for name in _imports(REPO / mod):
            if name == SHARED_MAY_IMPORT or name.startswith(SHARED_MAY_IMPORT + "."):
                continue
            assert name.split(".")[0] not in ("solver", "casadi", "numpy", "app", "rq"), f"{mod} imports {name}"


def test_no_pickle_anywhere_in_the_service():
    for path in [*_modules("app"), *_modules("worker")]:
        names = _imports(path)
        assert not any(n.split(".")[0] in ("pickle", "dill", "cloudpickle") for n in names), path
        text = path.read_text()
        if "Queue(" in text or "Worker(" in text:
            assert "serializer=JSONSerializer" in text, f"{path} builds RQ objects without the JSON serializer"


def test_importing_the_app_does_not_load_casadi():
    code = ("import sys, app.main; bad = [m for m in sys.modules if m == 'casadi' or m.startswith('casadi.') "
            "or m in ('solver.api', 'solver.solve')]; print(bad); sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
