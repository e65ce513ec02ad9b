"""The explorer's server (issue 14) without a browser: Starlette's TestClient and httpx against the
application, its computing process, validation, limits, coalescing and downloads; the CLI's start-up
errors.  Numbers come from the reference perversion (/work/shared/reference), closed forms of the
paper or the API functions the page is meant to show."""

from __future__ import annotations

import asyncio
import io
import math
import socket
import subprocess
import sys
import warnings

import numpy as np
import pytest

from tendril import Rod, asymptotic_helix, max_diameter, solve_perversion
from tendril.explore import make_app
from tendril.explore.compute import ORBIT_COLUMNS
from tendril.explore.params import PRESETS

pytest.importorskip("starlette")
httpx = pytest.importorskip("httpx")
with warnings.catch_warnings():  # starlette >= 0.50 would rather have httpx2; httpx is what the test extra has
    warnings.simplefilter("ignore")
    from starlette.testclient import TestClient

BASE = "http://127.0.0.1"


@pytest.fixture(scope="module")
def client():
    with TestClient(make_app(), base_url=BASE) as c:
        yield c


def view(client, query: str) -> dict:
    r = client.get("/api/view?" + query)
    assert r.status_code == 200, r.text
    return r.json()


def test_defaults_are_the_reference_perversion(client, perversion_ref):
    """No parameters: the paper's rod at mu = -0.1 (Fig. 20), checked against the independent reference."""
    ref = perversion_ref
    n = view(client, "")["numbers"]
    assert n["T"] == pytest.approx(ref["tension"], rel=1e-12)
    assert n["kappa"] == pytest.approx(ref["helix"]["curvature"], rel=1e-10)
    assert n["tau"] == pytest.approx(ref["helix"]["torsion"], rel=1e-10)
    assert n["kappa1_0"] == pytest.approx(ref["symmetry_point"]["kappa1"], abs=1e-8)
    assert n["max_kappa3"] == pytest.approx(ref["profile"]["max_abs_kappa3"], abs=1e-6)
    assert n["length_excess"] == pytest.approx(ref["centerline"]["axial_length_excess_vs_helix"], abs=1e-6)
    assert n["extension"] == pytest.approx(ref["centerline"]["axial_speed_far"], abs=1e-9)  # delta = tau/lambda (59)
    assert n["drift"] < 1e-10 and n["connection_residual"] < 1e-10


def test_tension_gives_the_root_of_52(client):
    T = 0.8
    n = view(client, f"Lambda=1&Gamma=0.75&T={T}&D=0.5")["numbers"]
    k, G = n["kappa"], 0.75
    assert (1 - k * (1 - G)) ** 3 * (1 - k) == pytest.approx(G * G * T * T, rel=1e-12)  # (52), K = 1
    assert n["kappa"] == asymptotic_helix(Rod(), T).curvature


def test_view_answer_says_its_time_in_the_server(client):
    """Server-Timing ``app``: the time in the server's application, which contains the computing
    process's own ``compute_ms`` (measured there, by another clock)."""
    r = client.get("/api/view?T=0.85")
    assert r.status_code == 200
    name, dur = r.headers["server-timing"].split(";dur=")
    assert name == "app"
    assert float(dur) >= r.json()["numbers"]["compute_ms"] > 0


def test_poisson_ratio_is_a_circular_rod(client):
    n = view(client, "nu=0.5&T=0.7")["numbers"]
    assert n["Lambda"] == 1.0 and n["Gamma"] == pytest.approx(2 / 3, rel=1e-15)  # 1/(1 + nu), ERRATA 3
    assert n["kappa"] == pytest.approx(asymptotic_helix(Rod(Gamma=2 / 3), 0.7).curvature, rel=1e-14)


def test_extension_is_the_spring_law_60(client):
    G, delta = 0.75, 0.5
    n = view(client, f"Gamma={G}&ext={delta}")["numbers"]
    assert n["T"] == pytest.approx(G * delta / (1 - delta**2 * (1 - G)) ** 2, rel=1e-13)  # (60) with d = 2 pi delta/K
    assert n["extension"] == pytest.approx(delta, rel=1e-12)


def test_si_units(client):
    E, nu, wire, R, F = 3e6, 0.45, 0.002, 0.005, 0.05
    n = view(client, f"units=si&E={E}&nu={nu}&wire={wire}&R={R}&F={F}")["numbers"]
    force_unit = E * math.pi * wire**4 / 64 / R**2  # E I1 K^2 (15), L = 1/K = R
    assert n["T"] == pytest.approx(F / force_unit, rel=1e-13)
    assert n["D"] == pytest.approx(wire / R, rel=1e-15)
    assert n["si"]["F_N"] == pytest.approx(F, rel=1e-13)
    assert n["si"]["kappa_per_m"] == pytest.approx(n["kappa"] / R, rel=1e-13)


