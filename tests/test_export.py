"""Tube meshes and file exports (tendril.mesh, tendril.export, `tendril export`), read back with
independent readers: xml.etree for .vtp, meshio for .obj/.stl; geometry against eq. (37)."""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from tendril import ParameterError, Rod
from tendril.cli import main
from tendril.export import export_obj, export_stl, export_vtp
from tendril.frame import HelixOrbit, rod_shape
from tendril.mesh import tube_mesh

meshio = pytest.importorskip("meshio")
ROD = Rod()
T = 0.5


def helix37(kappa, tau, s):
    lam = math.hypot(kappa, tau)
    r = kappa / lam**2
    return np.stack([r * np.cos(lam * s), r * np.sin(lam * s), tau * s / lam], axis=-1)


def distance_to_helix(points, kappa, tau, s_lo, s_hi):
    """Distance of each point to the arc s in [s_lo, s_hi] of the helix (37): dense sampling,
    then Newton on (h(s) - p) . h'(s) = 0, clipped to the arc."""
    lam = math.hypot(kappa, tau)
    r = kappa / lam**2
    grid = np.linspace(s_lo, s_hi, int((s_hi - s_lo) / 0.02) + 1)
    H = helix37(kappa, tau, grid)
    s = np.empty(len(points))
    for a in range(0, len(points), 256):  # chunks keep the distance matrix small
        p = points[a:a + 256]
        s[a:a + 256] = grid[np.argmin(((p[:, None, :] - H[None]) ** 2).sum(-1), axis=1)]
    for _ in range(30):
        h = helix37(kappa, tau, s)
        dh = np.stack([-r * lam * np.sin(lam * s), r * lam * np.cos(lam * s), np.full_like(s, tau / lam)], -1)
        d2h = np.stack([-r * lam**2 * np.cos(lam * s), -r * lam**2 * np.sin(lam * s), np.zeros_like(s)], -1)
        g = ((h - points) * dh).sum(-1)
        gp = (dh * dh).sum(-1) + ((h - points) * d2h).sum(-1)
        s = np.clip(s - g / gp, s_lo, s_hi)
    return np.linalg.norm(helix37(kappa, tau, s) - points, axis=1)


@pytest.fixture(scope="module")
def helix():
    o = HelixOrbit(ROD, T)
    return o, o.state[3], o.state[5]


def test_vtp_read_back_with_xml_parser(helix, tmp_path, statics_ref):
    o, k, t = helix
    s = np.linspace(-12.0, 15.0, 541)
    D = 0.35
    path = export_vtp(o, tmp_path / "rod.vtp", diameter=D, s=s)
    root = ET.parse(path).getroot()
    assert root.get("type") == "PolyData"
    piece = root.find("PolyData/Piece")
    assert int(piece.get("NumberOfPoints")) == s.size and int(piece.get("NumberOfLines")) == 1

    def arr(parent, name=None):
        for da in parent.iter("DataArray"):
            if name is None or da.get("Name") == name:
                vals = np.array(da.text.split(), dtype=float)
                nc = int(da.get("NumberOfComponents", "1"))
                return vals.reshape(-1, nc) if nc > 1 else vals
        raise AssertionError(f"no DataArray {name}")

    pts = arr(piece.find("Points"))
    assert pts.shape == (s.size, 3)
    pd = piece.find("PointData")
    np.testing.assert_allclose(arr(pd, "s"), s, atol=1e-13)
    np.testing.assert_allclose(pts, helix37(k, t, arr(pd, "s")), atol=1e-11)
    np.testing.assert_allclose(arr(pd, "radius"), D / 2, rtol=1e-15)
    ref = statics_ref["asymptotic_helix"][0]
    np.testing.assert_allclose(arr(pd, "curvature"), ref["curvature"], rtol=1e-10)
    np.testing.assert_allclose(arr(pd, "twist_density"), ref["torsion"], rtol=1e-10)
    assert arr(pd, "tangent").shape == (s.size, 3)
    lines = piece.find("Lines")
    np.testing.assert_array_equal(arr(lines, "connectivity"), np.arange(s.size))
    np.testing.assert_array_equal(arr(lines, "offsets"), [s.size])
    fd = root.find("PolyData/FieldData")
    assert arr(fd, "tension")[0] == pytest.approx(T) and arr(fd, "diameter")[0] == pytest.approx(D)
    assert [p.name for p in tmp_path.iterdir()] == ["rod.vtp"]  # no temporary left behind


@pytest.mark.parametrize("caps", [True, False])
def test_obj_read_back_with_meshio(helix, tmp_path, caps):
    o, k, t = helix
    s = np.linspace(-6.0, 9.0, 121)
    D, sides = 0.3, 12
    path = export_obj(o, tmp_path / "rod.obj", diameter=D, s=s, sides=sides, caps=caps)
    m = meshio.read(path)
    nv = s.size * sides + (2 if caps else 0)  # shared vertices: the caps reuse the end rings, plus two centres
    nf = 2 * (s.size - 1) * sides + (2 * sides if caps else 0)
    assert m.points.shape == (nv, 3)
    assert m.cells_dict["triangle"].shape == (nf, 3)
    d = distance_to_helix(m.points, k, t, s[0], s[-1])
    on_axis = d < 1e-8
    assert np.count_nonzero(on_axis) == (2 if caps else 0)  # the cap centres sit on the centerline ends
    np.testing.assert_allclose(d[~on_axis], D / 2, atol=1e-8)
    if caps:
        np.testing.assert_allclose(np.sort(m.points[on_axis], axis=0), np.sort(helix37(k, t, s[[0, -1]]), axis=0),
                                   atol=1e-8)
    vn = m.point_data["obj:vn"]
    assert vn.shape == (nv, 3)
    np.testing.assert_allclose(np.linalg.norm(vn, axis=1), 1.0, atol=1e-7)
    with open(path) as f:
        faces = [ln for ln in f if ln.startswith("f ")]
    assert all("//" in ln for ln in faces)  # faces reference the vertex normals


