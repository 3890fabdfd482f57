"""The clinicians' pages in real headless Chromium against the real app, worker and Redis.

Form -> submit -> live progress -> result -> comparison set; two presets compared on the dashboards (traces drawn
with data); validation messages identical to the API's; labels with HTML shown as text; screenshots under
tests/artifacts/.
"""

from __future__ import annotations

import csv
import io
import json

import httpx
import pytest

from .conftest import NODES

HTML_LABEL = '<img src=x onerror="window.__xss=1"><b>bold</b> & co'


def _real_errors(page) -> list[str]:
    # A 4xx the page asked for on purpose (a 422 on a bad value) is logged by Chromium as "Failed to load resource".
    return [e for e in page.errors if "Failed to load resource" not in e]


def _open_form(page) -> None:
    page.goto("/")
    page.wait_for_selector("body[data-presets='ready']")


def _set_nodes(page, n: int = NODES) -> None:
    details = page.locator("#group-advanced")
    if details.get_attribute("open") is None:
        details.locator("summary").click()
    page.fill("#f-num_nodes", str(n))


def _solve_on_form(page, timeout_ms: int = 120_000) -> None:
    page.click("#submit")
    page.wait_for_selector("#result:not([hidden]) .result-title", timeout=timeout_ms)


def _plot_traces(page, selector: str) -> list[dict]:
    return page.eval_on_selector(
        selector,
        "gd => (gd.data || []).map(t => ({name: t.name, n: (t.y || []).length, "
        "finite: (t.y || []).filter(Number.isFinite).length}))",
    )


def test_form_submit_progress_result_and_the_comparison_set(page, app_server, screenshots):
    _open_form(page)
    # every scenario field is there, labelled, with its unit, range and default
    table = httpx.get(f"{app_server.base_url}/static/fields.json").json()["fields"]
    for f in table:
        inp = page.locator(f"#f-{f['name']}")
        assert inp.count() == 1, f["name"]
        assert page.locator(f"label[for='f-{f['name']}']").count() == 1
        if f.get("type") == "choice":  # a select offering every choice, the default selected
            assert inp.locator("option").count() == len(f["choices"])
            assert inp.input_value() == f["default"]
        elif f.get("type") != "text":
            hint = page.locator(f"#f-{f['name']}-hint").text_content()
            assert f"{f['minimum']:g} to {f['maximum']:g}" in hint, hint
            if f["default"] is not None:
                assert inp.input_value() == f"{f['default']:g}" or float(inp.input_value()) == f["default"]
    groups = page.locator("#field-groups legend, #field-groups summary").all_inner_texts()
    for g in ("Movement", "Seat", "Knee", "Trunk", "Patient", "Advanced"):
        assert g in groups
    page.screenshot(path=str(screenshots / "form.png"), full_page=True)

    page.fill("#f-label", "form test")
    page.fill("#f-duration_s", "1.6")
    page.fill("#f-seat_height_pct", "95")
    _set_nodes(page)
    page.click("#submit")
    # live progress: IPOPT iterations from the event stream
    page.wait_for_function(
        "() => Number(document.querySelector('#progress').dataset.progressEvents) > 0 || "
        "!document.querySelector('#result').hidden",
        timeout=120_000,
    )
    page.wait_for_selector("#result:not([hidden]) .result-title", timeout=120_000)
    assert "iteration" in page.inner_text("#progress").lower()
    assert page.inner_text("#result .solve-label") == "form test"
    assert "Finished" in page.inner_text("#progress-text")
    traces = [t for t in _plot_traces(page, "#result-plot") if not t["name"].startswith("literature: ")]  # bands
    assert len(traces) == 6 and all(t["n"] == NODES + 1 and t["finite"] == NODES + 1 for t in traces)
    assert page.locator("#result-stick svg polyline").count() == 1
    assert "Seat-off" in page.text_content("#result-summary")
    page.screenshot(path=str(screenshots / "form-result.png"), full_page=True)

    page.click("#add-compare")
    assert page.locator("#set-list li .solve-label").all_inner_texts() == ["form test"]
    page.reload()
    page.wait_for_selector("body[data-ready='form']")
    assert page.locator("#set-list li .solve-label").all_inner_texts() == ["form test"], (
        "the set survives a reload"
    )
    assert not _real_errors(page), page.errors