@pytest.mark.parametrize("query, words", [
    ("T=abc", ["T = 'abc'", "valid range"]),
    ("T=5", ["T = 5", "out of range", "1.33333"]),
    ("mu=0.2", ["mu = 0.2", "out of range"]),
    ("Gamma=2&T=0.1", ["Gamma = 2", "4/3"]),
    ("Gamma=1e-20", ["Gamma = 1e-20", "out of range"]),
    ("Gamma=0.7&nu=0.3", ["not both"]),
    ("T=1&mu=-0.1", ["give one of"]),
    ("foo=1", ["unknown parameter 'foo'"]),
    ("D=1e9", ["D = 1000000000", "out of range"]),
    ("D=-1", ["D = -1"]),
    ("turns=1e6", ["turns = 1000000", "out of range"]),
    ("T=1&T=2", ["given twice"]),
    ("units=si&E=1e6", ["missing"]),
    ("units=si&E=3e6&nu=0.45&wire=0.002&R=0.005&F=10", ["F = 10", "out of range"]),
    ("units=metric", ["units = 'metric'"]),
    ("T=" + "1" * 3000, ["at most 2000"]),
])
def test_bad_parameters_are_400_with_the_validators_message(client, query, words):
    r = client.get("/api/view?" + query)
    assert r.status_code == 400, r.text
    body = r.json()
    assert body["error"] == "parameter"
    for w in words:
        assert w in body["message"], body["message"]


def test_solver_failure_is_422_and_the_server_goes_on(client):
    r = client.get("/api/view?T=1.3333333")  # kappa ~ 3e-8: the tail is longer than any solver reaches
    assert r.status_code == 422
    assert "no perversion" in r.json()["message"]
    assert client.get("/api/view?T=1.0").status_code == 200


def test_imaginary_spectrum_is_a_parameter_error(client):
    """A thin ribbon where X+ has no unstable manifold (ERRATA 9): out of range, with the valid tensions."""
    from tendril.helices.equilibria import spectrum_ranges

    rod = Rod(Lambda=0.001, Gamma=1.2)
    r = next((r for r in spectrum_ranges(rod) if r.spectrum == "imaginary"), None)
    assert r is not None
    T = 0.5 * (r.tension[0] + r.tension[1])
    resp = client.get(f"/api/view?Lambda=0.001&Gamma=1.2&T={T!r}")
    assert resp.status_code == 400 and "imaginary" in resp.json()["message"]


def test_presets_all_compute(client):
    presets = client.get("/api/presets").json()
    assert set(presets) == set(PRESETS) == {"paper", "telephone", "cucumber", "dna"}
    for name, p in presets.items():
        q = p["query"]
        n = view(client, "&".join(f"{k}={v}" for k, v in q.items()))["numbers"]
        rod = Rod(Gamma=1 / (1 + float(q["nu"]))) if "nu" in q else Rod(Lambda=float(q["Lambda"]), Gamma=float(q["Gamma"]))
        h = asymptotic_helix(rod, float(q["T"])) if "T" in q else asymptotic_helix(rod, mu=float(q["mu"]))
        assert n["kappa"] == pytest.approx(h.curvature, rel=1e-12), name


def test_python_snippet_reproduces_the_view(client):
    v = view(client, "Lambda=2&Gamma=0.9&T=0.6&D=0.3")
    env: dict = {}
    exec(compile(v["python"], "<copied>", "exec"), env)  # what "copy Python" gives
    pv = env["pv"]
    assert pv.helix.curvature == pytest.approx(v["numbers"]["kappa"], rel=1e-14)
    assert pv.width == pytest.approx(v["numbers"]["width"], rel=1e-9)
    assert env["mesh"].diameter == 0.3


def test_warm_start_gives_the_cold_orbit():
    """A slider step: the orbit continued from the previous one is the orbit solved from scratch (to tol)."""
    from tendril.explore.compute import Explorer
    from tendril.explore.params import parse_view

    ex = Explorer()
    first, warm0 = ex.perversion(parse_view({"T": "0.70"}))
    step, warm1 = ex.perversion(parse_view({"T": "0.71"}))
    far, warm2 = ex.perversion(parse_view({"T": "1.2"}))
    assert (warm0, warm1, warm2) == (False, True, False)
    cold = solve_perversion(Rod(), 0.71)
    assert np.allclose(step.symmetry_point, cold.symmetry_point, atol=1e-9)
    assert step.width == pytest.approx(cold.width, rel=1e-8)


