"""Comparison benchmark: server time of GET /api/v1/compare for 1, 4 and 12 solves, and the /compare page in Chromium.

    STS_CACHE_DIR=$PWD/.sts-cache python bench/compare.py [--repeats 5] [--no-browser] [--before REV] [--trace DIR]

Solves 12 scenarios in this process once (100 nodes; the results are kept in STS_CACHE_DIR/bench-compare-*.json
for the next run), starts a private redis-server holding them and one uvicorn process (no worker: every solve is
finished), then
- build: the figures built in this process (`app.figures.compare_figures`), median of --repeats, no cache;
- first GET: the first request for a set of ids (nothing cached), as the client sees it on loopback;
- again GET: the same set asked again (the figure cache, when the app has one);
- page: /compare for the paper's duration experiment (4 solves) in headless Chromium (a fresh browser context each
  time: no HTTP or code cache), from the navigation's start until the first figure is drawn
  (`body[data-first-figure]`) and until all are (`body[data-ready=compare]`), as the page itself sees it
  (performance.now() when the attribute is set), median of --repeats loads; the server's figure cache is cold for
  the first load only.
--before REV serves the tree of a git revision too (git archive; same Redis, its own uvicorn) and interleaves the
page loads of the two, so that both see the same machine load: compare them by the ratio on a shared machine.
--trace DIR adds one traced load per server (Chromium's performance timeline, saved as JSON: open it in DevTools'
Performance panel) and prints where the main thread spent its time.
Target (issue 12): 12 solves under 0.3 s of server time; the duration page's figures within 1.5 s.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ.setdefault("STS_CACHE_DIR", str(REPO / ".sts-cache"))

from worker.serve import free_port, wait_for_port  # noqa: E402  (after the path: run as a script)

SCENARIOS = [
    {"duration_s": 1.0, "label": "duration 1 s"},
    {"duration_s": 1.3, "label": "duration 1.3 s"},
    {"duration_s": 1.8, "label": "duration 1.8 s"},
    {"duration_s": 2.3, "label": "duration 2.3 s"},
    {"knee_effort_weight": 5, "label": "knee effort weight 5"},
    {"knee_effort_weight": 20, "label": "knee effort weight 20"},
    {"seat_height_pct": 80, "label": "seat height 80 %"},
    {"seat_height_pct": 120, "label": "seat height 120 %"},
    {"trunk_flexion_deg": 30, "label": "initial trunk flexion 30 deg"},
    {"duration_s": 1.3, "seat_height_pct": 80, "knee_effort_weight": 5, "label": "low seat, weak knee"},
    {"knee_strength_pct": 50, "label": "knee strength 50 %"},
    {"assist_knee_pct": 30, "label": "knee assisted 30 %"},
]


CHROMIUM = os.environ.get("STS_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run"]


def results() -> list[dict]:
    from solver.api import solve
    from solver.scenario import Scenario
    from solver.version import MODEL_VERSION

    path = Path(os.environ["STS_CACHE_DIR"]) / f"bench-compare-{MODEL_VERSION}.json"
    if path.exists():
        return json.loads(path.read_text())
    out = [solve(Scenario(**s)).to_dict() for s in SCENARIOS]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, allow_nan=False))
    return out


def build_times(res: list[dict], repeats: int) -> dict[int, float]:
    from app.figures import compare_figures
    from solver.result import Result

    typed = [Result.from_dict(r) for r in res]  # the figures read the typed result, as the route passes it
    out = {}
    for n in (1, 4, 12):
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            json.dumps(compare_figures(typed[:n]))
            times.append(time.perf_counter() - t0)
        out[n] = statistics.median(times)
    return out


# Recorded in the page itself (performance.now(), from the navigation's start): the frame after the page says a
# figure is drawn. The same definition for every revision of the page, and none of Playwright's own latency: its
# wait_for_selector answers only when the page's main thread is free, up to 0.7 s after the first figure showed
# while the others were being drawn. The user-timing marks show in a Chromium trace.
PAGE_PROBE = """
(() => {
  const seen = (window.__stsTimes = {});
  // the time of the frame that shows it: the first animation frame after the page says it is drawn
  const at = (key) => requestAnimationFrame(() => {
    seen[key] = performance.now();
    performance.mark(`sts:${key}`);
  });
  const check = () => {
    const b = document.body;
    if (!b) return;
    if (b.dataset.firstFigure === "drawn" && !seen.firstAsked) { seen.firstAsked = true; at("first"); }
    if (b.dataset.ready === "compare" && !seen.allAsked) { seen.allAsked = true; at("all"); }
  };
  new MutationObserver(check).observe(document, { attributes: true, subtree: true,
    attributeFilter: ["data-first-figure", "data-ready"] });
})();
"""
TRACE_CATEGORIES = [
    "devtools.timeline",
    "disabled-by-default-devtools.timeline",
    "v8.execute",
    "blink.user_timing",
    "loading",
    "disabled-by-default-v8.cpu_profiler",
]


def load_page(browser, base: str, ids: list[str], trace: Path | None = None) -> dict:
    """One load of /compare in a fresh context (no HTTP or code cache): times in s from the navigation's start,
    the resources' timings, and a Chromium trace when asked."""
    ctx = browser.new_context(base_url=base, viewport={"width": 1366, "height": 900})
    ctx.add_init_script(PAGE_PROBE)
    page = ctx.new_page()
    if trace is not None:
        browser.start_tracing(page=page, path=str(trace), categories=TRACE_CATEGORIES)
    page.goto("/compare?ids=" + ",".join(ids))
    page.wait_for_function(
        "() => window.__stsTimes && window.__stsTimes.all !== undefined", timeout=60_000, polling=50
    )
    out = page.evaluate(
        """() => ({ first: __stsTimes.first / 1000, all: __stsTimes.all / 1000,
          resources: performance.getEntriesByType("resource").map((e) => [new URL(e.name).pathname,
            Math.round(e.startTime), Math.round(e.responseEnd)]) })"""
    )
    if trace is not None:
        browser.stop_tracing()
    ctx.close()
    return out


