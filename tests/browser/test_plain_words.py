"""The result in plain words, the literature bands and the centre of pressure, in real Chromium: the sentences match
the numbers of the result the API returns (derived here, never hard-coded)."""

from __future__ import annotations

import time

import httpx

from .conftest import NODES


def _solved(app_server, bodies: list[dict]) -> list[dict]:
    with httpx.Client(base_url=app_server.base_url, timeout=30) as c:
        ids = [c.post("/api/v1/solves", json={"num_nodes": NODES, **b}).json()["id"] for b in bodies]
        deadline = time.monotonic() + 180
        out = []
        for sid in ids:
            while (r := c.get(f"/api/v1/solves/{sid}").json())["status"] not in ("finished", "failed"):
                assert time.monotonic() < deadline
                time.sleep(0.2)
            assert r["status"] == "finished", r
            out.append(r["result"])
    return out


def _hardest(res: dict) -> tuple[str, float, str]:
    mass = res["body"]["total_mass_kg"]
    best = max(("ankle", "knee", "hip"), key=lambda j: max(abs(v) for v in res["torque_Nm"][j]))
    curve = res["torque_Nm"][best]
    peak = max(curve, key=abs)
    direction = ("plantarflexor" if peak > 0 else "dorsiflexor") if best == "ankle" else (
        "extensor" if peak > 0 else "flexor")
    return best, abs(peak) / 2 / mass, direction


def test_the_form_says_what_the_result_means(page, app_server, screenshots):
    (res,) = _solved(app_server, [{"knee_strength_pct": 20, "label": "weak knee"}])
    page.goto("/")
    page.wait_for_selector("body[data-presets='ready']")
    page.fill("#f-knee_strength_pct", "20")
    page.fill("#f-label", "weak knee")
    page.locator("#group-advanced summary").click()
    page.fill("#f-num_nodes", str(NODES))
    page.click("#submit")
    page.wait_for_selector("#result-plain:not([hidden]) li", timeout=120_000)
    text = page.inner_text("#result-plain")
    joint, per_kg_leg, direction = _hardest(res)
    assert f"The {joint} works hardest: its peak is an {direction} torque of {per_kg_leg:.2f} N·m/kg per leg" in text \
        or f"The {joint} works hardest: its peak is a {direction} torque of {per_kg_leg:.2f} N·m/kg per leg" in text
    seat_off = res["phases"]["seat_off"]["pct"]
    assert f"leaves the seat at {seat_off:.0f} % of the movement" in text
    # the knee at 20 % strength cannot give what rising needs: its torque sits at the limit, and the page says so
    # the limit is the knee's strength at its angle and speed where the torque reaches it (solver/result.py)
    from solver.result import Result

    (knee,) = [h for h in Result.model_validate(res).torque_at_limits() if (h.joint, h.side) == ("knee", "extensor")]
    assert knee.limit_Nm <= res["torque_limits_Nm"]["knee"]["max_Nm"]
    assert f"The knee torque sits at its extensor limit of {knee.limit_Nm:.0f} N·m" in text
    assert "Kotake 1993" in text
    peaks = page.inner_text("#result-peaks")
    assert f"{direction} (both legs)" in peaks and "N·m/kg per leg" in peaks
    page.locator("#result").screenshot(path=str(screenshots / "result-plain-words.png"))
    assert not page.errors, page.errors


def test_the_comparison_says_how_the_solves_differ_and_draws_bands_and_the_cop(page, app_server, screenshots):
    results = _solved(app_server, [{"duration_s": 1.3, "label": "quick"}, {"duration_s": 2.3, "label": "slow"}])
    ids = ",".join(r["scenario_id"] for r in results)
    page.goto(f"/compare?ids={ids}")
    page.wait_for_selector("body[data-ready='compare']", timeout=60_000)
    across = page.inner_text("#plain-summary")
    offs = sorted((r["phases"]["seat_off"]["pct"], r["label"]) for r in results)
    if round(offs[0][0]) != round(offs[1][0]):
        assert f"Seat-off ranges from {offs[0][0]:.0f} % of the movement ({offs[0][1]})" in across
    assert "How the solves differ" in across and "The peak knee torque ranges from" in across
    # literature bands with their source on hover, on the knee and hip panels
    bands = page.eval_on_selector(
        "[data-figure='torque_Nm_per_kg']",
        "gd => gd.data.filter(t => t.legendgroup === 'literature').map(t => ({y: t.yaxis, text: t.text}))",
    )
    assert any("Kotake 1993" in b["text"] and b["y"] == "y2" for b in bands)
    assert any("Scarborough 2007" in b["text"] for b in bands)
    # the centre of pressure is drawn, one line per solve
    cop = page.eval_on_selector("[data-figure='cop_x_m']", "gd => gd.data.map(t => t.name)")
    assert [n for n in cop if n in ("quick", "slow")] == ["quick", "slow"]
    assert page.locator("header nav a[href='/study']").count() == 1
    page.locator("#plain").screenshot(path=str(screenshots / "compare-plain-words.png"))
    page.locator("#fig-torque_Nm_per_kg").screenshot(path=str(screenshots / "compare-bands.png"))
    page.locator("#fig-cop_x_m").screenshot(path=str(screenshots / "compare-cop.png"))
    assert not page.errors, page.errors