def test_a_bad_value_shows_the_api_message(page, app_server):
    _open_form(page)
    page.fill("#f-duration_s", "5")
    msg = page.inner_text("#f-duration_s-error")
    api = httpx.post(f"{app_server.base_url}/api/v1/solves", json={"duration_s": 5})
    assert api.status_code == 422
    assert (
        msg == api.json()["errors"][0]["message"] == "duration_s = 5 is outside the allowed range 0.8 to 4 s"
    )
    assert page.get_attribute("#f-duration_s", "aria-invalid") == "true"
    # the same for a whole-number field and the label
    _set_nodes(page, 20)
    page.fill("#f-num_nodes", "20.5")
    api = httpx.post(f"{app_server.base_url}/api/v1/solves", json={"num_nodes": 20.5}).json()
    assert page.inner_text("#f-num_nodes-error") == api["errors"][0]["message"]
    page.fill("#f-num_nodes", "20")
    page.fill("#f-label", "x" * 81)
    api = httpx.post(f"{app_server.base_url}/api/v1/solves", json={"label": "x" * 81}).json()
    assert page.inner_text("#f-label-error") == api["errors"][0]["message"]
    # submitting with a bad value sends nothing and points at the field
    page.click("#submit")
    assert "duration_s = 5 is outside" in page.inner_text("#form-errors")
    assert page.locator("#run").is_hidden()
    # the server's 422 is shown at its field too (the request altered on its way, past the client's check)
    page.fill("#f-label", "")
    page.fill("#f-duration_s", "1.8")
    page.route("**/api/v1/solves", lambda r: r.continue_(post_data=json.dumps({"seat_height_pct": 39})))
    page.click("#submit")
    page.wait_for_selector("#f-seat_height_pct[aria-invalid='true']")
    assert (
        page.inner_text("#f-seat_height_pct-error")
        == "seat_height_pct = 39 is outside the allowed range 40 to 140 % of knee height"
    )
    assert "refused" in page.inner_text("#form-errors")
    assert not _real_errors(page), page.errors