def page_times(bases: dict[str, str], ids: list[str], repeats: int, trace_dir: Path | None = None) -> dict:
    """Each server's page loaded `repeats` times, the servers interleaved load by load (a loaded machine slows
    both alike); the first load of each finds its server's figure cache cold. With trace_dir, one more traced
    load per server (warm), summarised."""
    from playwright.sync_api import sync_playwright

    times: dict[str, list[tuple[float, float]]] = {name: [] for name in bases}
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        for _ in range(repeats):
            for name, base in bases.items():
                t = load_page(browser, base, ids)
                times[name].append((t["first"], t["all"]))
        if trace_dir is not None:
            trace_dir.mkdir(parents=True, exist_ok=True)
            for name, base in bases.items():
                path = trace_dir / f"compare-{name}.json"
                t = load_page(browser, base, ids, trace=path)
                print(
                    f"\n--- {name}: traced load, first figure {t['first']:.2f} s, all {t['all']:.2f} s; {path}"
                )
                print("resources (path, start ms, end ms):")
                for r in t["resources"]:
                    print(f"  {r[0][:60]:60s} {r[1]:6d} {r[2]:6d}")
                print(summarize_trace(path))
        browser.close()
    return times


def summarize_trace(path: Path, top: int = 18) -> str:
    """Where the page's main thread spent its time until all figures were drawn: the busy time by kind (Chromium's
    timeline events) and the functions with the most time on the stack (its CPU profile samples). Plotly's
    bundle is minified, but its methods keep their property names (doAutoMargin, drawLabels, supplyDefaults)."""
    events = json.loads(path.read_text())["traceEvents"]
    mark_events = [e for e in events if e.get("name", "").startswith("sts:")]
    marks = {e["name"]: e["ts"] for e in mark_events}
    last = max(mark_events, key=lambda e: e["ts"])
    pid, tid = last["pid"], last["tid"]  # the page's main thread
    t0 = (
        last["ts"] - 1000 * last["args"]["data"]["startTime"]
    )  # the navigation's start (performance.now() = 0)
    t1 = marks["sts:all"]
    mine = [
        e
        for e in events
        if e.get("pid") == pid and e.get("tid") == tid and e.get("ph") == "X" and t0 <= e["ts"] <= t1
    ]
    tasks = [e for e in mine if e["name"] == "RunTask"]
    busy = sum(e["dur"] for e in tasks) / 1000
    kinds = {
        "evaluate plotly.min.js": lambda e: (
            e["name"] == "EvaluateScript" and "plotly" in e.get("args", {}).get("data", {}).get("url", "")
        ),
        "style and layout": lambda e: e["name"] in ("UpdateLayoutTree", "Layout"),
        "paint and composite": lambda e: e["name"] in ("Paint", "PrePaint", "Layerize", "UpdateLayer"),
        "garbage collection": lambda e: e["name"] in ("MinorGC", "MajorGC"),
        "parse HTML": lambda e: e["name"] == "ParseHTML",
    }
    lines = [
        f"main thread from navigation to all figures drawn ({(t1 - t0) / 1000:.0f} ms): busy {busy:.0f} ms "
        f"in {len(tasks)} tasks"
    ]
    for kind, match in kinds.items():
        lines.append(f"  {kind:28s} {sum(e['dur'] for e in mine if match(e)) / 1000:7.1f} ms")
    long_tasks = [e for e in tasks if e["dur"] > 30_000]
    lines.append(
        "  long tasks (> 30 ms), start ms:duration ms: "
        + ", ".join(f"{(e['ts'] - t0) / 1000:.0f}:{e['dur'] / 1000:.0f}" for e in long_tasks)
    )
    lines.append(
        "time on the stack (CPU profile, inclusive; the page's functions and Plotly's named methods):"
    )
    for name, ms in _profile_inclusive(events, pid, tid, t0, t1)[:top]:
        lines.append(f"  {ms:7.1f} ms  {name}")
    for name, ts in sorted(marks.items(), key=lambda kv: kv[1]):
        lines.append(f"  mark {name} at {(ts - t0) / 1000:.0f} ms")
    return "\n".join(lines)


