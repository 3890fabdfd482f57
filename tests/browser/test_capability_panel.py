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


def _ask_in_the_panel(page, question: str, max_probes: int) -> dict:
    """Ask `question` from the panel; returns the payload it posted."""
    page.select_option("#cap-question", question)
    page.fill("#cap-max-probes", str(max_probes))
    with page.expect_request(lambda r: r.url.endswith("/api/v1/capabilities") and r.method == "POST") as req:
        page.click("#cap-ask")
    page.wait_for_selector("#capability[data-state='finished']", timeout=240_000)
    return req.value.post_data_json


def _answered(app_server, payload: dict) -> dict:
    """The same question through the API: the same id, answered already (the panel's search)."""
    with httpx.Client(base_url=app_server.base_url, timeout=30) as c:
        answer = c.post("/api/v1/capabilities", json=payload).json()
    assert answer["status"] == "finished", answer
    return answer["result"]


def test_the_panel_answers_the_least_effortful_duration(page, app_server, screenshots):
    page.goto("/")
    page.wait_for_selector("body[data-ready='form']")
    page.locator("#group-advanced summary").click()
    page.fill("#f-num_nodes", str(NODES))
    assert page.locator("#cap-device").is_hidden()  # a duration question has no device
    sent = _ask_in_the_panel(page, "least_effort", 5)
    assert (sent["question"], sent["goal"], sent["max_probes"]) == ("best_duration", "least_effort", 5)
    assert "joints" not in sent and "profile" not in sent and sent["base"]["num_nodes"] == NODES
    result = _answered(app_server, sent)
    text = page.inner_text("#cap-answer")
    assert result["goal"] == "least_effort" and result["answer_text"].startswith("the least effortful rise takes")
    assert result["answer_text"][1:] in text
    assert f"takes {result['best_duration_s']:g} s" in text
    # the plot: each probe's effort over its duration, the answer the least of them
    plotted = page.eval_on_selector("#cap-plot", "gd => ({x: gd.data[0].x, y: gd.data[0].y})")
    assert plotted["x"] == [p["value"] for p in result["probes"]]
    effort = {p["value"]: p["person_effort_N2m2s"] for p in result["probes"] if p["verdict"] == "can_rise"}
    assert [plotted["y"][i] for i, p in enumerate(result["probes"]) if p["verdict"] == "can_rise"] == list(
        effort.values())
    assert result["best_duration_s"] == min(effort, key=effort.get)
    assert page.locator("#cap-plot .point").count() == len(result["probes"]) <= 5
    # five probes cannot narrow the golden section to 0.05 s: the answer says it is not certain
    assert result["probes_exhausted"] is True and result["certain"] is False
    assert "Not certain" in text
    page.locator("#capability").screenshot(path=str(screenshots / "capability_least_effort.png"))
    assert not page.errors, page.errors


def test_the_panel_scales_the_forms_torque_profile(page, app_server, screenshots):
    """The least help as the scale of the profile in the form's device group, for a frail person (10 N m per leg at
    the knee and the hip) whom a knee device alone cannot get up: the search probes no help, then the largest scale
    (both cannot rise), and says so; the probes are drawn over the scale."""
    page.goto("/")
    page.wait_for_selector("body[data-ready='form']")
    page.locator("#group-strength summary").click()
    for name, value in (("knee_extensor_torque_Nm", "10"), ("knee_measured_angle_deg", "60"),
                        ("hip_extensor_torque_Nm", "10"), ("hip_measured_angle_deg", "70")):
        page.fill(f"#f-{name}", value)
    page.locator("#group-advanced summary").click()
    page.fill("#f-num_nodes", str(NODES))
    page.select_option("#cap-question", "least_assistance")
    page.select_option("#cap-joints", "profile")
    page.click("#cap-ask")  # no profile set yet: the panel says where to set one, and asks nothing
    assert "Set a torque profile" in page.inner_text("#cap-status")
    page.locator("#group-assist summary").click()
    page.check("#f-profile-on")
    page.fill("#f-profile-limit", "200")
    sent = _ask_in_the_panel(page, "least_assistance", 3)
    assert sent["profile"] == {"knee": {"points": [[0, 0], [20, 40], [60, 40], [100, 0]], "limit_Nm": 200}}
    assert "assist_profile" not in sent["base"] and "joints" not in sent
    result = _answered(app_server, sent)
    assert result["kind"] == "profile" and result["least_assist_pct"] is None
    probes = result["probes"]
    # 200 N m over 40 N m: the largest scale that keeps the profile within the allowed 200 N m
    assert [p["value"] for p in probes] == [0, 5.0] and all(p["verdict"] != "can_rise" for p in probes), probes
    assert result["least_profile_scale"] is None
    text = page.inner_text("#cap-answer")
    assert "No scale of the given torque profile up to 5 lets this person rise." in text
    assert f"What stops the rise: {result['evidence']['text']}." in text
    axis = page.eval_on_selector("#cap-plot", "gd => gd.layout.xaxis.title.text")
    assert axis.startswith("profile scale")
    assert page.locator("#cap-plot .point").count() == len(probes)
    page.locator("#capability").screenshot(path=str(screenshots / "capability_profile_scale.png"))
    assert not page.errors, page.errors
