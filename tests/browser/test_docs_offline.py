"""/docs and /redoc in real Chromium with every request off the app's origin blocked (the `page` fixture aborts
them and records each): the operations must be listed, from files the app serves itself."""

from __future__ import annotations

import httpx


def _operations(app_server) -> list[tuple[str, str, str]]:
    doc = httpx.get(f"{app_server.base_url}/openapi.json").json()
    return [(m.upper(), p, op.get("summary", "")) for p, item in doc["paths"].items() for m, op in item.items()]


def test_swagger_ui_lists_the_operations_offline(page, app_server, screenshots):
    page.goto("/")
    page.click("header nav a[href='/docs']")  # the header's "API" link
    page.wait_for_url("**/docs")
    page.wait_for_selector(".opblock-summary-path", timeout=30_000)
    shown = {(m.strip(), p.strip()) for m, p in zip(
        page.locator(".opblock-summary-method").all_inner_texts(),
        page.locator(".opblock-summary-path").all_inner_texts(), strict=True)}
    wanted = {(m, p) for m, p, _ in _operations(app_server)}
    assert ("POST", "/api/v1/solves") in shown and ("GET", "/api/v1/compare") in shown
    assert wanted <= {(m, p.replace("\u200b", "")) for m, p in shown}
    page.screenshot(path=str(screenshots / "docs-offline.png"))
    assert not page.errors, page.errors


def test_redoc_lists_the_operations_offline(page, app_server, screenshots):
    page.goto("/redoc")
    page.wait_for_selector("[data-section-id^='operation/'], [data-section-id^='tag/']", timeout=30_000)
    text = page.inner_text("body")
    summaries = [s for _, _, s in _operations(app_server) if s]
    assert summaries and all(s in text for s in summaries), [s for s in summaries if s not in text]
    page.screenshot(path=str(screenshots / "redoc-offline.png"))
    assert not page.errors, page.errors


def test_the_docs_pages_name_no_cdn(app_server):
    for path in ("/docs", "/redoc"):
        html = httpx.get(f"{app_server.base_url}{path}").text
        assert "cdn.jsdelivr" not in html and "fonts.googleapis" not in html and "/docs/assets/" in html, path
        assert '"validatorUrl": null' in html or path == "/redoc"
    js = httpx.get(f"{app_server.base_url}/docs/assets/redoc.standalone.js")
    assert js.status_code == 200 and b"cdn.redoc.ly" not in js.content
    assert httpx.get(f"{app_server.base_url}/docs/assets/..%2Fcore.py").status_code == 404