def test_self_contact_points_follow_the_largest_diameter(client):
    """Contact points are marked exactly when D exceeds the rod's largest admissible diameter, computed
    separately by tendril.max_diameter over the same window."""
    T = 0.5
    pv = solve_perversion(Rod(), T)
    dmax = max_diameter(pv).diameter
    thin = view(client, f"T={T}&D={0.6 * dmax!r}")["numbers"]
    thick = view(client, f"T={T}&D={1.4 * dmax!r}")["numbers"]
    assert thin["contact_points"] == 0
    assert thick["contact_points"] > 0


def test_downloads(client):
    T = 0.9
    h = asymptotic_helix(Rod(), T)
    q = f"T={T}&D=0.4"
    csv = client.get("/api/download/csv?" + q)
    assert csv.status_code == 200 and "attachment" in csv.headers["content-disposition"]
    head, *_ = csv.text.splitlines()
    assert tuple(head.split(",")) == ORBIT_COLUMNS
    data = np.loadtxt(io.StringIO(csv.text), delimiter=",", skiprows=1)
    assert np.allclose(np.linalg.norm(data[:, 1:4], axis=1), T, rtol=1e-9)  # |F| = T along the rod (23)
    assert data[0, 6] == pytest.approx(h.torsion, abs=1e-5)  # kappa3 -> +tau at s -> -inf (X+) ...
    assert data[-1, 6] == pytest.approx(-h.torsion, abs=1e-5)  # ... and -tau at s -> +inf (X-)

    doc = client.get("/api/download/json?" + q).json()
    assert doc["parameters"]["T"] == T and doc["helix"]["kappa"] == pytest.approx(h.curvature, rel=1e-14)

    stl = client.get("/api/download/stl?" + q).content
    (n_tri,) = np.frombuffer(stl[80:84], dtype="<u4")
    assert len(stl) == 84 + 50 * int(n_tri) and n_tri > 1000
    trimesh = pytest.importorskip("trimesh")
    mesh = trimesh.load(io.BytesIO(stl), file_type="stl")
    assert mesh.is_watertight
    length = data[-1, 0] - data[0, 0]
    # a tube of diameter D around a curve of length L (curvature << 2/D): volume pi (D/2)^2 L (Pappus);
    # 24 sides: the inscribed polygon has (24/2 pi) sin(2 pi/24) = 0.9886 of the disc's area
    assert mesh.volume == pytest.approx(math.pi * 0.2**2 * length * 24 / (2 * math.pi) * math.sin(2 * math.pi / 24),
                                        rel=2e-3)

    obj = client.get("/api/download/obj?" + q).text
    assert sum(line.startswith("v ") for line in obj.splitlines()) > 1000
    assert sum(line.startswith("f ") for line in obj.splitlines()) == n_tri
    assert client.get("/api/download/exe?" + q).status_code == 404
    assert client.get("/api/download/csv?T=7").status_code == 400


def test_page_assets_are_local(client):
    page = client.get("/")
    assert page.status_code == 200
    csp = page.headers["content-security-policy"]
    assert "default-src 'self'" in csp and "connect-src 'self'" in csp
    html = page.text
    assert "http://" not in html and "https://" not in html  # nothing from a CDN
    assert 'src="/static/plotly.min.js"' in html
    js = client.get("/static/plotly.min.js")
    assert js.status_code == 200 and js.text.startswith("/**\n* plotly.js")
    app = client.get("/static/app.js").text
    assert "http://" not in app and "https://" not in app
    for bad in ("/static/../../pyproject.toml", "/static/%2e%2e/app.py", "/etc/passwd"):
        assert client.get(bad).status_code == 404


def test_other_hosts_are_refused():
    """DNS rebinding: a page of another site whose name resolves to 127.0.0.1 gets nothing."""
    c = TestClient(make_app(), base_url="http://evil.example")  # no lifespan: nothing is computed
    for path in ("/", "/api/presets", "/api/view?T=1"):
        assert c.get(path).status_code == 400


def test_time_limit_stops_the_computation():
    app = make_app(time_limit=1e-3)
    with TestClient(app, base_url=BASE) as c:
        r = c.get("/api/view?T=0.7")
        assert r.status_code == 504
        assert "time limit of 0.001 s" in r.json()["message"]
        assert c.get("/api/presets").status_code == 200  # the server goes on
        assert app.state.worker.starts == 1  # the stopped process is replaced only when needed


