"""With STS_API_KEYS set, the pages ask for the key once, keep it, send it as X-API-Key, and still solve."""

from __future__ import annotations

import re
from collections.abc import Iterator

import pytest

from tests.support.processes import ApiServer, start_api

from .conftest import NODES
from .test_pages import _open_form, _set_nodes, _solve_on_form

# without Playwright the module is skipped (the conftest says why), not a collection error; exc_type: pytest 9's
# importorskip catches only ModuleNotFoundError by default, and a broken or hidden Playwright raises ImportError
expect = pytest.importorskip("playwright.sync_api", exc_type=ImportError).expect

KEY = "clinic-key-123"


@pytest.fixture(scope="module")
def keyed_server(b_redis, b_worker, b_artifacts) -> Iterator[ApiServer]:
    server = start_api(b_redis.url, b_artifacts / "api-keyed.log", STS_API_KEYS=KEY)
    yield server
    server.stop()


def test_the_form_asks_for_the_key_and_solves_with_it(browser, keyed_server):
    ctx = browser.new_context(base_url=keyed_server.base_url)
    page = ctx.new_page()
    asked = []
    page.on("dialog", lambda d: (asked.append(d.message), d.accept(KEY)))
    sent = []
    page.on("request", lambda r: sent.append(r.headers.get("x-api-key")) if "/api/v1/solves" in r.url else None)
    _open_form(page)
    _set_nodes(page, NODES)
    page.fill("#f-duration_s", "1.45")  # a scenario no other browser test solves
    _solve_on_form(page)
    assert len(asked) == 1 and "API key" in asked[0]
    assert page.evaluate("localStorage.getItem('sts_api_key')") == KEY
    assert KEY in sent  # the key went with the API calls after the first 401
    expect(page.locator("#progress")).to_contain_text(re.compile("[Ff]inished"))
    ctx.close()
