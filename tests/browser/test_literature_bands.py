"""Literature bands on the form's result plot, in real Chromium (issue 12): peak knee and hip extensor torque (N·m/kg
per leg, drawn doubled on the plot of both legs summed) and seat-off (% of the movement), each naming its range and
source on hover. One source: app/literature.py, served by GET /api/v1/literature; the browser holds no copy.
"""

from __future__ import annotations

import re

import httpx

from app.literature import LEGS, PEAK_EXTENSOR_PER_LEG, SEAT_OFF_PCT
from tests.support.processes import REPO

from .conftest import NODES

BAND_TRACES = (
    "gd => gd.data.filter(t => t.meta === 'literature band').map(t => ({name: t.name, x: t.x, y: t.y}))"
)


def _hover_at(page, x: float, y: float) -> str:
    """Move the mouse to data point (x, y) of the result plot; the hover label's text."""
    page.locator("#result-plot").scroll_into_view_if_needed()
    page.wait_for_function(  # the result scrolls into view smoothly: wait until the plot stands still
        """() => { const y = document.getElementById("result-plot").getBoundingClientRect().top;
          const still = window.__lastTop === y; window.__lastTop = y; return still; }""",
        polling=100,
    )
    point = page.eval_on_selector(
        "#result-plot",
        """(gd, [x, y]) => { const f = gd._fullLayout, r = gd.getBoundingClientRect();
          return [r.left + f.xaxis._offset + f.xaxis.l2p(x), r.top + f.yaxis._offset + f.yaxis.l2p(y)]; }""",
        [x, y],
    )
    page.mouse.move(0, 0)
    page.mouse.move(*point)
    page.wait_for_selector("#result-plot .hoverlayer .hovertext", timeout=5_000)
    # one line per <tspan>: joined with spaces, as the lines were wrapped at spaces
    return " ".join(page.locator("#result-plot .hoverlayer .hovertext tspan.line").all_text_contents())


def test_the_route_serves_app_literature(app_server):
    body = httpx.get(f"{app_server.base_url}/api/v1/literature", timeout=10).json()
    for joint, band in PEAK_EXTENSOR_PER_LEG.items():
        got = body["peak_extensor_torque_per_leg"][joint]
        assert (got["low"], got["high"], got["source"], got["text"]) == (
            band.low,
            band.high,
            band.source,
            band.text(),
        )
        assert (got["both_legs"]["low"], got["both_legs"]["high"]) == (LEGS * band.low, LEGS * band.high)
    seat = body["seat_off_pct"]
    assert (seat["low"], seat["high"], seat["source"]) == (
        SEAT_OFF_PCT.low,
        SEAT_OFF_PCT.high,
        SEAT_OFF_PCT.source,
    )


def test_the_result_plot_shows_the_bands_with_their_sources(page, app_server, screenshots):
    page.goto("/")
    page.wait_for_selector("body[data-presets='ready']")
    page.fill("#f-duration_s", "1.5")
    page.fill("#f-label", "bands")
    page.locator("#group-advanced summary").click()
    page.fill("#f-num_nodes", str(NODES))
    page.click("#submit")
    page.wait_for_selector("#result-plot[data-drawn='true']", state="attached", timeout=120_000)
    bands = {t["name"]: t for t in page.eval_on_selector("#result-plot", BAND_TRACES)}
    knee, hip = PEAK_EXTENSOR_PER_LEG["knee"], PEAK_EXTENSOR_PER_LEG["hip"]
    assert sorted(bands) == ["literature: hip peak", "literature: knee peak", "literature: seat-off"]
    for name, band in (("literature: knee peak", knee), ("literature: hip peak", hip)):
        ys = bands[name]["y"]
        assert (min(ys), max(ys)) == (LEGS * band.low, LEGS * band.high), name  # both legs: doubled
        assert (min(bands[name]["x"]), max(bands[name]["x"])) == (0, 100), name
    xs = bands["literature: seat-off"]["x"]
    assert (min(xs), max(xs)) == (SEAT_OFF_PCT.low, SEAT_OFF_PCT.high)

    # hover: where only one band is (the knee's top, the hip's bottom, seat-off above the curves)
    knee_only = (LEGS * hip.high + LEGS * knee.high) / 2
    hip_only = (LEGS * hip.low + LEGS * knee.low) / 2
    top = max(bands["literature: seat-off"]["y"])
    at = {
        "knee": (97, knee_only),
        "hip": (97, hip_only),
        "seat_off": ((SEAT_OFF_PCT.low + SEAT_OFF_PCT.high) / 2, 0.98 * top),
    }
    said = {}
    for key, (x, y) in at.items():
        said[key] = _hover_at(page, x, y)
        page.locator("#result .result-grid").screenshot(path=str(screenshots / f"form-literature-{key}.png"))
    for key, band in (("knee", knee), ("hip", hip), ("seat_off", SEAT_OFF_PCT)):
        text = " ".join(said[key].split())
        assert band.source in text and band.text() in text, (key, text)
    assert LEGS * knee.low == 1.44 and "1.44-1.80 N·m/kg" in said["knee"]  # the doubling, said as drawn
    assert not page.errors, page.errors


def test_the_browser_holds_no_copy_of_the_numbers():
    """The sources and the ranges appear in app/literature.py, never in the frontend's files."""
    bands = [*PEAK_EXTENSOR_PER_LEG.values(), SEAT_OFF_PCT]
    names = {w for b in bands for w in re.findall(r"[A-Z][a-z]+ \d{4}", b.source)}  # "Turcot 2012", ...
    numbers = {b.text() for b in bands} | {f"{b.low:g}" for b in bands if b.low != int(b.low)}
    assert names and numbers
    for path in (REPO / "frontend").rglob("*"):
        if path.suffix not in (".js", ".html", ".css", ".json") or "vendor" in path.parts:
            continue
        text = path.read_text(encoding="utf-8")
        found = [s for s in names | numbers if s in text]
        assert not found, (path, found)
