"""Packaging and operations: docker-compose.yml, the Dockerfile, the scripts and the README say what the project does.

No Docker engine is needed: the compose file is validated against the compose specification (check-jsonschema's
bundled vendor.compose-spec schema) and by Debian's `docker-compose config` when it is installed (.ci/run installs
it), and every command the containers, scripts and README run is checked against the project's own entry points.
"""

from __future__ import annotations

import ast
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

import pytest
import yaml

from worker.cli import build_parser

REPO = Path(__file__).resolve().parent.parent
COMPOSE = REPO / "docker-compose.yml"
README = REPO / "README.md"


def _compose() -> dict[str, Any]:
    return yaml.safe_load(COMPOSE.read_text())


def _readme() -> str:
    return README.read_text()


def _seconds(duration: str | int) -> float:
    """A compose duration ('16m', '90s', '1h30m', '1m30s') in seconds."""
    if isinstance(duration, int | float):
        return float(duration)
    units = {"h": 3600, "m": 60, "s": 1, "ms": 1e-3, "us": 1e-6}
    parts = re.findall(r"(\d+(?:\.\d+)?)(ms|us|h|m|s)", duration)
    assert parts and "".join(a + b for a, b in parts) == duration, f"not a compose duration: {duration!r}"
    return sum(float(n) * units[u] for n, u in parts)


def _argv(command: str | list[str]) -> list[str]:
    return shlex.split(command) if isinstance(command, str) else [str(c) for c in command]


def _check_project_command(argv: list[str]) -> None:
    """argv must run one of the project's entry points: `sts <subcommand> ...` or uvicorn on the project's app."""
    assert argv, "empty command"
    scripts = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
    if argv[0] == "sts":
        assert scripts["sts"] == "worker.cli:main"
        try:
            build_parser().parse_args(argv[1:])
        except SystemExit as exc:
            raise AssertionError(f"`{shlex.join(argv)}` is not a valid sts command") from exc
    elif argv[0] == "uvicorn" or argv[:3] == ["python", "-m", "uvicorn"]:
        target = next(
            a for a in argv[1:] if not a.startswith("-") and a not in ("-m", "uvicorn") and ":" in a
        )
        module, attr = target.split(":")
        import importlib

        from fastapi import FastAPI

        app = getattr(importlib.import_module(module), attr)
        assert isinstance(app, FastAPI), f"{target} is not the project's FastAPI app"
    else:
        raise AssertionError(f"`{shlex.join(argv)}` is not one of the project's entry points")


# --- docker-compose.yml


