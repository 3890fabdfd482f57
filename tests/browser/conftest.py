"""Browser tests: real headless Chromium (Debian's `chromium`, driven by Playwright) against the real app, a real RQ
worker and a real redis-server, started by the harness in tests/support like every tier's.

Skipped, saying why, only when /usr/bin/chromium (or Playwright) is absent; ./scripts/install installs both.
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.service.conftest import redis_or_skip
from tests.support.processes import (
    CACHE_DIR,
    REPO,
    ApiServer,
    RedisServer,
    start_api,
    start_worker,
    stop_worker,
)

CHROMIUM = os.environ.get("STS_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-dev-shm-usage",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
ARTIFACTS = REPO / "tests" / "artifacts"
NODES = 20  # the browser tests' node count; the worker prepares it at start


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "browser: drives the pages in headless Chromium (Playwright)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    here = Path(__file__).parent
    reason = None
    if not Path(CHROMIUM).exists():
        reason = f"{CHROMIUM} is not installed (./scripts/install installs Debian's chromium)"
    else:
        try:
            import playwright.sync_api  # noqa: F401
        except ImportError:
            reason = "the playwright Python package is not installed (./scripts/install installs the locked test tools)"
    for item in items:
        if Path(str(item.fspath)).is_relative_to(here):
            item.add_marker(pytest.mark.browser)
            if reason:
                item.add_marker(pytest.mark.skip(reason=reason))


@pytest.fixture(scope="session")
def b_artifacts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("browser")


@pytest.fixture(scope="session")
def screenshots() -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS


@pytest.fixture(scope="session")
def b_redis(b_artifacts: Path) -> Iterator[RedisServer]:
    server = redis_or_skip(b_artifacts / "redis")
    yield server
    server.stop()


@pytest.fixture(scope="session")
def b_worker(b_redis: RedisServer, b_artifacts: Path) -> Iterator[subprocess.Popen]:
    proc = start_worker(b_redis.url, b_artifacts / "worker.log", NODES, count=2, STS_CACHE_DIR=CACHE_DIR)
    yield proc
    stop_worker(proc)


@pytest.fixture(scope="session")
def app_server(b_redis: RedisServer, b_worker: subprocess.Popen, b_artifacts: Path) -> Iterator[ApiServer]:
    server = start_api(b_redis.url, b_artifacts / "api.log", STS_SSE_POLL_INTERVAL_S="0.05")
    yield server
    server.stop()


@pytest.fixture(scope="session")
def browser(app_server: ApiServer) -> Iterator[object]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        yield b
        b.close()


class PageErrors(list):
    """Console errors, uncaught exceptions and requests that left the app's origin, collected per page."""


@pytest.fixture()
def page(browser, app_server: ApiServer) -> Iterator[object]:
    ctx = browser.new_context(
        base_url=app_server.base_url, viewport={"width": 1366, "height": 900}, accept_downloads=True
    )
    ctx.set_default_timeout(30_000)
    errors = PageErrors()

    def route(r):  # nothing may come from the internet
        if r.request.url.startswith(app_server.base_url) or r.request.url.startswith(("data:", "blob:")):
            r.continue_()
        else:
            errors.append(f"external request: {r.request.url}")
            r.abort()

    ctx.route("**/*", route)
    pg = ctx.new_page()
    pg.on("pageerror", lambda e: errors.append(f"page error: {e}"))
    pg.on("console", lambda m: errors.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    pg.errors = errors
    yield pg
    ctx.close()
