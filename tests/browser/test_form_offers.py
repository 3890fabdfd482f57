"""The form offers what the API does, in real Chromium: assistance as a share with friendly labels, the torque-profile
device editor with its live preview and limit, a decimal comma read as a decimal point, and errors that name the
field in words before the API's own message."""

from __future__ import annotations

import httpx

from .conftest import NODES


def _form(page):
    page.goto("/")
    page.wait_for_selector("body[data-presets='ready']")


def test_the_torque_profile_editor_previews_and_submits(page, app_server, screenshots):
    _form(page)
    page.locator("#group-assist summary").click()
    names = httpx.get(f"{app_server.base_url}/static/names.json").json()["names"]
    assert page.inner_text("label[for='f-assist_knee_pct']").startswith(names["assist_knee_pct"])
    page.check("#f-profile-on")
    page.fill("#f-profile-limit", "25")
    page.locator("#f-profile-add").click()  # a fifth point, (100, 0); the fourth becomes (80, 10)
    rows = page.locator("#f-profile tbody tr")
    assert rows.count() == 5
    rows.nth(3).locator(".profile-pct").fill("80")
    rows.nth(3).locator(".profile-nm").fill("10")
    page.wait_for_function("() => document.querySelector('#f-profile-plot').dataset.drawn === 'true'")
    played = page.eval_on_selector("#f-profile-plot", "gd => gd.data.find(t => t.name === 'what the device plays').y")
    assert max(played) == 25  # the points reach 40 N·m: the preview is clipped to the limit
    page.locator("#f-profile").screenshot(path=str(screenshots / "profile-editor.png"))
    page.fill("#f-duration_s", "1,5")  # a decimal comma
    page.fill("#f-label", "profile device")
    page.locator("#group-advanced summary").click()
    page.fill("#f-num_nodes", str(NODES))
    with page.expect_request(lambda r: r.url.endswith("/api/v1/solves") and r.method == "POST") as req:
        page.click("#submit")
    sent = req.value.post_data_json
    assert sent["duration_s"] == 1.5
    assert sent["assist_profile"] == {"knee": {"points": [[0, 0], [20, 40], [60, 40], [80, 10], [100, 0]],
                                               "limit_Nm": 25}}
    page.wait_for_selector("#result:not([hidden]) .result-title", timeout=120_000)
    res = httpx.post(f"{app_server.base_url}/api/v1/solves", json={**sent, "label": None}).json()
    assert res["status"] == "finished" and res["result"]["assistance"]["kinds"] == {"knee": "profile"}
    assert not page.errors, page.errors


def test_errors_name_the_field_in_words_and_the_api_message_stays(page, app_server):
    _form(page)
    page.fill("#f-duration_s", "9")
    page.click("#submit")
    msg = httpx.post(f"{app_server.base_url}/api/v1/solves", json={"duration_s": 9}).json()["errors"][0]["message"]
    assert page.inner_text("#f-duration_s-error") == msg
    assert f"Movement duration: {msg}" in page.inner_text("#form-errors")
    page.fill("#f-duration_s", "1,5,0")
    assert "must be a number" in page.inner_text("#f-duration_s-error")
