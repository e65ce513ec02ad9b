"""Responsiveness of the browser explorer (issue 14, item 3); not a test.

Starts ``tendril explore --port 0 --no-browser``, opens the page at the defaults (the paper's rod,
mu = -0.1) in headless Chromium (Playwright, Debian's chromium, WebGL by SwiftShader), warms up, then
moves the mu slider 50 times, one key step at a time, alternately right and left (so the view stays at
the defaults), waiting each time until the new picture is drawn and then ``--pause`` seconds (default
0.3: each move starts on an idle page; with 0 the next move competes with the software renderer's work
on the last frame, which is what a fast drag does).  The latency of a move is measured in
the page: from the slider's input event to the frame after all views were redrawn
(``window.__tendril.latencies``), split into the request (of which the server's computation), decoding,
the 3-D view and the 2-D views.

Baseline, in this process: the server's own work for the same 50 views (``Explorer.view``: the warm
started perversion, the 3-D rod, its mesh, contact, the plane, the profiles, the spring law), so the
ratio says what the browser, the transfer and the drawing add.

Usage: ``.venv/bin/python benchmarks/explore.py [--moves 50] [--pause 0.3] [--screenshot docs/gallery/explore.png]``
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
                    page.evaluate("window.__tendril.latencies = []; window.__tendril.phases = []")
                slider.press("ArrowRight" if i % 2 == 0 else "ArrowLeft")
                page.wait_for_function(done, timeout=30_000)
                time.sleep(args.pause)
                if i >= 10:
                    mus.append(page.locator("#v-mu").input_value())
            lat = page.evaluate("window.__tendril.latencies")
            phases = page.evaluate("window.__tendril.phases")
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
    print(f"explorer, {len(lat)} slider moves at the defaults (K = 1, Lambda = 1, Gamma = 0.75, mu = -0.1 +- one step), "
          f"{args.pause:g} s apart, load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"  browser latency (input -> new picture): p50 {p50:.0f} ms, p90 {p90:.0f} ms, max {pmax:.0f} ms "
          f"(target p50 <= 100 ms)")
    for k in ("fetch", "server", "decode", "rod3d", "plots2d", "frame"):
        print(f"    {k:>8}: median {statistics.median(ph[k] for ph in phases):6.1f} ms")
    print(f"  baseline, Explorer.view in this process: p50 {b50:.1f} ms, p90 {b90:.1f} ms")
    print(f"  ratio browser / baseline (medians): {p50 / b50:.1f}x")


if __name__ == "__main__":
    main()