def test_stl_is_a_closed_outward_solid(helix, tmp_path):
    o, k, t = helix
    s = np.linspace(-8.0, 8.0, 161)
    D, sides = 0.4, 16
    path = export_stl(o, tmp_path / "rod.stl", diameter=D, s=s, sides=sides)
    m = meshio.read(path)
    tri = m.cells_dict["triangle"]
    assert tri.shape == (2 * (s.size - 1) * sides + 2 * sides, 3)
    P = m.points.astype(float)
    d = distance_to_helix(P, k, t, s[0], s[-1])
    assert np.sum(d < 1e-5) == 2  # the two cap centres
    np.testing.assert_allclose(d[d > 1e-5], D / 2, atol=2e-6)  # float32 coordinates
    # watertight: every edge in exactly two triangles; outward: positive signed volume close to
    # (cross-section polygon area) x (arclength) (Pappus-Guldin for a tube)
    e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    assert np.all(counts == 2)
    vol = np.einsum("ij,ij->i", P[tri[:, 0]], np.cross(P[tri[:, 1]], P[tri[:, 2]])).sum() / 6
    area = 0.5 * sides * (D / 2) ** 2 * math.sin(2 * math.pi / sides)
    assert vol == pytest.approx(area * (s[-1] - s[0]), rel=2e-3)


def test_mesh_frames_and_point_data():
    o = HelixOrbit(ROD, 0.8, handedness="left")
    sh = rod_shape(o, np.linspace(-5, 5, 201))
    D, sides = 0.2, 8
    m = tube_mesh(sh, D, sides=sides, caps=False, frame="directors")
    ring = m.vertices.reshape(sh.s.size, sides, 3)
    np.testing.assert_allclose(ring[:, 0], sh.x + D / 2 * sh.d[:, 0], atol=1e-15)  # seam on d1
    np.testing.assert_allclose(m.normals, (m.vertices - np.repeat(sh.x, sides, 0)) / (D / 2), atol=1e-12)
    assert np.all(m.point_data["handedness"] == -1)
    np.testing.assert_allclose(m.point_data["twist_density"], o.state[5])
    # rotation-minimising frame: the seam direction u1 turns with no component about the tangent
    r = tube_mesh(sh, D, sides=sides, caps=False, frame="rmf")
    u1 = (r.vertices.reshape(sh.s.size, sides, 3)[:, 0] - sh.x) / (D / 2)
    u2 = np.cross(sh.tangent, u1)
    du1 = np.gradient(u1, sh.s, axis=0)
    assert np.max(np.abs((du1 * u2).sum(1))[1:-1]) < 1e-3  # finite differences; kappa3 = 0.5 for d1
    phi = -o.state[5] * sh.s  # phi = -int_0^s kappa3 with kappa3 = tau constant
    np.testing.assert_allclose(u1, np.cos(phi)[:, None] * sh.d[:, 0] + np.sin(phi)[:, None] * sh.d[:, 1], atol=1e-12)
    assert np.max(np.abs((u1 * sh.tangent).sum(1))) < 1e-14
    with pytest.raises(ParameterError, match="sides"):
        tube_mesh(sh, D, sides=2)
    with pytest.raises(ParameterError, match="diameter"):
        tube_mesh(sh, 0.0)
    with pytest.raises(ParameterError, match="frame"):
        tube_mesh(sh, D, frame="frenet")


def test_rings_per_length(helix):
    o, _, _ = helix
    m = tube_mesh(o, 0.2, rings_per_length=4.0, sides=6, caps=False)
    lam = math.hypot(o.state[3], o.state[5])
    span = 2 * 3 * 2 * math.pi / lam  # three turns each way
    assert m.rings == math.ceil(span * 4.0) + 1


def test_cli_export_helix(tmp_path, capsys):
    out = tmp_path / "h.obj"
    rc = main(["export", "--helix", "--tension", "0.5", "--diameter", "0.3", "--out", str(out),
               "--sides", "10", "--rings-per-length", "4", "--json"])
    assert rc == 0
    m = meshio.read(out)
    lam = math.hypot(0.740185276541, 0.50637408166)  # statics.json, T = 0.5
    rings = math.ceil(2 * 3 * 2 * math.pi / lam * 4) + 1  # three turns each way, 4 per unit length
    assert m.points.shape[0] == rings * 10 + 2  # shared vertices, two cap centres
    assert '"max_diameter"' in capsys.readouterr().out  # --json: the vocabulary's keys
    rc = main(["export", "--helix", "--diameter", "0.3", "--out", str(tmp_path / "h.vtp")])
    assert rc == 0 and ET.parse(tmp_path / "h.vtp").getroot().get("type") == "PolyData"
    assert main(["export", "--helix", "--diameter", "-1", "--out", str(tmp_path / "x.stl")]) == 2
    assert main(["export", "--helix", "--diameter", "1", "--out", str(tmp_path / "x.xyz")]) == 2
    assert "format" in capsys.readouterr().err
    assert not (tmp_path / "x.stl").exists()


def test_cli_export_perversion(tmp_path):
    out = tmp_path / "p.stl"
    assert main(["export", "--mu", "-0.1", "--diameter", "0.3", "--length", "40", "--out", str(out)]) == 0
    m = meshio.read(out)
    assert m.cells_dict["triangle"].shape[0] == 2 * 320 * 16 + 2 * 16  # 321 rings over 40 at 8 per unit