def _profile_inclusive(
    events: list[dict], pid: int, tid: int, t0: float, t1: float
) -> list[tuple[str, float]]:
    """Inclusive time per named function from the main thread's CPU profile samples between t0 and t1 (µs)."""
    profile_id = next(
        (
            e["id"]
            for e in events
            if e.get("name") == "Profile" and (e.get("pid"), e.get("tid")) == (pid, tid)
        ),
        None,
    )
    start = next(
        (
            e["args"]["data"]["startTime"]
            for e in events
            if e.get("name") == "Profile" and e.get("id") == profile_id and e.get("pid") == pid
        ),
        None,
    )
    nodes: dict[int, dict] = {}
    parent: dict[int, int] = {}
    samples: list[tuple[int, float]] = []
    now = float(start or 0)
    for e in events:
        if e.get("name") != "ProfileChunk" or e.get("id") != profile_id or e.get("pid") != pid:
            continue
        data = e["args"]["data"]
        profile = data.get("cpuProfile", {})
        for n in profile.get("nodes", []):
            nodes[n["id"]] = n
            if "parent" in n:
                parent[n["id"]] = n["parent"]
            for c in n.get("children", []):
                parent[c] = n["id"]
        for s, dt in zip(profile.get("samples", []), data.get("timeDeltas", []), strict=False):
            now += dt
            samples.append((s, now))
    total: dict[str, float] = {}
    for (s, ts), (_, nxt) in zip(samples, samples[1:], strict=False):
        if not t0 <= ts <= t1:
            continue
        seen = set()
        x: int | None = s
        while x is not None:
            name = _frame_name(nodes[x]["callFrame"])
            if name and name not in seen:
                seen.add(name)
                total[name] = total.get(name, 0.0) + (nxt - ts) / 1000
            x = parent.get(x)
    return sorted(total.items(), key=lambda kv: -kv[1])


def _frame_name(frame: dict) -> str | None:
    """A readable name: the page's own functions with their file, Plotly's methods by their property name; the
    minified one- and two-letter names and the profiler's pseudo frames are left out."""
    fn, url = frame.get("functionName", ""), frame.get("url", "")
    short = fn.rsplit(".", 1)[-1]
    if not url or len(short) <= 3 or fn.startswith("("):
        return None
    return f"{short} ({url.rsplit('/', 1)[-1]})" if "plotly" not in url else f"plotly {short}"


def export_revision(rev: str, into: Path) -> Path:
    """The tree of `rev` (app, frontend, solver...) exported with git archive: a second server to compare with."""
    into.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "archive", rev], cwd=REPO, check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into


def start_api(cwd: Path, env: dict[str, str], port: int) -> subprocess.Popen:
    proc = subprocess.Popen(
        [sys.executable, "-m", "uvicorn", "app.main:app", "--host", "127.0.0.1", "--port", str(port)]
        + ["--no-access-log", "--log-level", "warning"],
        cwd=cwd,
        env=dict(env, PYTHONPATH=str(cwd)),
    )
    assert wait_for_port("127.0.0.1", port, 30, proc), f"uvicorn did not start in {cwd}"
    return proc


