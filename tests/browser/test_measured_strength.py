"""Strength as a clinician measures it, in the form (real Chromium): the measured knee and hip extensor torques with
their angles, the API's 422 messages naming the range at the field, and the result in plain words saying which
strength the solve used (the bound read back from the API's result, never hard-coded)."""

from __future__ import annotations

import httpx

from .conftest import NODES


def _api_message(app_server, body: dict, field: str) -> str:
    r = httpx.post(f"{app_server.base_url}/api/v1/solves", json=body)
    assert r.status_code == 422, r.text
    return next(e["message"] for e in r.json()["errors"] if e["field"] == field)


def test_the_form_takes_a_measured_strength_and_says_it_was_used(page, app_server, screenshots):
    page.goto("/")
    page.wait_for_selector("body[data-presets='ready']")
    names = httpx.get(f"{app_server.base_url}/static/names.json").json()["names"]
    page.locator("#group-strength summary").click()
    for name in ("knee_extensor_torque_Nm", "knee_measured_angle_deg", "hip_extensor_torque_Nm",
                 "hip_measured_angle_deg"):
        assert page.inner_text(f"label[for='f-{name}']").startswith(names[name])
        assert "empty = not measured" in page.inner_text(f"#f-{name}-hint")
    # out of range: the message names the allowed range, word for word the API's
    page.fill("#f-knee_extensor_torque_Nm", "500")
    msg = _api_message(app_server, {"knee_extensor_torque_Nm": 500, "knee_measured_angle_deg": 60},
                       "knee_extensor_torque_Nm")
    assert "10 to 350 N m" in msg
    assert page.inner_text("#f-knee_extensor_torque_Nm-error") == msg
    # a torque without its angle: only the API knows, its 422 lands at the field and names the angle's range
    page.fill("#f-knee_extensor_torque_Nm", "100")
    page.locator("#group-advanced summary").click()
    page.fill("#f-num_nodes", str(NODES))
    page.click("#submit")
    msg = _api_message(app_server, {"knee_extensor_torque_Nm": 100, "num_nodes": NODES}, "knee_extensor_torque_Nm")
    assert "knee_measured_angle_deg: 0 to 120 deg" in msg
    page.wait_for_function(
        "m => document.querySelector('#f-knee_extensor_torque_Nm-error').textContent === m", arg=msg)
    assert msg in page.inner_text("#form-errors")
    page.locator("#group-strength").screenshot(path=str(screenshots / "measured-strength-422.png"))

    page.fill("#f-knee_measured_angle_deg", "45")
    page.fill("#f-hip_extensor_torque_Nm", "150")
    page.fill("#f-hip_measured_angle_deg", "70")
    with page.expect_request(lambda r: r.url.endswith("/api/v1/solves") and r.method == "POST") as req:
        page.click("#submit")
    sent = req.value.post_data_json
    assert {k: sent[k] for k in ("knee_extensor_torque_Nm", "knee_measured_angle_deg", "hip_extensor_torque_Nm",
                                 "hip_measured_angle_deg")} == {"knee_extensor_torque_Nm": 100,
                                                                "knee_measured_angle_deg": 45,
                                                                "hip_extensor_torque_Nm": 150,
                                                                "hip_measured_angle_deg": 70}
    page.wait_for_selector("#result-plain:not([hidden]) li", timeout=120_000)
    res = httpx.post(f"{app_server.base_url}/api/v1/solves", json={**sent, "label": None}).json()
    assert res["status"] == "finished", res
    limits = res["result"]["torque_limits_Nm"]
    text = page.inner_text("#result-plain")
    assert (f"Strength used: the knee as measured, 100 N·m per leg at 45 deg of flexion, which is "
            f"{limits['knee']['max_Nm']:.0f} N·m for both legs at its strongest angle") in text
    assert (f"the hip as measured, 150 N·m per leg at 70 deg of flexion, which is {limits['hip']['max_Nm']:.0f} N·m "
            "for both legs") in text
    page.locator("#result").screenshot(path=str(screenshots / "measured-strength-result.png"))
    # the one 4xx is the 422 asked for on purpose (Chromium logs it as "Failed to load resource ... 422")
    assert [e for e in page.errors if "status of 422" not in e] == [], page.errors