def test_two_presets_compared_on_the_dashboards(page, app_server, screenshots):
    _open_form(page)
    _set_nodes(page)
    # "Run all" of the trunk-flexion experiment (0 and 30 deg), at the form's node count, opens the comparison
    page.click("button.run-all[data-preset='trunk_flexion']")
    page.wait_for_url("**/compare?ids=*", timeout=180_000)
    page.wait_for_selector("body[data-ready='compare']", timeout=60_000)
    labels = page.locator("#solve-list .solve-label").all_inner_texts()
    assert labels == ["initial trunk flexion 0 deg", "initial trunk flexion 30 deg"]
    for key in (
        "torque_Nm",
        "torque_Nm_per_kg",
        "angle_deg",
        "angular_velocity_deg_s",
        "grf_N",
        "grf_bw",
        "seat_force_N",
        "com_m",
    ):
        traces = _plot_traces(page, f"[data-figure='{key}']")
        named = [t for t in traces if t["name"] in labels]
        assert {t["name"] for t in named} == set(labels), key
        assert all(t["n"] == NODES + 1 and t["finite"] == NODES + 1 for t in named), key
        # drawn, not just a div: the SVG has the lines
        assert page.locator(f"[data-figure='{key}'] .scatterlayer .trace path.js-line").count() >= 2, key
    # legend from the labels, and phase events marked
    legend = page.locator("[data-figure='torque_Nm'] .legend .legendtext").all_text_contents()
    assert [t for t in legend if t != "literature range"] == labels
    shapes = page.eval_on_selector("[data-figure='torque_Nm']", "gd => gd.layout.shapes.length")
    assert shapes >= 6 * 2 * 3
    # summary table of peaks and phases, one column per solve
    page.click("#summary-card summary")  # the table is folded under the plain-words summary
    head = page.locator("table.summary thead th .solve-label").all_inner_texts()
    assert head == labels
    assert "Seat-off" in page.inner_text("table.summary") and "Peak |torque|" in page.inner_text(
        "table.summary"
    )

    # the stick figure follows the slider, and the plots' time marker with it
    assert page.locator("#stick svg polyline.links").count() == 2
    before = page.get_attribute("#stick svg polyline.links >> nth=0", "points")
    slider = page.locator("#time input[type=range]")
    slider.focus()
    for _ in range(100):
        page.keyboard.press("ArrowRight")  # keyboard only: 0.5 % a step
    page.wait_for_timeout(100)
    after = page.get_attribute("#stick svg polyline.links >> nth=0", "points")
    assert before != after
    marker = page.eval_on_selector(
        "[data-figure='angle_deg']",
        "gd => gd.layout.shapes.filter(s => s.name === 'time marker').map(s => s.x0)",
    )
    assert marker and all(abs(x - 50) < 1e-9 for x in marker), marker
    page.screenshot(path=str(screenshots / "compare.png"), full_page=True)
    page.screenshot(path=str(screenshots / "compare-top.png"))
    page.locator("#fig-torque_Nm").screenshot(path=str(screenshots / "compare-torques.png"))

    # downloads: a PNG of a figure and its data as CSV
    with page.expect_download() as dl:
        page.click("#fig-grf_bw button.png")
    path = dl.value.path()
    assert open(path, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    with page.expect_download() as dl:
        page.click("#fig-grf_bw button.csv")
    rows = list(csv.DictReader(io.StringIO(open(dl.value.path()).read())))
    assert len(rows) == 2 * (NODES + 1)
    assert {r["label"] for r in rows} == set(labels) and "grf_bw_y" in rows[0]
    assert not _real_errors(page), page.errors

    # readable on a tablet in portrait: no horizontal scrolling of the page
    page.set_viewport_size({"width": 800, "height": 1180})
    page.wait_for_timeout(1000)  # Plotly's responsive resize
    assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth + 1")
    page.screenshot(path=str(screenshots / "compare-tablet.png"), full_page=False)


def test_a_label_with_html_is_text(page, app_server, screenshots):
    _open_form(page)
    page.fill("#f-label", HTML_LABEL)
    page.fill("#f-duration_s", "1.7")
    _set_nodes(page)
    _solve_on_form(page)
    assert page.inner_text("#result .solve-label") == HTML_LABEL
    page.click("#add-compare")
    assert page.locator("#set-list li .solve-label").all_inner_texts() == [HTML_LABEL]
    page.click("#open-compare")
    page.wait_for_selector("body[data-ready='compare']", timeout=60_000)
    assert page.locator("#solve-list .solve-label").all_inner_texts() == [HTML_LABEL]
    assert page.locator("table.summary thead .solve-label").text_content() == HTML_LABEL
    # Plotly shows the (server-escaped) name as text too
    legend = page.locator("[data-figure='torque_Nm'] .legend .legendtext").all_text_contents()
    assert [t for t in legend if t != "literature range"] == [HTML_LABEL]
    assert page.locator("main img, main b").count() == 0
    assert page.evaluate("window.__xss") is None
    assert not _real_errors(page), page.errors


def test_keyboard_only_and_no_internet(page, app_server, screenshots):
    _open_form(page)
    # every input, select and button is reachable by Tab, in order, and each input has a label
    unlabelled = page.evaluate("""() => [...document.querySelectorAll('input, select')]
        .filter(i => !i.labels || i.labels.length === 0).map(i => i.id)""")
    assert unlabelled == []
    seen = set()
    for _ in range(80):
        page.keyboard.press("Tab")
        seen.add(
            page.evaluate(
                "document.activeElement.id || document.activeElement.className || "
                "document.activeElement.tagName"
            )
        )
    for fid in (
        "f-label",
        "f-duration_s",
        "f-seat_height_pct",
        "f-knee_effort_weight",
        "f-knee_strength_pct",
        "f-trunk_flexion_deg",
        "f-body_mass_kg",
        "f-body_height_m",
        "submit",
    ):
        assert fid in seen, (fid, seen)
    # the focus is visible: an outline on the focused field
    page.focus("#f-duration_s")
    outline = page.evaluate("getComputedStyle(document.activeElement).outlineStyle")
    assert outline not in ("none", ""), outline
    # submit from the keyboard: Enter in a field
    page.fill("#f-duration_s", "2.1")
    page.fill("#f-label", "keyboard")
    page.focus(
        "#f-num_nodes"
    )  # inside the collapsed group: focusing opens nothing, so open it from the keyboard
    page.focus("#group-advanced summary")
    page.keyboard.press("Enter")
    page.fill("#f-num_nodes", str(NODES))
    page.keyboard.press("Enter")
    page.wait_for_selector("#result:not([hidden]) .result-title", timeout=120_000)
    assert page.inner_text("#result .solve-label") == "keyboard"
    # plotly.js comes from the app, cached; nothing came from the internet
    r = httpx.get(f"{app_server.base_url}/static/plotly.min.js")
    assert r.status_code == 200 and "max-age" in r.headers["cache-control"] and len(r.content) > 500_000
    assert (
        httpx.get(
            f"{app_server.base_url}/static/plotly.min.js", headers={"If-None-Match": r.headers["etag"]}
        ).status_code
        == 304
    )
    assert not [e for e in page.errors if e.startswith("external")], page.errors
    # a tablet in portrait: one column, nothing wider than the screen
    page.set_viewport_size({"width": 800, "height": 1180})
    page.goto("/")
    page.wait_for_selector("body[data-presets='ready']")
    assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth + 1")
    page.screenshot(path=str(screenshots / "form-tablet.png"), full_page=True)


@pytest.mark.parametrize(
    "path", ["/static/../app/main.py", "/static/%2e%2e/pyproject.toml", "/static/nope.js"]
)
def test_static_files_stay_inside_the_frontend(app_server, path):
    r = httpx.get(app_server.base_url + path)
    assert r.status_code == 404


def test_compare_page_without_ids_points_to_the_form(page):
    page.goto("/compare")
    page.wait_for_selector("body[data-ready='empty']")
    assert page.locator("#status a[href='/']").count() == 1
    assert json.loads(page.evaluate("JSON.stringify(localStorage.getItem('sts.compare.v1'))")) is None