def get_times(base: str, ids: list[str], repeats: int) -> list[str]:
    out = []
    with httpx.Client(base_url=base, timeout=120) as c:
        c.get("/api/v1/health")
        for n in (1, 4, 12):
            q = {"ids": ",".join(ids[:n])}
            t0 = time.perf_counter()
            first = c.get("/api/v1/compare", params=q)
            t_first = time.perf_counter() - t0
            first.raise_for_status()
            again = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                c.get("/api/v1/compare", params=q).raise_for_status()
                again.append(time.perf_counter() - t0)
            out.append(
                f"  {n:>2} solves  first {t_first:.3f} s  again median {statistics.median(again):.3f} s  "
                f"({len(first.content) / 1e6:.2f} MB)"
            )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-browser", action="store_true")
    ap.add_argument("--no-build", action="store_true", help="skip the in-process build timing")
    ap.add_argument(
        "--before",
        metavar="REV",
        help="also serve the tree of git revision REV (exported with git archive) and measure both side by side, "
        "loads interleaved, with the ratios",
    )
    ap.add_argument(
        "--trace",
        metavar="DIR",
        type=Path,
        help="one more (warm) page load per server with a Chromium trace saved in DIR, and where its main thread "
        "spent the time",
    )
    args = ap.parse_args()
    import tempfile

    import redis

    from worker.serve import start_redis
    from worker.store import write_result

    res = results()
    ids = [r["scenario_id"] for r in res]
    if not args.no_build:
        print("build (in process, no cache):")
        for n, t in build_times(res, args.repeats).items():
            print(f"  {n:>2} solves  {t:.3f} s")
    redis_proc, redis_url, *_ = start_redis()
    time.sleep(0.3)
    conn = redis.Redis.from_url(redis_url)

    def store() -> None:
        conn.flushall()
        for r in res:
            write_result(conn, r["scenario_id"], json.dumps(r, allow_nan=False))

    store()
    env = dict(os.environ, STS_REDIS_URL=redis_url)
    trees = {"after": REPO}
    tmp = tempfile.TemporaryDirectory(prefix="sts-bench-before-")
    if args.before:
        trees = {"before": export_revision(args.before, Path(tmp.name)), "after": REPO}
        print(
            f"before = {args.before} ({_rev(args.before)}), after = the working tree ({_rev('HEAD')} + changes)"
        )
    ports = {name: free_port() for name in trees}
    apis = {name: start_api(tree, env, ports[name]) for name, tree in trees.items()}
    bases = {name: f"http://127.0.0.1:{port}" for name, port in ports.items()}
    try:
        for name, base in bases.items():
            print(f"GET /api/v1/compare ({name}; loopback, one uvicorn process):")
            print("\n".join(get_times(base, ids, args.repeats)))
        store()
        if not args.no_browser:
            for name, proc in apis.items():  # a cold figure cache for each page's first load
                proc.terminate()
                proc.wait(timeout=30)
                apis[name] = start_api(trees[name], env, ports[name])
            times = page_times(bases, ids[:4], args.repeats, args.trace)
            print(
                f"\n/compare page, duration experiment (4 solves), from navigation, {args.repeats} loads each:"
            )
            medians = {}
            for name, ts in times.items():
                firsts, alls = [t[0] for t in ts], [t[1] for t in ts]
                medians[name] = (statistics.median(firsts), statistics.median(alls))
                print(
                    f"  {name:>6}: first figure drawn median {medians[name][0]:.2f} s (range {min(firsts):.2f}-"
                    f"{max(firsts):.2f}, cold server {firsts[0]:.2f}), all figures drawn median "
                    f"{medians[name][1]:.2f} s (range {min(alls):.2f}-{max(alls):.2f}, cold server {alls[0]:.2f})"
                )
            if "before" in medians:
                (bf, ba), (af, aa) = medians["before"], medians["after"]
                print(f"  after / before: first figure {af / bf:.2f}, all figures {aa / ba:.2f}")
            print(f"  load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    finally:
        for proc in apis.values():
            proc.terminate()
            proc.wait(timeout=30)
        redis_proc.terminate()
        redis_proc.wait(timeout=10)
        tmp.cleanup()


def _rev(rev: str) -> str:
    return subprocess.run(
        ["git", "rev-parse", "--short", rev], cwd=REPO, capture_output=True, text=True, check=True
    ).stdout.strip()


if __name__ == "__main__":
    main()