def test_requests_are_coalesced():
    """A burst of requests from one page: the newest is computed, those it replaced while they waited
    are answered 409 without being computed."""
    app = make_app()

    async def burst() -> list:
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url=BASE, timeout=120) as c:
            await c.get("/api/view?T=0.9")  # the computing process is up

            def get(i: int):
                return c.get(f"/api/view?T={0.9 + 0.01 * i:.2f}",
                             headers={"X-Tendril-Client": "page-1", "X-Tendril-Seq": str(i)})

            return await asyncio.gather(*(get(i) for i in range(1, 7)))

    try:
        responses = asyncio.run(burst())
    finally:
        app.state.worker.close()
    codes = [r.status_code for r in responses]
    assert codes[-1] == 200 and responses[-1].json()["numbers"]["T"] == pytest.approx(0.96, rel=1e-15)
    assert set(codes) <= {200, 409} and codes.count(409) >= 4, codes
    assert app.state.stats["superseded"] == codes.count(409)
    assert app.state.stats["computed"] == 1 + codes.count(200)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("args, words", [
    (["--time-limit", "0"], ["time_limit = 0", "out of range"]),
    (["--port", "70000"], ["port = 70000", "out of range"]),
])
def test_cli_bad_options(args, words):
    r = subprocess.run([sys.executable, "-m", "tendril", "explore", "--no-browser", *args],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1
    for w in words:
        assert w in r.stderr


def test_cli_port_in_use():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        r = subprocess.run([sys.executable, "-m", "tendril", "explore", "--no-browser", "--port", str(port)],
                           capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and f"127.0.0.1:{port}" in r.stderr and "--port" in r.stderr


def test_cli_another_host_warns():
    """127.0.0.1 is the default; an explicit other address is served, with a one-line warning."""
    import select
    import signal

    proc = subprocess.Popen([sys.executable, "-m", "tendril", "explore", "--no-browser", "--port", "0",
                             "--host", "127.0.0.2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        ready, _, _ = select.select([proc.stderr], [], [], 60)
        warning = proc.stderr.readline() if ready else ""
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        url = proc.stdout.readline().split()[2] if ready else ""
        assert warning.startswith("tendril explore: warning: serving on 127.0.0.2, not only on this machine")
        assert url.startswith("http://127.0.0.2:")
        with httpx.Client(timeout=60) as c:
            assert c.get(url + "api/presets").status_code == 200
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(20)
    assert proc.returncode == 0


def test_finite_clamped_rod(client):
    """The finite-rod mode (issue 9): N natural turns clamped at the end distance z L; the copied
    Python (tendril.finite.solve_clamped, run here) gives the same rod."""
    v = view(client, "Lambda=1&Gamma=0.75&N=2&z=0.8&D=0.3")
    n = v["numbers"]
    L = 2 * math.pi * 2  # 2 pi N / K
    assert n["finite"] and n["L"] == pytest.approx(L, rel=1e-15) and n["z"] == pytest.approx(0.8 * L, rel=1e-14)
    assert n["bc_residual"] < 1e-10 and n["drift"] < 1e-10
    assert v["spring"]["point"] == [0.8, n["T"]]
    env: dict = {}
    exec(compile(v["python"], "<copied>", "exec"), env)
    sol = env["sol"]
    assert sol.z == pytest.approx(0.8 * L, rel=1e-14)
    assert n["T"] == pytest.approx(sol.tension, rel=1e-8) and n["perversions"] == sol.perversions == 1
    r = client.get("/api/view?N=9&z=0.8")
    assert r.status_code == 400 and "N = 9" in r.json()["message"]
    r = client.get("/api/view?N=2&z=0.8&T=1")
    assert r.status_code == 400 and "T is not a parameter of a finite rod" in r.json()["message"]


def test_sizes_are_capped(client):
    """The longest window the page can ask for (10 helix turns near K^2/Gamma, where turns are long) is
    drawn with at most MAX_RINGS rings: no request asks for an unbounded centerline."""
    from tendril.explore.compute import SIDES
    from tendril.explore.params import MAX_RINGS

    v = view(client, "T=1.3&turns=10")
    rings = (v["tube"]["vertices"] - 2 * (SIDES + 1)) // SIDES  # the rings and the two capped ends
    assert rings <= MAX_RINGS + 1
    assert v["tube"]["faces"] == 2 * (rings - 1) * SIDES + 2 * SIDES
