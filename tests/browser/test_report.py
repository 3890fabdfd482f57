"""The report to print, in real Chromium: laid out for A4, printed to PDF by Chromium itself, its pages rendered to
PNG (pypdfium2) for looking at; the PDF's text carries the plain-words summary and the provenance."""

from __future__ import annotations

import time

import httpx
import pytest

from .conftest import NODES


def _solved(app_server, bodies):
    with httpx.Client(base_url=app_server.base_url, timeout=30) as c:
        ids = [c.post("/api/v1/solves", json={"num_nodes": NODES, **b}).json()["id"] for b in bodies]
        deadline = time.monotonic() + 120
        while any(c.get(f"/api/v1/solves/{i}").json()["status"] != "finished" for i in ids):
            assert time.monotonic() < deadline
            time.sleep(0.2)
        cmp = c.get("/api/v1/compare", params={"ids": ",".join(ids)}).json()
    return ids, cmp


@pytest.mark.parametrize("bodies", [
    [{"duration_s": 1.6, "label": "report one"}],
    [{"duration_s": 1.2, "label": "report quick"}, {"duration_s": 2.2, "label": "report slow"}],
], ids=["one", "comparison"])
def test_the_report_prints_to_a4_pdf(page, app_server, screenshots, bodies, tmp_path):
    import pypdfium2 as pdfium  # a locked test dependency: missing, the test fails (it used to skip)
    ids, cmp = _solved(app_server, bodies)
    page.goto(f"/report?ids={','.join(ids)}")
    page.wait_for_selector("body[data-ready='report']", timeout=60_000)
    assert page.locator("#report-sticks figure").count() >= 4  # start, the phase events, standing
    assert page.locator(".report-plot").count() == 4
    name = "report-" + ("one" if len(ids) == 1 else "comparison")
    pdf = tmp_path / f"{name}.pdf"
    page.emulate_media(media="print")
    page.pdf(path=str(pdf), format="A4", print_background=True, prefer_css_page_size=True)
    doc = pdfium.PdfDocument(str(pdf))
    assert 1 <= len(doc) <= 8, len(doc)
    text = ""
    for i, pg in enumerate(doc):
        w, h = pg.get_size()
        assert abs(w - 595) < 3 and abs(h - 842) < 3  # A4 portrait, in points
        pg.render(scale=1.2).to_pil().save(screenshots / f"{name}-page{i + 1}.png")
        text += pg.get_textpage().get_text_range()
    flat = " ".join(text.split())
    first = cmp["summary"]["solves"][0]["sentences"][0]
    assert " ".join(first.split()[:6]) in flat  # the plain words, as the API made them
    assert "Provenance" in flat and ids[0][:16] in flat.replace(" ", "")
    assert "Print or save as PDF" not in flat  # the screen-only button stays off the paper
    assert not page.errors, page.errors
