"""tendril.sweep in this process: grids and bad input, the family and helix kinds against direct calls
of perversion_family / asymptotic_helix / T_star / self_contact_limit and against closed forms and
numerical eigenvalues, failed points, the Zarr store (resume after SIGKILL, other parameters,
replacement), netCDF export, the CLI and the phase diagrams.  The Dask clusters are in
test_sweep_dask.py."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import zarr

from tendril import ParameterError, Rod, Status, asymptotic_helix, jacobian, perversion_family
from tendril.cli import main
from tendril.helices.contact import self_contact_limit, turn_contact_distance
from tendril.orbits.vocabulary import TABLE_COLUMNS
from tendril.sweep import open_sweep, parse_axis, sweep, to_netcdf

pytestmark = pytest.mark.timeout(120)

FAMILY_GRID = {"Gamma": "1.2,1.3", "Lambda": "1,2,4"}
#: quantities that differ between two runs of the same computation (wall time)
TIMING = ("time_s",)


def assert_same(a, b, skip=TIMING):
    """Every variable of a equal in b: strings and codes exactly, numbers to round-off."""
    assert set(a.data_vars) == set(b.data_vars)
    for v in a.data_vars:
        if v in skip:
            continue
        x, y = np.asarray(a[v].values), np.asarray(b[v].values)
        if x.dtype.kind == "f":
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-13, equal_nan=True, err_msg=v)
        else:
            assert strs(x) == strs(y), v


def strs(a):
    """The entries of an array as Python strings (string variables are NumPy StringDType arrays)."""
    return [str(v) for v in np.asarray(a).ravel().tolist()]


@pytest.fixture(scope="module")
def family_serial():
    """The reference family sweep, in memory, in this process."""
    return sweep("family", FAMILY_GRID, n=20, scheduler="serial", chunks=1, progress=False)


@pytest.fixture(scope="module")
def helix_ds():
    grid = {"Gamma": "0.5,0.9,1.25", "Lambda": "0.5,2", "T": "0.2,0.9,1.5", "D": "0.05,0.5,3"}
    return sweep("helix", grid, scheduler="serial", chunks=2, progress=False)


# --------------------------------------------------------------------------------------------
# grids and bad input


def test_grid_syntax():
    assert parse_axis("Gamma", "0.3:1.3:6") == pytest.approx((0.3, 0.5, 0.7, 0.9, 1.1, 1.3), abs=1e-15)
    assert parse_axis("Lambda", "0.25, 1,4") == (0.25, 1.0, 4.0)
    assert parse_axis("T", 0.5) == (0.5,)
    assert parse_axis("D", [0.1, 0.2]) == (0.1, 0.2)


@pytest.mark.parametrize("grid, options, name", [
    ({"Gamma": "", "Lambda": "1"}, {}, "Gamma is empty"),
    ({"Gamma": "1.3:0.3:5", "Lambda": "1"}, {}, "reversed"),
    ({"Gamma": "0.9,0.5", "Lambda": "1"}, {}, "increasing"),
    ({"Gamma": "0.3:1.4:3", "Lambda": "1"}, {}, "Gamma = 1.4"),
    ({"Gamma": "0.5,4/3", "Lambda": "1"}, {}, "not a number"),
    ({"Gamma": "0.5", "Lambda": "0:2:3"}, {}, "Lambda = 0"),
    ({"Gamma": "0.5:0.9:0", "Lambda": "1"}, {}, "count"),
    ({"Gamma": "0.5", "Lambda": "1", "T": "0.5,2.5"}, {}, "T = 2.5"),  # Tc = K^2/Gamma = 2 for 0.5,
    ({"Gamma": "0.5,1.25", "Lambda": "1", "T": "0.5,0.9"}, {}, "T = 0.9"),  # but 0.8 for Gamma = 1.25
    ({"Gamma": "0.5", "Lambda": "1", "T": "0.5"}, {"n": 10}, "not both"),
    ({"Gamma": "0.5", "Lambda": "1"}, {"n": 1}, "n = 1"),
    ({"Gamma": "0.5", "Lambda": "1"}, {"tol": 0.1}, "tol"),
    ({"Gamma": "0.5", "Lambda": "1"}, {"method": "magic"}, "method"),
    ({"Gamma": "0.5", "Lambda": "1"}, {"bogus": 1}, "bogus"),
    ({"Gamma": "0.5"}, {}, "Lambda"),
    ({"Gamma": "0.5", "Lambda": "1", "D": "1"}, {}, "'D'"),
])
def test_bad_grid_one_line_error_nothing_written(tmp_path, grid, options, name):
    store = tmp_path / "s.zarr"
    with pytest.raises(ParameterError) as e:
        sweep("family", grid, scheduler="serial", store=store, progress=False, **options)
    assert name in str(e.value) and "\n" not in str(e.value)
    assert not store.exists() and list(tmp_path.iterdir()) == []


def test_gamma_range_is_named():
    with pytest.raises(ParameterError, match=r"Gamma = 1.5 in the grid is out of range; valid range: \(0, 4/3\)"):
        sweep("helix", {"Gamma": "0.5,1.5", "Lambda": "1", "T": "0.5", "D": "1"}, scheduler="serial")
    with pytest.raises(ParameterError, match="D = 1e-150"):
        sweep("helix", {"Gamma": "0.5", "Lambda": "1", "T": "0.5", "D": "1e-150"}, scheduler="serial")


def test_unknown_kind_lists_the_valid_kinds():
    with pytest.raises(ParameterError, match="'family', 'helix'") as e:
        sweep("clamped", {"Gamma": "0.5"})
    assert "issue 9" in str(e.value)
    with pytest.raises(ParameterError, match="'family', 'helix'"):
        sweep("spring", {})


@pytest.mark.parametrize("scheduler", ["localhost:8786", "http://127.0.0.1:80", 5])
def test_bad_scheduler_names_the_options(tmp_path, scheduler):
    with pytest.raises(ParameterError, match="tcp://host:port"):
        sweep("helix", {"Gamma": "0.5", "Lambda": "1", "T": "0.5", "D": "1"}, scheduler=scheduler,
              store=tmp_path / "s.zarr")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("chunks", [0, {"member": 2}, {"Gamma": 1.5}])
def test_bad_chunks(chunks):
    with pytest.raises(ParameterError, match="chunk"):
        sweep("family", {"Gamma": "0.5", "Lambda": "1"}, chunks=chunks, scheduler="serial")


# --------------------------------------------------------------------------------------------
# the family kind against direct perversion_family calls


def test_family_points_equal_direct_perversion_family(family_serial):
    ds = family_serial
    assert dict(ds.sizes) == {"Gamma": 2, "Lambda": 3, "member": 20}
    assert ds.status.dtype == np.int8 and (ds.status.values == 0).all()
    for g, lam in ((1.2, 1.0), (1.3, 4.0)):
        fam = perversion_family(Rod(K=1.0, Lambda=lam, Gamma=g), n=20, throw=False)
        pt = ds.sel(Gamma=g, Lambda=lam)
        np.testing.assert_array_equal(pt["T"].values, fam.values)
        for c in TABLE_COLUMNS:
            if c in ("T",) + TIMING:
                continue
            if c == "method":
                assert strs(pt[c].values) == fam.table[c].tolist()
            else:
                np.testing.assert_allclose(pt[c].values, fam.table[c], rtol=1e-12, atol=1e-13, equal_nan=True, err_msg=c)
        # the member grid: asymptotic curvatures evenly spaced in [0.02 K, 0.98 K]
        np.testing.assert_allclose(pt["kappa"].values, np.linspace(0.02, 0.98, 20), rtol=1e-12)


def test_family_units_descriptions_provenance(family_serial):
    ds = family_serial
    for v in ds.data_vars:
        assert "units" in ds[v].attrs and ds[v].attrs["description"], v
    assert ds.width.attrs["units"] == "1/K" and ds["T"].attrs["units"] == "EI1 K^2"
    names = ds.status.attrs["flag_meanings"].split()
    assert names == [s.name for s in Status] and list(ds.status.attrs["flag_values"]) == list(range(len(names)))
    a = ds.attrs
    assert a["kind"] == "family" and a["tendril_version"] and "tol = 1e-10" in a["tolerances"]
    assert json.loads(a["grid"]) == {"Gamma": [1.2, 1.3], "Lambda": [1.0, 2.0, 4.0]}
    assert json.loads(a["options"])["n"] == 20 and a["created"].startswith("20")


def test_failed_members_are_recorded_and_do_not_stop_the_sweep():
    """Shooting alone cannot meet tol above T* (real rates): those members fail (perversion_family
    with the same arguments is the reference) and are NaN with their status and reason."""
    ds = sweep("family", {"Gamma": "0.75", "Lambda": "1,2"}, n=20, method="shooting", scheduler="serial",
               progress=False)
    for lam in (1.0, 2.0):
        fam = perversion_family(Rod(Lambda=lam), n=20, method="shooting", throw=False)
        pt = ds.sel(Gamma=0.75, Lambda=lam)
        names = [ds.status.attrs["flag_meanings"].split()[c] for c in pt.status.values]
        assert names == [s.name for s in fam.status]
        bad = np.array([not s.ok for s in fam.status])
        assert bad.any() and not bad.all()
        assert np.isnan(pt.width.values[bad]).all() and np.isfinite(pt.width.values[~bad]).all()
        assert all(strs(pt.reason.values[bad])) and not any(strs(pt.reason.values[~bad]))
        assert np.isfinite(pt["T"].values).all()


def test_tensions_axis(tmp_path):
    T = [0.3, 0.5]
    ds = sweep("family", {"Gamma": "0.5,0.75", "Lambda": "1", "T": T}, scheduler="serial", progress=False)
    fam = perversion_family(Rod(Gamma=0.75), T)
    np.testing.assert_allclose(ds.width.sel(Gamma=0.75, Lambda=1.0).values, fam.table["width"], rtol=1e-12)
    assert "kappa_target" not in ds.coords and (ds["T"].values == np.array(T)).all()


# --------------------------------------------------------------------------------------------
# the helix kind against closed forms and numerical eigenvalues


def test_helix_against_closed_forms(helix_ds):
    from scipy.optimize import brentq

    ds = helix_ds
    for g in ds.Gamma.values:
        for t in ds["T"].values:
            pt = ds.sel(Gamma=g, Lambda=2.0, T=t)
            if t >= 1.0 / g:  # T >= Tc = K^2/Gamma: no asymptotic helix
                assert Status[ds.status.attrs["flag_meanings"].split()[int(pt.status)]] is Status.OUT_OF_RANGE
                assert math.isnan(float(pt.kappa)) and "tension" in str(pt.reason.values)
                continue
            # (52): (K - kappa (1 - Gamma))^3 (K - kappa) = Gamma^2 T^2; ellipse (50) for tau
            k = brentq(lambda k, g=g, t=t: (1 - k * (1 - g)) ** 3 * (1 - k) - (g * t) ** 2, 0, 1, xtol=1e-15)
            assert float(pt.kappa) == pytest.approx(k, rel=1e-12)
            assert float(pt.tau) == pytest.approx(math.sqrt(k * (1 - k) / g), rel=1e-11)
            assert float(pt.radius) == pytest.approx(k / (k * k + float(pt.tau) ** 2), rel=1e-11)
            assert int(pt.status) == 0 and str(pt.reason.values) == ""
    assert (ds.Tc.values == 1.0 / ds.Gamma.values).all()


def test_helix_equals_direct_calls(helix_ds):
    pt = helix_ds.sel(Gamma=0.9, Lambda=0.5, T=0.2)
    h = asymptotic_helix(Rod(Lambda=0.5, Gamma=0.9), 0.2)
    assert float(pt.rate1) == h.rates[0] and float(pt.rate2) == h.rates[1] and str(pt.spectrum.values) == h.spectrum
    assert float(pt.F3) == h.force[2] and float(pt.M3) == h.moment[2] and float(pt.mu) == h.mu
    lim = self_contact_limit(Rod(Lambda=0.5, Gamma=0.9), 0.5)
    c = helix_ds.sel(Gamma=0.9, Lambda=0.5, D=0.5)
    assert float(c.tension_min) == lim.tension_min and str(c.active.values) == lim.active


def test_tstar_against_numerical_eigenvalues(helix_ds):
    """Below T* the Jacobian at X+ has complex eigenvalues, above it real ones (ERRATA 9)."""
    for g in helix_ds.Gamma.values:
        for lam in helix_ds.Lambda.values:
            rod = Rod(Lambda=float(lam), Gamma=float(g))
            ts = float(helix_ds.T_star.sel(Gamma=g, Lambda=lam))
            assert float(helix_ds.T_star_over_Tc.sel(Gamma=g, Lambda=lam)) == pytest.approx(ts * g, rel=1e-15)
            for f, complex_expected in ((0.995, True), (1.005, False)):
                ev = np.linalg.eigvals(jacobian(asymptotic_helix(rod, f * ts).state, rod))
                nonzero = ev[np.abs(ev) > 1e-6]
                assert (np.abs(nonzero.imag).max() > 1e-6) == complex_expected, (g, lam, f)


def test_contact_limits_touch(helix_ds):
    """At kappa_max the helix touches: next-turn distance = D (turn contact) or kappa = 2/D; on the
    ellipse (50); the same for every Lambda."""
    ds = helix_ds
    for g in ds.Gamma.values:
        for d in ds.D.values:
            pt = ds.sel(Gamma=g, Lambda=0.5, D=d)
            k, tau = float(pt.kappa_max), float(pt.contact_tau)
            assert k * k - k + g * tau * tau == pytest.approx(0.0, abs=1e-12)
            if str(pt.active.values) == "turn contact":
                assert turn_contact_distance(k, tau) == pytest.approx(d, rel=1e-9)
            else:
                assert k == pytest.approx(2.0 / d, rel=1e-14)
            assert float(ds.tension_min.sel(Gamma=g, Lambda=2.0, D=d)) == float(pt.tension_min)
    assert (ds.contact_status.values == 0).all() and (ds.T_star_status.values == 0).all()


# --------------------------------------------------------------------------------------------
# the store: resume after SIGKILL, other parameters, replacement, netCDF


KILL_SCRIPT = """
from tendril.sweep import sweep
sweep("family", {grid!r}, n=20, scheduler="serial", chunks=1, store={store!r}, progress=False)
"""


def _done(store: Path) -> set[str]:
    d = store / ".tendril-done"
    # block keys only: a killed writer may leave a hidden temporary of a flag behind
    return {k for k in os.listdir(d) if not k.startswith(".")} - {"zarr.json"} if d.exists() else set()


def _chunk_files(store: Path) -> dict[Path, tuple[int, bytes]]:
    return {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in store.rglob("*") if p.is_file() and "c" in p.parts}


def test_killed_sweep_resumes_the_missing_chunks_only(tmp_path, family_serial):
    store = tmp_path / "k.zarr"
    proc = subprocess.Popen([sys.executable, "-c", KILL_SCRIPT.format(grid=FAMILY_GRID, store=str(store))])
    try:
        deadline = time.monotonic() + 60
        while not _done(store) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.002)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    done = _done(store)
    assert 1 <= len(done) < 6, f"the kill came too late to test a resume: {sorted(done)}"
    with pytest.raises(ParameterError, match=rf"incomplete: {len(done)} of 6 chunks"):
        open_sweep(store)
    # a block that is not done may be half-written: put garbage into one, the resume must redo it
    missing = sorted({f"{i}.{j}" for i in range(2) for j in range(3)} - done)
    i, j = map(int, missing[0].split("."))
    zarr.open_array(store / "width", mode="r+")[i, j, :] = 12345.0
    before = _chunk_files(store)
    ds = sweep("family", FAMILY_GRID, n=20, scheduler="serial", chunks=1, store=store, progress=False)
    assert _done(store) == {f"{i}.{j}" for i in range(2) for j in range(3)}
    after = _chunk_files(store)
    kept = [p for p in before if ".".join(p.parts[p.parts.index("c") + 1:][:2]) in done]
    assert kept and all(after[p] == before[p] for p in kept), "a finished chunk was rewritten"
    assert_same(ds.load(), family_serial)
    assert_same(open_sweep(store).load(), family_serial)


def test_other_parameters_on_an_existing_store(tmp_path):
    store = tmp_path / "s.zarr"
    grid = {"Gamma": "0.5,0.9", "Lambda": "1", "T": "0.5", "D": "1"}
    sweep("helix", grid, scheduler="serial", store=store, progress=False)
    before = {p: p.stat().st_mtime_ns for p in store.rglob("*")}
    for other, opts in (({**grid, "Gamma": "0.5,0.8"}, {}), (grid, {"K": 2.0})):
        with pytest.raises(ParameterError, match="other parameters") as e:
            sweep("helix", other, scheduler="serial", store=store, progress=False, **opts)
        assert "\n" not in str(e.value)
    with pytest.raises(ParameterError, match="chunks"):
        sweep("helix", grid, chunks=1, scheduler="serial", store=store, progress=False)
    with pytest.raises(ParameterError, match="family"):
        sweep("family", {"Gamma": "0.5", "Lambda": "1"}, n=5, scheduler="serial", store=store, progress=False)
    assert {p: p.stat().st_mtime_ns for p in store.rglob("*")} == before
    # the same sweep again: everything done, nothing recomputed
    again = sweep("helix", grid, scheduler="serial", store=store, progress=False)
    assert {p: p.stat().st_mtime_ns for p in store.rglob("*")} == before and int(again.status.max()) == 0
    # resume=False replaces the store
    new = sweep("helix", {**grid, "Gamma": "0.5,0.8"}, scheduler="serial", store=store, resume=False, progress=False)
    assert new.Gamma.values.tolist() == [0.5, 0.8] and open_sweep(store).Gamma.values.tolist() == [0.5, 0.8]


def test_a_path_that_is_not_a_sweep_store(tmp_path):
    f = tmp_path / "x.zarr"
    f.write_text("not a store")
    zarr.open_group(tmp_path / "plain.zarr", mode="w")
    for p in (f, tmp_path / "plain.zarr"):
        with pytest.raises(ParameterError, match="give a new path"):
            sweep("helix", {"Gamma": "0.5", "Lambda": "1", "T": "0.5", "D": "1"}, scheduler="serial", store=p,
                  progress=False, resume=False)
    assert f.read_text() == "not a store"


def test_netcdf_round_trip(tmp_path, helix_ds):
    import xarray as xr

    path = to_netcdf(helix_ds, tmp_path / "h.nc")
    back = xr.open_dataset(path, engine="h5netcdf").load()
    assert_same(helix_ds, back)
    assert back.tension_min.attrs["units"] == "EI1 K^2" and back.attrs["kind"] == "helix"


def test_import_tendril_and_cli_start_do_not_load_dask():
    code = ("import sys, tendril, tendril.cli; tendril.cli.build_parser(); "
            "print(','.join(m for m in ('dask', 'distributed', 'xarray', 'zarr', 'rich') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == ""


# --------------------------------------------------------------------------------------------
# CLI and figures


def run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_cli_sweep_and_plot(tmp_path, capsys, family_serial):
    store = tmp_path / "f.zarr"
    rc, out, _ = run(capsys, "sweep", "family", "--Gamma", "1.2,1.3", "--Lambda", "1:4:2", "--n", "20",
                     "--scheduler", "serial", "--chunks", "Gamma=1,Lambda=1", "--out", str(store),
                     "--netcdf", str(tmp_path / "f.nc"), "--quiet", "--json")
    assert rc == 0
    doc = json.loads(out)
    assert doc["dimensions"] == {"Gamma": 2, "Lambda": 2, "member": 20} and doc["status_counts"] == {"SUCCESS": 80}
    assert_same(open_sweep(store).load(), family_serial.sel(Lambda=[1.0, 4.0]))
    assert (tmp_path / "f.nc").stat().st_size > 0
    fig = tmp_path / "w.png"
    rc, out, _ = run(capsys, "sweep", "plot", str(store), "--var", "width", "--out", str(fig))
    assert rc == 0 and fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, name", [
    (["family", "--Gamma", "1.3:0.3:5", "--Lambda", "1"], "reversed"),
    (["family", "--Gamma", "0.3:1.4:3", "--Lambda", "1"], "Gamma = 1.4"),
    (["family", "--Gamma", "", "--Lambda", "1"], "empty"),
    (["helix", "--Gamma", "0.5", "--Lambda", "1", "--tension", "0.5", "--diameter", "0"], "D = 0"),
    (["family", "--Gamma", "0.5", "--Lambda", "1", "--chunks", "x"], "--chunks"),
    (["family", "--Gamma", "0.5", "--Lambda", "1", "--scheduler", "nowhere"], "scheduler"),
])
def test_cli_bad_input_exit_2_one_line_nothing_written(tmp_path, capsys, argv, name):
    store = tmp_path / "s.zarr"
    rc, _, err = run(capsys, "sweep", *argv, "--out", str(store), "--quiet")
    assert rc == 2 and err.count("\n") == 1 and name in err, err
    assert not store.exists()


def test_cli_plot_bad_input(tmp_path, capsys, helix_ds):
    rc, _, err = run(capsys, "sweep", "plot", str(tmp_path / "none.zarr"), "--var", "width", "--out", "x.png")
    assert rc == 2 and "does not exist" in err
    with pytest.raises(SystemExit) as e:
        main(["sweep", "clamped", "--Gamma", "0.5"])
    assert e.value.code == 2


def test_phase_diagrams(family_serial, helix_ds):
    from matplotlib.figure import Figure

    from tendril.figures.phase import plot_contact_tension, plot_family_map, plot_map, plot_tstar

    for draw, label in ((lambda ax: plot_tstar(helix_ds, ax), "T_star_over_Tc [1]"),
                        (lambda ax: plot_contact_tension(helix_ds, ax), "tension_min [EI1 K^2]"),
                        (lambda ax: plot_family_map(family_serial, "length_excess", Lambda=2.0, ax=ax),
                         "length_excess [1/K]"),
                        (lambda ax: plot_map(family_serial, "width", relative=True, log=True, ax=ax), "width [1/K]")):
        ax = Figure().add_subplot()
        assert draw(ax) is ax
        assert ax.figure.axes[-1].get_ylabel() == label
    with pytest.raises(ParameterError, match="choose one of"):
        plot_map(family_serial, "status")
    with pytest.raises(ParameterError, match="kind 'family'"):
        plot_family_map(helix_ds)


def test_a_hidden_temporary_in_the_done_flags_is_not_a_flag(tmp_path):
    """A writer killed while it wrote a done flag leaves its temporary (a hidden name) behind: it must
    not count as a finished block, and the resume recomputes that block."""
    store = tmp_path / "t.zarr"
    sweep("family", FAMILY_GRID, n=20, scheduler="serial", chunks=1, store=store, progress=False)
    flags = store / ".tendril-done"
    os.remove(flags / "0.0")
    (flags / ".0.0.deadbeef.0").write_text("")
    with pytest.raises(ParameterError, match="incomplete: 5 of 6 chunks"):
        open_sweep(store)
    sweep("family", FAMILY_GRID, n=20, scheduler="serial", chunks=1, store=store, progress=False)
    assert _done(store) == {f"{i}.{j}" for i in range(2) for j in range(3)}
    open_sweep(store)