def test_compose_validates_against_the_compose_specification():
    out = subprocess.run(
        [sys.executable, "-m", "check_jsonschema", "--builtin-schema", "vendor.compose-spec", str(COMPOSE)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_compose_config_accepts_the_file():
    exe = shutil.which("docker-compose")
    if exe is None:
        pytest.skip(
            "Debian's docker-compose is not installed (.ci/run installs it: apt-get install docker-compose)"
        )
    out = subprocess.run(
        [exe, "-f", str(COMPOSE), "config", "-q"], capture_output=True, text=True, timeout=120, cwd=REPO
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_redis_keeps_the_queue_and_results_and_stays_private():
    redis = _compose()["services"]["redis"]
    argv = _argv(redis["command"])
    assert argv[0] == "redis-server"
    assert argv[argv.index("--appendonly") + 1] == "yes", "AOF must be on"
    # bounded memory: only keys with a TTL (results, a cache) are evicted, never the queue or a queued job
    assert argv[argv.index("--maxmemory-policy") + 1] == "volatile-lru"
    assert argv[argv.index("--maxmemory") + 1] == "1gb"
    assert "ports" not in redis, "Redis must not be published on the host"
    assert redis.get("healthcheck", {}).get("test"), "Redis needs a healthcheck"
    volumes = _compose().get("volumes") or {}
    mounts = [v.split(":") for v in redis["volumes"]]
    assert any(src in volumes and dst == "/data" for src, dst, *_ in mounts), "a named volume on /data"


def test_api_and_worker_come_from_one_dockerfile_and_wait_for_a_healthy_redis():
    services = _compose()["services"]
    for name in ("api", "worker"):
        svc = services[name]
        build = svc["build"]
        assert build in (".", {"context": "."}) or (isinstance(build, dict) and build.get("context") == ".")
        assert svc["depends_on"]["redis"]["condition"] == "service_healthy", name
        assert svc["environment"]["STS_REDIS_URL"].startswith("redis://redis:"), name
    assert services["api"]["image"] == services["worker"]["image"]
    assert (REPO / "Dockerfile").exists()


def test_the_commands_compose_runs_are_the_projects():
    services = _compose()["services"]
    assert {"redis", "api", "worker"} <= set(services)
    for name, svc in services.items():
        if "build" in svc:
            assert "command" in svc, f"{name}: say which entry point the container runs"
            _check_project_command(_argv(svc["command"]))
    assert _argv(services["worker"]["command"])[:2] == ["sts", "worker"]


def test_worker_stop_grace_outlasts_the_longest_solve():
    from app.config import Settings
    from worker.settings import WorkerSettings

    services = _compose()["services"]
    env = {k: str(v) for k, v in services["worker"]["environment"].items()}
    api_env = {k: str(v) for k, v in services["api"]["environment"].items()}
    assert env == api_env, "the API and the workers must agree on Redis, queue and time limits"
    # The compose values are accepted by both settings classes (the API checks limit < job timeout).
    keys = {k.removeprefix("STS_").lower(): v for k, v in env.items()}
    api = Settings(**{k: v for k, v in keys.items() if k in Settings.model_fields})  # type: ignore[arg-type]
    WorkerSettings(**{k: v for k, v in keys.items() if k in WorkerSettings.model_fields})  # type: ignore[arg-type]
    grace = _seconds(services["worker"]["stop_grace_period"])
    assert grace > api.job_timeout_s >= 2 * api.solver_time_limit_s + 30
    assert services["worker"].get("stop_signal", "SIGTERM") in ("SIGINT", "SIGTERM")  # RQ's warm shutdown


# --- Dockerfile


def _dockerfile() -> list[tuple[str, str]]:
    text = (REPO / "Dockerfile").read_text().replace("\\\n", " ")
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            word, _, rest = line.partition(" ")
            out.append((word.upper(), rest.strip()))
    return out


def test_dockerfile_copies_what_the_package_needs_and_nothing_is_ignored():
    ignored = {
        ln.strip().rstrip("/")
        for ln in (REPO / ".dockerignore").read_text().splitlines()
        if ln.strip() and not ln.startswith("#")
    }
    copied = []
    for word, rest in _dockerfile():
        if word == "COPY":
            copied += rest.split()[:-1]
    for src in copied:
        assert (REPO / src).exists(), src
        assert src not in ignored, f"{src} is copied but .dockerignored"
    for needed in ("pyproject.toml", "README.md", "solver", "worker", "app", "frontend"):
        assert needed in copied, f"the image needs {needed}"
    pyproject = tomllib.loads((REPO / "pyproject.toml").read_text())
    packages = pyproject["tool"]["setuptools"]["packages"]["find"]["include"]
    assert {p.rstrip("*") for p in packages} <= set(copied)


def test_dockerfile_commands_are_the_projects():
    cmds = [rest for word, rest in _dockerfile() if word == "CMD"]
    assert cmds
    _check_project_command(ast.literal_eval(cmds[-1]))
    # The build step that compiles the default node count calls the solver's real API.
    runs = " ".join(rest for word, rest in _dockerfile() if word == "RUN")
    if "prepare(" in runs:
        from solver.api import prepare

        assert callable(prepare)
    # The dependency list is read from pyproject.toml by the same one-liner the image runs.
    m = re.search(r'python -c "(import tomllib;[^"]+)"', runs)
    assert m, "the Dockerfile reads the dependencies from pyproject.toml"
    out = subprocess.run(
        [sys.executable, "-c", m.group(1)], cwd=REPO, capture_output=True, text=True, timeout=30
    )
    assert out.returncode == 0, out.stderr
    assert "casadi==" in out.stdout


# --- scripts, CI, README


def test_ci_runs_the_readme_test_command_and_the_scripts_are_executable():
    ci = (REPO / ".ci" / "run").read_text()
    assert re.search(r"^(?!#).*\./scripts/test\b", ci, re.M), ".ci/run must run ./scripts/test"
    assert "set -euo pipefail" in ci
    test = (REPO / "scripts" / "test").read_text()
    for gate in ("ruff check", "ruff format --check", "mypy", '-m "not slow"', "-m slow"):
        assert gate in test, f"scripts/test must run {gate}"
    assert test.index('-m "not slow"') < test.index("-m slow"), "the fast tier runs first"
    for script in (".ci/run", "scripts/test", "scripts/run", "scripts/install"):
        assert os.access(REPO / script, os.X_OK), f"{script} is not executable"


def test_readme_gives_the_two_commands_and_cites_the_paper():
    text = _readme()
    assert re.search(r"^    \./scripts/run$", text, re.M)
    assert re.search(r"^    \./scripts/test$", text, re.M)
    assert "Constrained Dynamic Optimization of the Sit-to-Stand Task" in text
    for topic in ("--scale worker=", "sts worker", "STS_REDIS_URL", "curl", "/api/v1/solves"):
        assert topic in text, topic
    m = re.search(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert m and (REPO / m.group(1)).exists(), "the README's screenshot"


def _readme_code_blocks(lang: str | None = None) -> list[str]:
    text = _readme()
    fenced = re.findall(r"```(\w*)\n(.*?)```", text, re.S)
    blocks = [body for tag, body in fenced if lang is None or tag == lang]
    if lang is None:  # indented blocks too
        blocks += [m.group(0) for m in re.finditer(r"(?:^    .*\n)+", text, re.M)]
    return blocks


def test_every_sts_command_in_the_readme_parses():
    seen = 0
    for block in _readme_code_blocks():
        for line in block.splitlines():
            line = line.strip()
            if line.startswith("$ "):
                line = line[2:]
            if line.startswith("sts "):
                argv = shlex.split(line.split(" #")[0])
                _check_project_command(argv)
                seen += 1
    assert seen >= 3, "the README shows the CLI (sts solve, sts serve, sts worker)"


def test_every_api_path_in_the_readme_exists():
    from app.main import app

    routes = list(app.openapi()["paths"])
    patterns = [re.compile("^" + re.sub(r"\{[^}]+\}", "[^/]+", p) + "$") for p in routes]
    paths = set(re.findall(r"(/api/v1/[A-Za-z0-9_./{}$-]*[A-Za-z0-9_}])", _readme()))
    assert paths
    for path in paths:
        concrete = re.sub(r"\$\{?\w+\}?|\{[^}]+\}", "x", path)
        assert any(p.match(concrete) for p in patterns), f"README names {path}, which the API does not serve"


def _readme_config_rows() -> dict[str, str]:
    rows = {}
    for line in _readme().splitlines():
        m = re.match(r"^\|\s*`([A-Z][A-Z0-9_]+)`\s*\|([^|]*)\|", line)
        if m:
            rows[m.group(1)] = m.group(2).strip()
    return rows


def _shown(default: Any) -> str:
    if isinstance(default, bool):
        return str(default).lower()
    if isinstance(default, float):
        return f"{default:g}"
    return str(default)


def test_readme_lists_every_environment_variable_with_its_default():
    from app.config import Settings
    from worker.settings import WorkerSettings

    rows = _readme_config_rows()
    expected: dict[str, Any] = {}
    for cls in (Settings, WorkerSettings):
        prefix = cls.model_config.get("env_prefix", "")
        for name, field in cls.model_fields.items():
            var = (prefix + name).upper()
            assert expected.get(var, field.default) == field.default, f"{var}: API and worker defaults differ"
            expected[var] = field.default
    expected["STS_CACHE_DIR"] = "~/.cache/sts-optimizer"
    expected["CC"] = "gcc"
    missing = sorted(set(expected) - set(rows))
    assert not missing, f"add these to the README's configuration table: {missing}"
    for var, default in expected.items():
        assert _shown(default) in rows[var].replace("`", ""), (
            f"README: {var} default should be {_shown(default)}"
        )


def test_readme_python_example_compiles():
    blocks = _readme_code_blocks("python")
    assert blocks, "the README has a Python example"
    for block in blocks:
        compile(block, "README.md", "exec")


@pytest.mark.slow
def test_readme_python_example_runs_against_sts_serve():
    """The README's Python example, unchanged, against `sts serve` (a small node count to keep it quick)."""
    from worker.serve import free_port

    block = _readme_code_blocks("python")[0]
    port = free_port()
    env = {k: v for k, v in os.environ.items() if k != "STS_REDIS_URL"}
    cache = os.environ.get("STS_CACHE_DIR", str(REPO / ".sts-cache"))
    env.update(
        STS_CACHE_DIR=cache, STS_PREPARE_NUM_NODES="20", STS_WARMUP_SOLVE="false", PYTHONUNBUFFERED="1"
    )
    proc = subprocess.Popen(
        [sys.executable, "-m", "worker.cli", "serve", "--port", str(port), "--workers", "1"],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        lines: list[str] = []
        while True:
            line = proc.stdout.readline()  # type: ignore[union-attr]
            lines.append(line)
            if "STS Optimizer is up" in line:
                break
            assert line and time.monotonic() < deadline, "".join(lines)
        namespace: dict[str, Any] = {"__name__": "readme_example"}
        exec(compile(block, "README.md", "exec"), namespace)
        result = namespace["solve"]({"num_nodes": 20, "label": "README example"}, f"http://127.0.0.1:{port}")
        assert set(result["torque_Nm"]) == {"ankle", "knee", "hip", "lumbar", "thoracic", "neck"}
        assert len(result["torque_Nm"]["knee"]) == 21
        provenance = result["solver"]
        for key in ("package_version", "model_version", "casadi_version", "ipopt_version"):
            assert provenance.get(key), key
    finally:
        if proc.poll() is None:
            proc.send_signal(2)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)
