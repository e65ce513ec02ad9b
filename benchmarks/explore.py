"""Responsiveness of the browser explorer (issue 14, item 3); not a test.

Starts ``tendril explore --port 0 --no-browser``, opens the page at the defaults (the paper's rod,
mu = -0.1) in headless Chromium (Playwright, Debian's chromium, WebGL by SwiftShader), warms up, then
moves the mu slider 50 times, one key step at a time, alternately right and left (so the view stays at
the defaults; with ``--drag`` always right, a one-way drag in which every move is a new orbit solved
warm from the last one, mu -0.1 -> -0.04), waiting each time until the new picture is drawn and then ``--pause`` seconds (default
0.3: each move starts on an idle page; with 0 the next move competes with the software renderer's work
on the last frame, which is what a fast drag does).  The latency of a move is measured in
the page: from the slider's input event to the frame after all views were redrawn
(``window.__tendril.latencies``), split into the request (of which the server's computation, and the
wait for the answer and its transfer as the browser's Resource Timing sees them), decoding, the 3-D
view, the 2-D views and the frame.  On a loaded machine the wall-clock times mostly say how long each
part waited for a core, so the processor time each process used per move (from /proc, the pauses
included) is printed too: the server (with its computing process), Chromium's renderer (the page's
scripts, layout) and its GPU process (without a GPU: SwiftShader rasterising, compositing and drawing
the WebGL view).

Baseline, in this process: the server's own work for the same 50 views (``Explorer.view``: the warm
started perversion, the 3-D rod, its mesh, contact, the plane, the profiles, the spring law), so the
ratio says what the browser, the transfer and the drawing add.

Usage: ``.venv/bin/python benchmarks/explore.py [--moves 50] [--pause 0.3] [--drag] [--screenshot docs/gallery/explore.png]``
"""

from __future__ import annotations

import argparse
import os
import select
import shutil
import signal
import statistics
import subprocess
import sys
import time

from tendril.explore.compute import Explorer
from tendril.explore.params import parse_view

