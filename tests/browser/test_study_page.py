"""The study page in real headless Chromium: a sweep over the duration, its progress, its curves."""

from __future__ import annotations

from .conftest import NODES

HTML_LABEL = '<img src=x onerror="window.__xss=1"><b>seat</b>'


def test_a_duration_study_from_the_page(page, app_server, screenshots):
    page.goto("/")
    assert page.locator("header nav a[href='/study']").count() == 1
    page.goto("/study")
    page.wait_for_selector("body[data-form='ready']")
    assert page.input_value("#sweep-field") == "seat_height_pct"
    page.select_option("#sweep-field", "duration_s")
    page.fill("#sweep-start", "1.3")
    page.fill("#sweep-stop", "2.3")
    page.fill("#sweep-num", "3")
    page.locator("#base > summary").click()
    page.locator("#b-group-advanced > summary").click()
    page.fill("#b-num_nodes", str(NODES))
    page.fill("#study-label", HTML_LABEL)
    page.click("#run")
    page.wait_for_selector("body[data-ready='study']", timeout=150_000)
    assert HTML_LABEL in page.inner_text("#progress-text")
    assert "3 of 3 points finished" in page.inner_text("#progress-text")
    assert page.locator("#points li").count() == 3
    assert page.is_checked("#warm-start")  # on by default: the ends start from the middle point
    items = page.locator("#points li").all_inner_texts()
    assert "starts from 1.8" in items[0] and "starts from 1.8" in items[2] and "starts from" not in items[1]
    traces = page.eval_on_selector("[data-figure='peak_grf']", "gd => gd.data.map(t => t.x.length)")
    assert traces == [3]
    assert page.locator("[data-figure='peak_torque_Nm'] .scatterlayer .trace").count() == 6
    assert page.locator("main img, main b").count() == 0 and page.evaluate("window.__xss") is None
    assert not page.locator("#actuators-csv").is_hidden()
    assert "study=" not in page.url and "id=" in page.url
    page.screenshot(path=str(screenshots / "study.png"), full_page=True)
    assert not page.errors, page.errors


def test_a_bad_range_shows_the_api_message(page, app_server):
    page.goto("/study")
    page.wait_for_selector("body[data-form='ready']")
    page.fill("#sweep-start", "30")
    page.click("#run")
    page.wait_for_selector("#errors .error")
    assert "40 to 140" in page.inner_text("#errors")


def test_the_base_scenario_takes_every_field_of_the_form(page, app_server, screenshots):
    """Issue 12: sweep the seat height at 1.3 s with a weak knee (the page used to offer only nodes and label)."""
    import httpx

    page.goto("/study")
    page.wait_for_selector("body[data-form='ready']")
    assert "Seat height (seat_height_pct)" in page.locator("#sweep-field option").all_inner_texts()
    page.locator("#base > summary").click()
    for group in ("movement", "knee", "patient", "assist"):
        assert page.locator(f"#b-group-{group}").count() == 1, group
    page.fill("#b-duration_s", "1,3")
    page.fill("#b-knee_effort_weight", "5")
    page.locator("#b-group-advanced > summary").click()
    page.fill("#b-num_nodes", str(NODES))
    page.fill("#sweep-start", "80")
    page.fill("#sweep-stop", "120")
    page.fill("#sweep-num", "2")
    page.screenshot(path=str(screenshots / "study-base.png"), full_page=True)
    with page.expect_request(lambda r: r.url.endswith("/api/v1/studies") and r.method == "POST") as req:
        page.click("#run")
    sent = req.value.post_data_json
    assert sent["base"] == {"duration_s": 1.3, "knee_effort_weight": 5, "knee_strength_pct": 100, "strength_pct": 100,
                            "trunk_flexion_deg": 0, "num_nodes": NODES, "assist_knee_pct": 0, "assist_hip_pct": 0}
    page.wait_for_selector("body[data-ready='study']", timeout=150_000)
    study = httpx.get(f"{app_server.base_url}/api/v1/studies/{page.url.split('id=')[1]}").json()
    for pt in study["points"]:
        sc = httpx.get(f"{app_server.base_url}/api/v1/solves/{pt['solve_id']}").json()["result"]["scenario"]
        assert sc["duration_s"] == 1.3 and sc["knee_effort_weight"] == 5 and sc["num_nodes"] == NODES
    # a bad base value names the field in words before the API's message
    page.fill("#b-duration_s", "9")
    page.click("#run")
    assert "Movement duration: duration_s = 9 is outside" in page.inner_text("#errors")
    assert not page.errors, page.errors
