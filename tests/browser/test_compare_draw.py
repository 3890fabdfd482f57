"""The comparison page draws each figure once, in real Chromium (issue 12: the duration experiment's figures within
1.5 s; bench/compare.py measures the time, these tests hold what made it fast):
- no automargin on any axis and the margins as the server set them: plotly.js did not push a margin, so it did not
  redraw the figure (a redraw per figure and per pushed margin was a third of the drawing time);
- no tick-label overflow check ("hide past div" measured every tick label's box on every draw);
- no relayout at load: the time marker is drawn where the slider is (a relayout per figure was another third);
  the marker still follows the slider;
- every module the page imports is preloaded (`<link rel=modulepreload>`), so that none waits for its importer.
"""

from __future__ import annotations

import time

import httpx
import pytest

from .conftest import NODES

# Counts Plotly.relayout calls per figure from the moment plotly.js defines window.Plotly.
RELAYOUT_PROBE = """
(() => {
  const counts = (window.__stsRelayouts = {});
  let plotly;
  Object.defineProperty(window, "Plotly", { configurable: true, get: () => plotly, set: (P) => {
    plotly = P;
    const relayout = P.relayout;
    P.relayout = function (gd, ...rest) {
      const key = gd?.dataset?.figure ?? "?";
      counts[key] = (counts[key] ?? 0) + 1;
      return relayout.call(this, gd, ...rest);
    };
  } });
})();
"""


def solved(app_server, bodies: list[dict]) -> list[str]:
    """Solve the scenarios (NODES nodes) through the API and wait until all are finished; their ids."""
    with httpx.Client(base_url=app_server.base_url, timeout=30) as c:
        ids = [c.post("/api/v1/solves", json={"num_nodes": NODES, **b}).json()["id"] for b in bodies]
        deadline = time.monotonic() + 180
        while any(c.get(f"/api/v1/solves/{i}").json()["status"] != "finished" for i in ids):
            assert time.monotonic() < deadline, "the solves did not finish"
            time.sleep(0.2)
    return ids


@pytest.fixture(scope="module")
def two_ids(app_server) -> list[str]:
    return solved(
        app_server, [{"duration_s": 1.3, "label": "draw 1.3 s"}, {"duration_s": 2.3, "label": "draw 2.3 s"}]
    )


def test_each_figure_is_drawn_once_with_the_servers_margins(page, two_ids, screenshots):
    page.add_init_script(RELAYOUT_PROBE)
    page.goto(f"/compare?ids={','.join(two_ids)}")
    page.wait_for_selector("body[data-ready='compare']", state="attached", timeout=60_000)
    figures = page.eval_on_selector_all(
        "#figures .plot",
        """divs => divs.map((gd) => {
          const full = gd._fullLayout;
          const axes = Object.keys(full).filter((k) => /^[xy]axis\\d*$/.test(k)).map((k) => full[k]);
          return { key: gd.dataset.figure, margin: gd.layout.margin,
            size: { l: full._size.l, r: full._size.r, t: full._size.t, b: full._size.b },
            axes: axes.length, automargin: axes.filter((a) => a.automargin).length,
            overflow: [...new Set(axes.map((a) => a.ticklabeloverflow ?? "allow"))] };
        })""",
    )
    assert len(figures) == 9, [f["key"] for f in figures]
    for f in figures:
        assert f["axes"] >= 2 and f["automargin"] == 0, f
        assert f["overflow"] == ["allow"], f
        # the margins plotly.js drew with are the server's: nothing pushed one, so nothing was redrawn
        assert {k: round(v) for k, v in f["size"].items()} == {k: f["margin"][k] for k in "lrtb"}, f
    assert page.evaluate("window.__stsRelayouts") == {}, "a relayout at load (the time marker?)"
    # the marker is in place all the same, and follows the slider (one relayout per figure, per frame)
    marker = "gd => gd.layout.shapes.filter(s => s.name === 'time marker').map(s => s.x0)"
    assert set(page.eval_on_selector("[data-figure='angle_deg']", marker)) == {0}
    slider = page.locator("#time input[type=range]")
    slider.focus()
    for _ in range(40):
        page.keyboard.press("ArrowRight")  # 0.5 % a step
    page.wait_for_function(
        "() => document.querySelector(\"[data-figure='angle_deg']\").layout.shapes"
        ".filter(s => s.name === 'time marker').every(s => s.x0 === 20)"
    )
    assert page.evaluate("window.__stsRelayouts['angle_deg']") >= 1
    page.locator("#fig-torque_Nm_per_kg").screenshot(path=str(screenshots / "compare-drawn-once.png"))
    assert not page.errors, page.errors


@pytest.mark.parametrize(
    "path", ["/", "/compare?ids=COMPARE", "/report?ids=COMPARE", "/study", "/sensitivity"]
)
def test_every_module_the_page_imports_is_preloaded(page, two_ids, path):
    page.goto(path.replace("COMPARE", ",".join(two_ids)))  # /sensitivity without an id: it computes nothing
    page.wait_for_load_state("load")  # module scripts and their imports run before the load event
    if not path.startswith(("/study", "/sensitivity")):  # these two mark nothing without a study or a solve
        page.wait_for_selector("body[data-ready]", state="attached", timeout=60_000)
        assert page.get_attribute("body", "data-ready") != "error"
    entry = page.eval_on_selector("script[type=module]", "s => new URL(s.src).pathname")
    preloaded = page.eval_on_selector_all(
        "link[rel=modulepreload]", "ls => ls.map((l) => new URL(l.href).pathname)"
    )
    loaded = page.evaluate(
        """() => performance.getEntriesByType("resource").map((e) => new URL(e.name).pathname)
          .filter((p) => p.startsWith("/static/") && p.endsWith(".js") && !p.includes("plotly"))"""
    )
    imported = set(loaded) - {entry}
    assert imported, loaded
    assert set(preloaded) == imported, (sorted(preloaded), sorted(imported))
    assert not page.errors, page.errors  # and the page's modules run (the shared helpers they import exist)
