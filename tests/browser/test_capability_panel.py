"""The "What can this person do?" panel in real Chromium: it asks the service, and its plain words and probe plot
are those of the answer the API returns (read back here, never hard-coded)."""

from __future__ import annotations

import httpx

from .conftest import NODES


def test_the_panel_answers_the_lowest_seat(page, app_server, screenshots):
    page.goto("/")
    page.wait_for_selector("body[data-ready='form']")
    page.locator("#group-advanced summary").click()
    page.fill("#f-num_nodes", str(NODES))
    page.select_option("#cap-question", "lowest_seat")
    page.click("#cap-ask")
    page.wait_for_selector("#capability[data-state='finished']", timeout=120_000)
    text = page.inner_text("#cap-answer")
    body = {"question": "lowest_seat", "base": {"num_nodes": NODES}}
    with httpx.Client(base_url=app_server.base_url, timeout=30) as c:
        answer = c.post("/api/v1/capabilities", json=body).json()
    assert answer["status"] == "finished", answer
    result = answer["result"]
    assert result["answer_text"][1:] in text and text[0] == result["answer_text"][0].upper()
    assert f"{result['lowest_seat_height_pct']:g} % of knee height" in text
    # one marker per probe, coloured by its verdict
    assert page.locator("#cap-plot .point").count() == len(result["probes"])
    assert "Answered with" in page.inner_text("#cap-status")
    page.locator("#capability").screenshot(path=str(screenshots / "capability_panel.png"))
    assert not page.errors, page.errors
