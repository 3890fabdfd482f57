"""The form's progress in human terms, in real Chromium: words not IPOPT jargon, a bar that only moves forward, the
IPOPT details folded away, and the finished state with the whole solve's iterations and time."""

from __future__ import annotations

import httpx

from .conftest import NODES

RECORD = """
window.__bar = [];
new MutationObserver(() => {
  const bar = document.querySelector('#progress-bar');
  if (bar) window.__bar.push([Number(bar.value), document.querySelector('#progress-text').textContent]);
}).observe(document, {subtree: true, attributes: true, attributeFilter: ['value'], childList: true,
                      characterData: true});
"""


def test_progress_moves_forward_in_words(page, app_server, screenshots):
    page.add_init_script(RECORD)
    page.goto("/")
    page.wait_for_selector("body[data-presets='ready']")
    # a scenario of its own: solved now, not from the cache
    page.fill("#f-duration_s", "2.15")
    page.fill("#f-seat_height_pct", "92")
    page.fill("#f-label", "progress")
    page.locator("#group-advanced summary").click()
    page.fill("#f-num_nodes", str(NODES))
    page.click("#submit")
    page.wait_for_selector("#result:not([hidden]) .result-title", timeout=120_000)
    seen = page.evaluate("window.__bar")
    values = [v for v, _ in seen]
    assert values == sorted(values), values
    texts = {t for _, t in seen}
    assert not [t for t in texts if "IPOPT iteration " in t or "stage " in t], texts
    assert page.locator("#progress-details").get_attribute("open") is None  # the IPOPT details are folded
    events = int(page.get_attribute("#progress", "data-progress-events"))
    final = page.inner_text("#progress-text")
    res = httpx.post(
        f"{app_server.base_url}/api/v1/solves",
        json={"duration_s": 2.15, "seat_height_pct": 92, "num_nodes": NODES, "label": "progress"},
    ).json()["result"]
    total = res["solver"].get("iterations_total") or res["solver"]["iterations_all_starts"]
    assert final == f"Finished in {res['solver']['wall_time_s']:.2f} s: {total} IPOPT iterations in all", (
        final
    )
    # the solver names its activities: the coarse grid's solve in words, never IPOPT's
    coarse = min(NODES, res["solver"]["settings"]["coarse_nodes"])
    assert events > 0 and f"Finding the rise on a coarse grid ({coarse} nodes)…" in texts, texts
    assert page.eval_on_selector("#progress-bar", "b => b.value") == 1
    page.locator("#run").screenshot(path=str(screenshots / "progress-finished.png"))
