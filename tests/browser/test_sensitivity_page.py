"""The sensitivity page in real headless Chromium: computed by the worker, drawn as a ranked bar chart."""

from __future__ import annotations

import re
import time

import httpx
from playwright.sync_api import expect

from .conftest import NODES


def test_the_sensitivity_page_ranks_the_parameters(page, app_server, screenshots):
    with httpx.Client(base_url=app_server.base_url, timeout=30) as c:
        sid = c.post("/api/v1/solves", json={"num_nodes": NODES, "label": "sens page"}).json()["id"]
        deadline = time.monotonic() + 120
        while c.get(f"/api/v1/solves/{sid}").json()["status"] != "finished":
            assert time.monotonic() < deadline
            time.sleep(0.2)
    page.goto(f"/sensitivity?id={sid}")
    expect(page.locator("#sens-status")).to_have_text(re.compile(r"^Done\."), timeout=120_000)
    page.wait_for_selector("#sens-chart .barlayer .trace")
    bars = page.eval_on_selector("#sens-chart", "gd => gd.data[0].x.length")
    assert bars == 15
    assert page.locator("#sens-table tbody tr").count() == 15
    page.select_option("#sens-output", "peak_grf_N")
    page.wait_for_selector("#sens-chart .gtitle:has-text('peak_grf_N')")
    page.screenshot(path=str(screenshots / "sensitivity.png"), full_page=True)
    assert not page.errors, page.errors
