"""The sensitivity page in real headless Chromium: computed by the worker, drawn as a ranked bar chart."""

from __future__ import annotations

import re
import time

import httpx
import pytest

from .conftest import NODES

# without Playwright the module is skipped (the conftest says why), not a collection error; exc_type: pytest 9's
# importorskip catches only ModuleNotFoundError by default, and a broken or hidden Playwright raises ImportError
expect = pytest.importorskip("playwright.sync_api", exc_type=ImportError).expect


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
    bars = page.eval_on_selector("#sens-chart", "gd => gd.data.map(t => t.x.length)")
    assert bars == [15, 15]  # both methods, side by side
    assert page.locator("#sens-table tbody tr").count() == 15
    # friendly names, never the raw ones; every row where the methods disagree is marked, with its reason
    names = page.locator("#sens-table tbody th").all_inner_texts()
    assert not [n for n in names if ":" in n or "_" in n], names
    with httpx.Client(base_url=app_server.base_url, timeout=30) as c:
        body = c.get(f"/api/v1/solves/{sid}/sensitivity", params={"output": "peak_torque_Nm:knee"}).json()
    for i, row in enumerate(body["rows"]):
        nlp, fd = row["nlp"], row["differences"]
        if nlp is not None and fd is not None and nlp * fd < 0 and max(abs(nlp), abs(fd)) >= 0.02:
            assert row["mark"]["agree"] is False
        cells = page.locator("#sens-table tbody tr").nth(i).inner_text()
        assert ("⚠" in cells) == (not row["mark"]["agree"]), cells
    status = page.inner_text("#sens-status")
    assert status == f"Done. {body['agreement']}"
    ag = body["sensitivity"]["agreement"]
    assert f"on {ag['agreeing']} of {ag['entries']} entries" in status
    page.select_option("#sens-output", "peak_grf_N")
    page.wait_for_selector("#sens-chart .gtitle:has-text('peak vertical ground reaction force')")
    page.screenshot(path=str(screenshots / "sensitivity.png"), full_page=True)
    assert not page.errors, page.errors
