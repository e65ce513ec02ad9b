"""Figures and exports of clamped rods (issue 9, items 8-9)."""

from __future__ import annotations

import numpy as np
import pytest

from tendril import Rod
from tendril.finite import ClampedRod, force_extension, quasistatic, solve_clamped

pytest.importorskip("matplotlib")

PROBLEM = ClampedRod(Rod(), turns=2)
L = PROBLEM.L


@pytest.fixture(scope="module")
def solution():
    return solve_clamped(PROBLEM, z=0.6 * L)


@pytest.mark.slow
def test_force_extension_picture(tmp_path) -> None:
    from tendril.figures.finite import force_extension_picture

    b = force_extension(PROBLEM, perversions=1, z_min=0.7, straight_points=3)
    q = quasistatic(PROBLEM, L * np.array([0.95, 0.8, 0.7, 0.8, 0.95]))
    png, pdf = force_extension_picture(b, tmp_path, loop=q, shapes=2)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    assert pdf.read_bytes()[:5] == b"%PDF-"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["force_extension.pdf", "force_extension.png"]


def test_force_extension_axes_styles() -> None:
    """Stable pieces solid, unstable dashed (the straight rod below T_c1 under force control)."""
    from matplotlib.figure import Figure

    from tendril.figures.finite import force_extension_axes

    b = force_extension(PROBLEM, perversions=1, z_min=0.9, straight_points=5)
    ax = force_extension_axes(b, Figure().add_subplot())
    styles = {(line.get_color(), line.get_linestyle()) for line in ax.get_lines() if len(line.get_xdata()) > 1}
    assert ("0.35", "-") in styles and ("0.35", "--") in styles  # the straight rod: stable above T_c1, not below
    assert any(ls == "-" for c, ls in styles if c != "0.35")


def test_clamped_picture(tmp_path, solution) -> None:
    from tendril.figures.finite import clamped_picture

    png, _ = clamped_picture(solution, tmp_path)
    assert png.stat().st_size > 10_000


def test_export_clamped_shape_round_trip(tmp_path, solution) -> None:
    """A clamped shape through the existing writers, read back: the VTP points are the centerline,
    the OBJ/STL tube surrounds it at the radius and is watertight."""
    import xml.etree.ElementTree as ET

    import trimesh

    from tendril.geometry.export import export_obj, export_stl, export_vtp
    from tendril.geometry.frame import rod_shape

    s = np.linspace(0.0, L, 301)
    shape = rod_shape(solution, s, place=False)
    x = solution.centerline(s)
    assert np.max(np.abs(shape.x - x)) < 1e-8  # the geometry layer integrates the same centerline
    d = 0.2
    vtp = export_vtp(shape, tmp_path / "rod.vtp", diameter=d)
    arr = next(e for e in ET.parse(vtp).iter("DataArray") if e.get("Name") in ("Points", "points", None)
               and e.get("NumberOfComponents") == "3")
    pts = np.array(arr.text.split(), dtype=float).reshape(-1, 3)
    assert pts == pytest.approx(x, abs=1e-6)
    for writer, name in ((export_obj, "rod.obj"), (export_stl, "rod.stl")):
        mesh = trimesh.load(writer(shape, tmp_path / name, diameter=d), force="mesh")
        assert mesh.is_watertight
        dist = np.min(np.linalg.norm(mesh.vertices[:, None, :] - x[None, ::3, :], axis=2), axis=1)
        assert np.all(dist < 0.5 * d + 0.05)


def test_loop_jumps_drawn_vertical_at_their_z() -> None:
    """A jump of a quasi-static loop is drawn as a dotted vertical arrow at the z of its record,
    from the tension left to the tension landed on; the path on either side solid."""
    from matplotlib.figure import Figure

    from tendril import Status
    from tendril.continuation import Branch
    from tendril.figures.finite import force_extension_axes
    from tendril.finite.branches import BRANCH_COLUMNS
    from tendril.finite.quasistatic import Jump, Quasistatic

    rows = [  # the straight rod at z = L and a piece with one perversion
        {"z": L, "tension": 1.0, "mode": 0.0, "max_curvature": 0.0, "index_force": 0.0},
        {"z": 0.9 * L, "tension": 0.6, "mode": 1.0, "max_curvature": 0.5, "index_force": 1.0},
        {"z": 0.7 * L, "tension": 0.4, "mode": 1.0, "max_curvature": 0.6, "index_force": 1.0},
    ]
    table = {k: [r.get(k, 0.0) for r in rows] for k in BRANCH_COLUMNS} | {"ds": [0.0] * 3}
    b = Branch("z", table, [Status.SUCCESS] * 3, [""] * 3)
    jump = Jump(0.8 * L, "fold", 1, 0, 5.0, 4.9, 0.5, 0.3, 0)
    nan = np.full(3, np.nan)
    q = Quasistatic(L * np.array([0.75, 0.85, 0.9]), np.array([0.45, 0.35, 0.4]), nan, nan, nan, nan,
                    np.array([False, True, False]), np.zeros(3), (None, None, None), (jump,), -1.5)
    ax = force_extension_axes(b, Figure().add_subplot(), loop=q)
    arrows = [(a.xyann, a.xy, a.arrow_patch.get_linestyle()) for a in ax.texts]
    dotted = [(p, r) for p, r, ls in arrows if ls == ":"]
    assert dotted == [((0.8, 0.5), (0.8, 0.3))]
    assert ((0.75, 0.45), (0.8, 0.5), "-") in arrows and ((0.8, 0.3), (0.85, 0.35), "-") in arrows
    assert "-1.5" in ax.get_title()
