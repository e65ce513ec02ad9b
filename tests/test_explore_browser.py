"""The explorer in a real browser (issue 14): ``tendril explore`` on a free port, driven by Playwright
in headless Chromium (Debian's ``chromium``; Playwright's own download is not used).  Every request
that is not to 127.0.0.1 is aborted and recorded, so the page must work offline.  Under CI (CI=true)
a missing browser fails the test; elsewhere it skips."""

from __future__ import annotations

import math
import os
import select
import shutil
import signal
import subprocess
import sys
from urllib.parse import urlparse

import pytest

from tendril import Rod, asymptotic_helix

CHROMIUM = os.environ.get("TENDRIL_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
#: WebGL (the 3-D view) in headless Chromium without a GPU: the SwiftShader software renderer.
ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


def _unavailable(why: str) -> None:
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        pytest.fail(f"CI needs the browser tests: {why}")
    pytest.skip(why)


@pytest.fixture(scope="module")
def server():
    """``tendril explore --port 0 --no-browser`` in a subprocess; its URL; stopped at the end."""
    proc = subprocess.Popen([sys.executable, "-m", "tendril", "explore", "--port", "0", "--no-browser"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        line = proc.stdout.readline() if ready else ""
        assert line.startswith("tendril explore: http://127.0.0.1:"), (line, proc.poll())
        yield line.split()[2]
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("playwright is not installed (pip install -e '.[test]')")
    if not os.path.exists(CHROMIUM):
        _unavailable(f"no chromium at {CHROMIUM} (apt-get install chromium)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


class Page:
    """A page of the explorer (in ``context``); records requests that leave 127.0.0.1 (aborted) and
    script errors."""

    def __init__(self, context, url: str) -> None:
        self.page = context.new_page()
        self.external: list[str] = []
        self.errors: list[str] = []
        self.page.route("**/*", self._route)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.goto(url)
        self.settle()

    def _route(self, route) -> None:
        if urlparse(route.request.url).hostname != "127.0.0.1":
            self.external.append(route.request.url)
            route.abort()
        else:
            route.continue_()

    def settle(self) -> None:
        """Wait until the newest request of the page is answered and drawn (or its error shown)."""
        self.page.wait_for_function("() => window.__tendril && window.__tendril.seq > 0 && "
                                    "window.__tendril.done === window.__tendril.seq", timeout=30_000)

    def number(self, key: str) -> str:
        return self.page.locator(f"#n-{key}").get_attribute("data-value")

    def rod_picture(self) -> bytes:
        return self.page.locator("#rod3d").screenshot()

    def close(self) -> None:
        self.page.close()


@pytest.fixture(scope="module")
def context(browser):
    """One browser context for the module: the pages share its cache (Plotly loads once)."""
    ctx = browser.new_context(viewport={"width": 1400, "height": 1000}, accept_downloads=True)
    yield ctx
    ctx.close()


@pytest.fixture(scope="module")
def page(context, server):
    """One page for the module's tests, which run in order on it (loading Plotly takes seconds)."""
    p = Page(context, server + "?T=1.0")
    yield p
    p.close()


def test_page_works_offline(page):
    assert page.external == []
    assert page.number("kappa") is not None and float(page.number("kappa")) == asymptotic_helix(Rod(), 1.0).curvature
    assert page.page.locator("#rod3d canvas").count() > 0  # the WebGL 3-D view
    assert not page.page.locator("#error").is_visible()
    assert page.errors == []


def test_tension_slider_redraws_and_shows_kappa(page):
    before = page.rod_picture()
    T0 = float(page.page.locator("#v-T").input_value())
    slider = page.page.locator("#s-T")
    for _ in range(15):  # a drag: requests pile up and are coalesced
        slider.press("ArrowRight")
    page.settle()
    T = float(page.page.locator("#v-T").input_value())
    assert T > T0
    assert float(page.number("T")) == T
    assert float(page.number("kappa")) == asymptotic_helix(Rod(), T).curvature
    assert page.rod_picture() != before
    assert "T=" + page.page.locator("#v-T").input_value() in page.page.url  # the URL holds the state
    stats = page.page.evaluate("window.__tendril")
    assert stats["rendered"] == stats["seq"] and len(stats["latencies"]) < stats["seq"]  # not one draw per key


#: The 2-D panels drawn afresh by Plotly from the figure's data and layout, in a new element of the
#: same size: [its curves and markers, the page's; its tick labels, the page's].
FRESH_DRAWING = """async () => {
  const gd = document.getElementById("plots");
  const curves = el => Array.from(el.querySelectorAll(".scatterlayer .trace path")).map(
    p => (p.getAttribute("d") || "") + " " + (p.getAttribute("transform") || ""));
  const ticks = el => Array.from(el.querySelectorAll(".xtick text, .ytick text")).map(t => t.textContent);
  const div = document.createElement("div");
  div.style.width = gd.clientWidth + "px"; div.style.height = gd.clientHeight + "px";
  document.body.appendChild(div);
  await Plotly.newPlot(div, gd.data, { ...gd.layout, transition: undefined }, { displaylogo: false });
  const out = [curves(div), curves(gd), ticks(div), ticks(gd)];
  Plotly.purge(div); div.remove();
  return out;
}"""


def test_2d_panels_after_slider_moves_equal_a_fresh_drawing(page):
    """The page redraws only the curves that change (a transition of no duration); after moves they
    are what a full drawing of the same figure gives, and they follow the new view."""
    before = page.page.evaluate(FRESH_DRAWING)[1]
    slider = page.page.locator("#s-T")
    for key in ("ArrowLeft", "ArrowLeft", "ArrowRight", "ArrowLeft"):
        slider.press(key)
        page.settle()
    fresh, drawn, fresh_ticks, drawn_ticks = page.page.evaluate(FRESH_DRAWING)
    assert len(drawn) >= 9 and all(len(d) > 1 for d in drawn)
    assert drawn == fresh
    assert drawn_ticks == fresh_ticks
    assert drawn != before  # the orbit, the profiles and the current load moved
    assert page.errors == []


def test_bad_value_shows_the_error_and_keeps_the_picture(page):
    kappa = page.number("kappa")
    box = page.page.locator("#v-T")
    box.fill("abc")
    box.press("Enter")
    page.settle()
    error = page.page.locator("#error")
    assert error.is_visible()
    assert "T = 'abc'" in error.inner_text() and "valid range" in error.inner_text()
    assert page.number("kappa") == kappa  # the last good view stays
    assert page.page.locator("#ctl-T.invalid").count() == 1
    box.fill("9")
    box.press("Enter")
    page.settle()
    assert "out of range" in error.inner_text()
    box.fill("0.5")
    box.press("Enter")
    page.settle()
    assert not error.is_visible()
    assert float(page.number("kappa")) == asymptotic_helix(Rod(), 0.5).curvature


def test_shared_url_restores_the_view(context, page):
    page.page.locator("#v-D").fill("0.8")
    page.page.locator("#v-D").press("Enter")
    page.page.locator("#s-Gamma").press("ArrowLeft")
    page.settle()
    url = page.page.url
    other = Page(context, url)
    try:
        for key in ("T", "kappa", "width", "length_excess", "D"):
            assert other.number(key) == page.number(key), key
        assert other.page.locator("#v-Gamma").input_value() == page.page.locator("#v-Gamma").input_value()
        assert other.page.locator("#v-D").input_value() == "0.8"
    finally:
        other.close()


def test_downloads_presets_units_and_python(page, tmp_path):
    with page.page.expect_download() as d:
        page.page.locator("#dl-csv").click()
    csv = d.value.path().read_text()
    assert csv.startswith("s,F1,F2,F3,kappa1,kappa2,kappa3,curvature\n")
    with page.page.expect_download() as d:
        page.page.locator("#dl-png").click()
    png = d.value.path().read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 10_000

    page.page.locator("#copy-python").click()
    code = page.page.locator("#python-code")
    assert code.is_visible() and f"tendril.solve_perversion(rod, {page.number('T')})" in code.input_value()

    page.page.locator("#preset-telephone").click()
    page.settle()
    assert "nu=0.45" in page.page.url
    assert float(page.number("kappa")) == pytest.approx(asymptotic_helix(Rod(Gamma=1 / 1.45), 0.6).curvature,
                                                        rel=1e-14)

    page.page.locator("input[name=units][value=si]").check()
    page.settle()
    assert "units=si" in page.page.url
    F = float(page.page.locator("#v-F").input_value())
    assert float(page.number("F_N")) == pytest.approx(F, rel=1e-12)
    assert page.external == []



def test_finite_rod_mode(page):
    """The clamped finite rod (issue 9): N turns and the end distance replace the load."""
    page.page.locator("input[name=units][value=scaled]").check()
    page.settle()
    page.page.locator("#rod-mode").select_option("finite")
    page.settle()
    assert "N=2" in page.page.url and "z=0.8" in page.page.url
    assert not page.page.locator("#load-row").is_visible() and page.page.locator("#s-z").is_visible()
    L = float(page.number("L"))
    assert L == pytest.approx(2 * math.pi * 2, rel=1e-15)
    assert float(page.number("z")) == pytest.approx(0.8 * L, rel=1e-14)
    assert page.number("perversions") == "1"
    assert page.external == []
