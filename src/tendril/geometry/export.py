"""3-D rods people can open: VTK polylines (ParaView) and tube meshes (OBJ, STL).

* ``.vtu`` (VTK XML UnstructuredGrid, written by meshio): the centerline as line cells with the point
  data below (meshio writes no field data); meshio reads it back and ParaView opens it.
* ``.vtp`` (VTK XML PolyData): the same polyline with point data radius (D/2), arclength,
  curvature, twist density kappa3, Frenet torsion, handedness, and the vectors tangent d3 and
  director d1; field data with the rod parameters, tension and diameter.  Hand-written (ASCII,
  full double precision, streamed): meshio writes and reads no PolyData, and VTK itself (the only
  library that does) is a ~100 MB dependency for ~40 lines of a fully specified format; the test
  reads it back with an XML parser.  In ParaView, the Tube filter with "Vary Radius: By Absolute
  Scalar" on 'radius' draws the rod.
* ``.obj`` / ``.stl``: the tube of :func:`tendril.mesh.tube_mesh`, written by trimesh (OBJ with
  shared vertices, welded by trimesh, so the capped tube is a closed surface, and per-vertex
  normals for smooth shading in Blender; binary STL with facet normals, for 3-D printing).

``length_scale`` multiplies every length written (coordinates, radius, arclength; curvatures are
divided by it): a rod in scaled units is written in metres with ``length_scale = L`` (the rod's
``scales.length_m``) and in millimetres, the unit slicers expect, with ``1000 L``.
All files are written atomically (:func:`tendril._io.atomic_path`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO
from xml.sax.saxutils import quoteattr

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._io import atomic_path
from .._validate import ParameterError, check_real
from ..model.solution import RodSolution
from .frame import Shape
from .mesh import MAX_RINGS_PER_LENGTH, MAX_VERTICES, TubeMesh, _shape_of, tube_mesh

if TYPE_CHECKING:
    import trimesh

__all__ = ["export_vtp", "export_vtu", "export_obj", "export_stl", "FORMATS"]

FORMATS = ("vtp", "vtu", "obj", "stl")


def export_vtp(source: RodSolution | Shape, path: str | os.PathLike, *, diameter: float,
               s: ArrayLike | None = None, points_per_length: float = 20.0, length_scale: float = 1.0) -> Path:
    """Write the centerline of ``source`` as a VTK PolyData polyline (.vtp); returns the path.

    ``s``: arclengths of the points (default: a Shape's own grid, or for an orbit
    ``points_per_length`` points per unit length, at most 1e4, over its core plus three helix turns
    each way); at most :data:`tendril.geometry.mesh.MAX_VERTICES` points, checked before any work.
    The file is written as it is formatted (streamed into its temporary), not built in memory first.
    ``length_scale``: see the module docstring.
    """
    shape, point_data, field, L = _polyline(source, diameter, s, points_per_length, length_scale)
    n = shape.s.size
    with atomic_path(path) as tmp, open(tmp, "w") as out:
        out.write('<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
                  'header_type="UInt64">\n  <PolyData>\n')
        out.write("    <FieldData>\n")
        for name, value in field.items():
            _data_array(out, name, np.atleast_1d(np.asarray(value, dtype=float)), tuples=True)
        out.write("    </FieldData>\n")
        out.write(f'    <Piece NumberOfPoints="{n}" NumberOfVerts="0" NumberOfLines="1" NumberOfStrips="0" '
                  'NumberOfPolys="0">\n')
        out.write('      <PointData Scalars="radius" Vectors="tangent">\n')
        for name, arr in point_data.items():
            _data_array(out, name, arr)
        out.write("      </PointData>\n      <Points>\n")
        _data_array(out, "Points", L * shape.x)
        out.write("      </Points>\n      <Lines>\n")
        _data_array(out, "connectivity", np.arange(n, dtype=np.int64))
        _data_array(out, "offsets", np.array([n], dtype=np.int64))
        out.write("      </Lines>\n    </Piece>\n  </PolyData>\n</VTKFile>\n")
    return Path(path)


def export_vtu(source: RodSolution | Shape, path: str | os.PathLike, *, diameter: float,
               s: ArrayLike | None = None, points_per_length: float = 20.0, length_scale: float = 1.0) -> Path:
    """Write the centerline of ``source`` as VTK XML UnstructuredGrid (.vtu) line cells with the point
    data of :func:`export_vtp`, by meshio (binary, zlib); returns the path (arguments as
    :func:`export_vtp`).  meshio 5 writes no VTK field data, so the rod parameters are only in the .vtp."""
    shape, point_data, _, L = _polyline(source, diameter, s, points_per_length, length_scale)
    try:
        import meshio
    except ImportError:  # pragma: no cover - depends on the installation
        raise ImportError("VTU export needs meshio: pip install 'tendril-rods[export]'") from None
    n = shape.s.size
    lines = np.column_stack([np.arange(n - 1), np.arange(1, n)])
    mesh = meshio.Mesh(L * shape.x, [("line", lines)], point_data=point_data)
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")
    return Path(path)


def _polyline(source: RodSolution | Shape, diameter: float, s: ArrayLike | None, points_per_length: float,
              length_scale: float) -> tuple[Shape, dict[str, NDArray], dict[str, float], float]:
    """(shape, point data, field data, length scale) of a .vtp/.vtu polyline, lengths scaled."""
    D = check_real("diameter", diameter, lo=0.0)
    L = check_real("length_scale", length_scale, lo=0.0)
    if isinstance(source, Shape) or s is not None:
        shape = _shape_of(source, s, None, 1, MAX_VERTICES, "points")
    else:
        ppl = check_real("points_per_length", points_per_length, lo=0.0, hi=MAX_RINGS_PER_LENGTH, hi_closed=True)
        shape = _shape_of(source, None, ppl, 1, MAX_VERTICES, "points")
    n = shape.s.size
    point_data: dict[str, NDArray] = {
        "radius": np.full(n, 0.5 * D * L), "s": L * shape.s, "curvature": shape.curvature / L,
        "twist_density": shape.twist_density / L, "torsion": shape.torsion / L,
        "handedness": shape.handedness.astype(np.int32), "tangent": shape.tangent, "d1": shape.d[:, 0],
    }
    field = _field_data(shape, D * L) | {"length_scale": L}  # the diameter in the file's unit
    return shape, point_data, field, L


def export_obj(source: RodSolution | Shape | TubeMesh, path: str | os.PathLike, *, diameter: float | None = None,
               length_scale: float = 1.0, **mesh_options: Any) -> Path:
    """Write the tube mesh of ``source`` as Wavefront OBJ with shared vertices and vertex normals
    (a capped tube is watertight); returns the path.

    ``source`` is a ready :class:`tendril.mesh.TubeMesh`, or an orbit/Shape meshed by
    :func:`tendril.mesh.tube_mesh` with ``diameter`` and ``mesh_options`` (s, rings_per_length,
    sides, caps, frame).  ``length_scale``: see the module docstring.
    """
    mesh = _mesh(source, diameter, mesh_options)
    tm = _trimesh(mesh, length_scale)
    tm.merge_vertices(merge_norm=True, merge_tex=True)  # the caps' rim copies become the end rings' vertices
    data = tm.export(file_type="obj", include_normals=True, include_color=False,
                                 include_texture=False, header=None, digits=12)
    if not isinstance(data, str):  # trimesh's export() may return str, bytes or dict; OBJ is text
        raise TypeError(f"trimesh exported OBJ as {type(data).__name__}, expected str")
    with atomic_path(path) as tmp:
        tmp.write_text(data)
    return Path(path)


def export_stl(source: RodSolution | Shape | TubeMesh, path: str | os.PathLike, *, diameter: float | None = None,
               length_scale: float = 1.0, **mesh_options: Any) -> Path:
    """Write the tube mesh of ``source`` as binary STL; returns the path (arguments as
    :func:`export_obj`)."""
    mesh = _mesh(source, diameter, mesh_options)
    data = _trimesh(mesh, length_scale).export(file_type="stl")
    if not isinstance(data, bytes):  # trimesh's export() may return str, bytes or dict; binary STL is bytes
        raise TypeError(f"trimesh exported STL as {type(data).__name__}, expected bytes")
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


_MESH_OPTIONS = ("s", "rings_per_length", "sides", "caps", "frame")


def _mesh(source: RodSolution | Shape | TubeMesh, diameter: float | None, options: dict[str, Any]) -> TubeMesh:
    unknown = sorted(set(options) - set(_MESH_OPTIONS))
    if unknown:
        raise ParameterError(f"unknown mesh option(s) {', '.join(map(repr, unknown))}; valid: "
                             f"{', '.join(_MESH_OPTIONS)}")
    if isinstance(source, TubeMesh):
        if diameter is not None or options:
            raise ParameterError("a TubeMesh is written as it is; give diameter and mesh options only "
                                 "with an orbit or a Shape")
        return source
    if diameter is None:
        raise ParameterError("diameter is required to mesh an orbit or a Shape")
    return tube_mesh(source, diameter, **options)


def _trimesh(mesh: TubeMesh, length_scale: float = 1.0) -> trimesh.Trimesh:
    L = check_real("length_scale", length_scale, lo=0.0)
    try:
        import trimesh
    except ImportError:  # pragma: no cover - depends on the installation
        raise ImportError("OBJ/STL export needs trimesh: pip install 'tendril-rods[export]'") from None
    return trimesh.Trimesh(vertices=L * mesh.vertices, faces=mesh.faces, vertex_normals=mesh.normals,
                           process=False, validate=False)


def _field_data(shape: Shape, D: float) -> dict[str, float]:
    fd: dict[str, float] = {"diameter": D}
    orbit = shape.orbit
    if orbit is not None:
        rod = orbit.rod
        fd.update(K=rod.K, Lambda=rod.Lambda, Gamma=rod.Gamma, tension=orbit.tension)
    return fd


_VTK_TYPES = {"f": "Float64", "i": "Int64"}


def _data_array(out: TextIO, name: str, arr: NDArray, *, tuples: bool = False) -> None:
    arr = np.asarray(arr)
    kind = "i" if np.issubdtype(arr.dtype, np.integer) else "f"
    vtype = "Int32" if arr.dtype == np.int32 else _VTK_TYPES[kind]
    ncomp = 1 if arr.ndim == 1 else arr.shape[1]
    extra = f' NumberOfTuples="{arr.shape[0]}"' if tuples else ""
    out.write(f'        <DataArray type="{vtype}" Name={quoteattr(name)} NumberOfComponents="{ncomp}"{extra} '
              'format="ascii">\n')
    np.savetxt(out, arr.reshape(arr.shape[0], -1), fmt="%.17g" if kind == "f" else "%d", delimiter=" ")
    out.write("        </DataArray>\n")
