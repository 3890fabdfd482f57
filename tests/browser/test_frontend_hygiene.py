"""Issue 14 point 7, the frontend, in real Chromium where it is behaviour:
- one `plotlyReady` (common.js) for every page, and it fails loudly: without plotly.js the page says so;
- the result's `comparechange` listener goes with the result: re-rendering adds none;
- "Run all" stops waiting on an answer that is not ok, and says why (a 404 at once; a 503 after a few tries);
- poll intervals are named once (common.js POLL_MS), never bare literals.
"""

from __future__ import annotations

import hashlib
import json
import re

import pytest

from tests.support.processes import REPO

from .conftest import NODES
from .test_compare_draw import solved

STATIC = REPO / "frontend" / "static"
FAKE = "f" * 48  # the fake ids below: 48 f's and 16 hex digits of the scenario's hash


def test_plotly_ready_is_defined_once_and_shared():
    defined = {p.name for p in STATIC.glob("*.js") if "function plotlyReady" in p.read_text()}
    assert defined == {"common.js"}
    users = {p.name for p in STATIC.glob("*.js") if "plotlyReady()" in p.read_text()} - {"common.js"}
    assert users >= {"form.js", "compare.js", "study.js", "report.js"}, users


def test_no_bare_literal_delays():
    """setTimeout and setInterval take a named delay (POLL_MS and the like); 0 (yield to the browser) is fine."""
    bare = re.compile(r"set(?:Timeout|Interval)\([^;]*?,\s*(\d+)\s*\)")
    found = [
        (p.name, m.group(0))
        for p in STATIC.glob("*.js")
        for m in bare.finditer(p.read_text())
        if m.group(1) != "0"
    ]
    assert not found, found


def test_a_page_without_plotly_says_so(page, app_server):
    """plotly.js blocked: the comparison says why instead of "Loading…" for ever (the old helper waited for a window
    load event that had already fired)."""
    ids = solved(app_server, [{"duration_s": 2.1, "label": "no plotly"}])
    page.route("**/static/plotly.min.js", lambda r: r.abort())
    page.goto(f"/compare?ids={ids[0]}")
    page.wait_for_selector("body[data-ready]", state="attached", timeout=30_000)
    assert page.get_attribute("body", "data-ready") == "error"
    assert "plotly.js, which draws the plots, did not load" in page.inner_text("#status")


def _listeners(page, kind: str) -> int:
    cdp = page.context.new_cdp_session(page)
    window = cdp.send("Runtime.evaluate", {"expression": "window"})["result"]["objectId"]
    found = cdp.send("DOMDebugger.getEventListeners", {"objectId": window})["listeners"]
    cdp.detach()
    return sum(1 for x in found if x["type"] == kind)


def test_rendering_a_result_again_adds_no_listener(page, app_server, screenshots):
    page.goto("/")
    page.wait_for_selector("body[data-presets='ready']")
    page.locator("#group-advanced summary").click()
    page.fill("#f-num_nodes", str(NODES))
    page.fill("#f-duration_s", "1.9")
    page.fill("#f-label", "listener")
    before = _listeners(page, "comparechange")
    counts = []
    for _ in range(3):  # the first solves, the next two are the cached result: rendered again each time
        page.click("#submit")
        page.wait_for_selector("#result:not([hidden]) #add-compare", timeout=120_000)
        counts.append(_listeners(page, "comparechange"))
    assert counts == [before + 1] * 3, (before, counts)
    # the one listener left is the shown result's: the set changes elsewhere, its button follows
    page.evaluate("localStorage.clear(); window.dispatchEvent(new CustomEvent('comparechange'))")
    assert page.get_attribute("#add-compare", "aria-pressed") == "false"
    page.click("#add-compare")
    assert page.get_attribute("#add-compare", "aria-pressed") == "true"
    page.locator("#result .actions").screenshot(path=str(screenshots / "form-result-actions.png"))
    assert not page.errors, page.errors


def _fake_batch(page, answer_status: int, detail: str) -> list[int]:
    """POST /solves answers 202 with a made-up id; GET /solves/<id> answers `answer_status` (a problem)."""
    gets = []

    def handle(route):
        request = route.request
        if request.method == "POST":
            digest = hashlib.sha256((request.post_data or "").encode()).hexdigest()[:16]
            body = {"id": FAKE + digest, "status": "queued", "links": {}}
            route.fulfill(status=202, content_type="application/json", body=json.dumps(body))
        else:
            gets.append(answer_status)
            problem = {"type": "about:blank", "title": "fake", "status": answer_status, "detail": detail}
            route.fulfill(
                status=answer_status, content_type="application/problem+json", body=json.dumps(problem)
            )

    page.route(re.compile(r".*/api/v1/solves(/f{48}[0-9a-f]{16})?$"), handle)
    return gets


@pytest.mark.parametrize(
    ("status", "detail", "said"),
    [
        (404, "no solve with this id (expired?)", "no solve with this id (expired?)"),
        (503, "Redis is unreachable", "no answer after 10 tries: Redis is unreachable"),
    ],
    ids=["unknown", "unavailable"],
)
def test_run_all_ends_on_an_answer_that_is_not_ok(page, app_server, screenshots, status, detail, said):
    gets = _fake_batch(page, status, detail)
    page.goto("/")
    page.wait_for_selector("body[data-presets='ready']")
    page.click(".run-all >> nth=0")
    page.wait_for_selector("#progress[data-batch='incomplete']", state="attached", timeout=30_000)
    text = page.inner_text("#progress-text")
    n = page.locator(".preset >> nth=0").locator(".preset-value").count()
    assert f"{n} of {n} solves did not finish" in text and said in text, text
    assert "added to the comparison" not in text  # none was
    assert len(gets) == (n if status == 404 else 10 * n)  # a 404 at once; a 503 ten times in a row
    assert page.locator("#progress.failed").count() == 1
    page.locator("#run").screenshot(path=str(screenshots / f"run-all-{status}.png"))