CHROMIUM = os.environ.get("TENDRIL_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"


def quantiles(x: list[float]) -> tuple[float, float, float]:
    q = statistics.quantiles(x, n=10, method="inclusive")
    return statistics.median(x), q[8], max(x)


def _tree(root: int) -> dict[int, str]:
    """pid -> command line of ``root`` and all its descendants (Linux /proc)."""
    parent: dict[int, int] = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    parent[int(d)] = int(f.read().rsplit(")", 1)[1].split()[1])
            except OSError:
                continue
    out, todo = {}, [root]
    while todo:
        pid = todo.pop()
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                out[pid] = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        todo += [c for c, p in parent.items() if p == pid]
    return out


def cpu_seconds(server: int) -> dict[str, float]:
    """Processor seconds used so far by the server's processes and by Chromium's, by kind."""
    out = {"server": 0.0, "renderer": 0.0, "gpu": 0.0, "browser, other": 0.0}
    tick = os.sysconf("SC_CLK_TCK")
    server_tree = _tree(server)
    for pid, cmd in {**_tree(os.getpid()), **server_tree}.items():
        if pid == os.getpid():
            continue
        kind = ("server" if pid in server_tree else "renderer" if "--type=renderer" in cmd
                else "gpu" if "--type=gpu-process" in cmd else "browser, other" if "chrom" in cmd else None)
        if kind is None:
            continue
        try:
            with open(f"/proc/{pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        out[kind] += (int(fields[11]) + int(fields[12])) / tick
    return out


#: The browser's Resource Timing of each view request: the wait for the answer's first byte and its transfer.
RESOURCE_TIMING = """performance.getEntriesByType("resource").filter(e => e.name.includes("/api/view?")).map(e => ({
  start: e.startTime, wait: e.responseStart - e.startTime, transfer: e.responseEnd - e.responseStart,
  end: e.responseEnd, bytes: e.encodedBodySize, app: (e.serverTiming.find(t => t.name === "app") || {}).duration }))"""


def request_split(phases: list[dict], timing: list[dict]) -> str:
    """The request phase split by the Resource Timing of each move's request (one request per move):
    before it (the input event to fetch()), the wait for the answer's first byte (of which the server's
    application, from its Server-Timing header), its transfer, and after it (reading the JSON and
    waiting for the page's main thread)."""
    if len(timing) != len(phases) or not all("at" in ph for ph in phases):
        return f"    ({len(timing)} requests for {len(phases)} moves, or a page without the times: no split of the request)"
    before = [t["start"] - ph["at"] for ph, t in zip(phases, timing, strict=True)]
    after = [ph["at"] + ph["fetch"] - t["end"] for ph, t in zip(phases, timing, strict=True)]
    med = statistics.median
    app = [t["app"] for t in timing if t.get("app") is not None]
    in_app = f" (in the server's application {med(app):.1f} ms)" if app else ""
    return (f"    request: before it {med(before):.1f} ms, wait for the answer {med(t['wait'] for t in timing):.1f} ms{in_app}, "
            f"transfer {med(t['transfer'] for t in timing):.1f} ms ({med(t['bytes'] for t in timing) / 1e3:.0f} kB), "
            f"after it {med(after):.1f} ms")


def baseline(mus: list[str]) -> list[float]:
    """Milliseconds of Explorer.view for each mu (after one warm-up view)."""
    ex = Explorer()
    ex.view(parse_view({"mu": mus[0]}))
    out = []
    for mu in mus:
        t0 = time.perf_counter()
        ex.view(parse_view({"mu": mu}))
        out.append(1e3 * (time.perf_counter() - t0))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--moves", type=int, default=50)
    ap.add_argument("--pause", type=float, default=0.3, help="seconds between a new picture and the next move")
    ap.add_argument("--drag", action="store_true", help="move one way (each move a new orbit)")
    ap.add_argument("--screenshot", help="save a screenshot of the page at the defaults there")
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    proc = subprocess.Popen([sys.executable, "-m", "tendril", "explore", "--port", "0", "--no-browser"],
                            stdout=subprocess.PIPE, text=True)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        assert proc.stdout is not None and ready
        url = proc.stdout.readline().split()[2]
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM,
                                        args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(url)
            done = "() => window.__tendril && window.__tendril.seq > 0 && window.__tendril.done === window.__tendril.seq"
            page.wait_for_function(done, timeout=60_000)
            slider = page.locator("#s-mu")
            mus = []
            for i in range(10 + args.moves):
                if i == 10:
                    page.evaluate("window.__tendril.latencies = []; window.__tendril.phases = []; "
                                  "performance.clearResourceTimings()")
                    cpu0 = cpu_seconds(proc.pid)
                slider.press("ArrowRight" if args.drag or i % 2 == 0 else "ArrowLeft")
                page.wait_for_function(done, timeout=30_000)
                time.sleep(args.pause)
                if i >= 10:
                    mus.append(page.locator("#v-mu").input_value())
            cpu1 = cpu_seconds(proc.pid)
            lat = page.evaluate("window.__tendril.latencies")
            phases = page.evaluate("window.__tendril.phases")
            timing = page.evaluate(RESOURCE_TIMING)
            if args.screenshot:
                page.goto(url)
                page.wait_for_function(done, timeout=60_000)
                page.screenshot(path=args.screenshot)
            browser.close()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(20)
    base = baseline(mus)
    p50, p90, pmax = quantiles(lat)
    b50, b90, _ = quantiles(base)
    how = "one way, step by step" if args.drag else "+- one step"
    print(f"explorer, {len(lat)} slider moves at the defaults (K = 1, Lambda = 1, Gamma = 0.75, mu = -0.1 {how}), "
          f"{args.pause:g} s apart, load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"  browser latency (input -> new picture): p50 {p50:.0f} ms, p90 {p90:.0f} ms, max {pmax:.0f} ms "
          f"(target p50 <= 100 ms)")
    for k in ("fetch", "server", "decode", "rod3d", "plots2d", "frame"):
        print(f"    {k:>8}: median {statistics.median(ph[k] for ph in phases):6.1f} ms")
    print(request_split(phases, timing))
    print("  processor time per move (pauses included): " + ", ".join(
        f"{k} {1e3 * (cpu1[k] - cpu0[k]) / args.moves:.0f} ms" for k in cpu1))
    print(f"  baseline, Explorer.view in this process: p50 {b50:.1f} ms, p90 {b90:.1f} ms")
    print(f"  ratio browser / baseline (medians): {p50 / b50:.1f}x")


if __name__ == "__main__":
    main()
