"""Clutter (issue 12, point 8) in real Chromium: a tablet keeps most of its screen and sees the rise's legend; a
comparison of unknown ids shows the reason and no empty cards or downloads."""

from __future__ import annotations

import time

import httpx

from .conftest import NODES


def _two(app_server) -> list[str]:
    with httpx.Client(base_url=app_server.base_url, timeout=30) as c:
        ids = [c.post("/api/v1/solves", json={"num_nodes": NODES, "seat_height_pct": h, "label": f"seat {h}"}).json()["id"]
               for h in (85, 115)]
        deadline = time.monotonic() + 120
        while any(c.get(f"/api/v1/solves/{i}").json()["status"] != "finished" for i in ids):
            assert time.monotonic() < deadline
            time.sleep(0.2)
    return ids


def test_on_a_tablet_the_rise_takes_a_quarter_of_the_screen_with_its_legend(page, app_server, screenshots):
    ids = _two(app_server)
    page.set_viewport_size({"width": 768, "height": 1024})
    page.goto(f"/compare?ids={','.join(ids)}")
    page.wait_for_selector("body[data-ready='compare']", timeout=60_000)
    page.locator("#fig-torque_Nm").scroll_into_view_if_needed()
    box = page.locator("#stick-panel").bounding_box()
    assert box["height"] <= 0.25 * 1024, box
    assert page.locator("#stick-legend").is_visible()
    assert page.locator("#stick-legend .solve-label").all_inner_texts() == ["seat 85", "seat 115"]
    assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth + 1")
    page.screenshot(path=str(screenshots / "compare-tablet-768.png"))
    assert not page.errors, page.errors


def test_unknown_ids_show_the_reason_and_nothing_empty(page, app_server, screenshots):
    page.goto(f"/compare?ids={'0' * 64}")
    page.wait_for_selector("body[data-ready='error']")
    assert "unknown" in page.inner_text("#status")
    visible_cards = page.evaluate(
        "() => [...document.querySelectorAll('main .card')].filter(c => c.offsetParent !== null).map(c => c.id)")
    assert visible_cards == ["status"], visible_cards
    assert page.locator("button:visible, a.button:visible").all_inner_texts() == ["Remove it"]
    page.screenshot(path=str(screenshots / "compare-unknown.png"))
