"""Tube meshes around a rod's centerline: vertices, triangles, normals and per-point data.

The cross-section circle of radius D/2 is swept along the centerline in one of two frames:

* 'rmf' (default): the rotation-minimising (Bishop) frame u1 = cos(phi) d1 + sin(phi) d2,
  u2 = d3 x u1 with phi(s) = -int_0^s kappa3: it has no twist about the tangent (u1' is parallel
  to d3), so the quads between rings are nearly planar and the enclosed volume converges at
  second order in the ring spacing;
* 'directors': the material frame (d1, d2) of :func:`tendril.frame.rod_shape`, so the seam of the
  mesh (or a texture) follows the twist of the rod (d_i' = kappa x d_i, eq. (3)).  The quads are
  skewed by kappa3 x (ring spacing), which makes the enclosed volume only first-order accurate.

Everything is vectorised over rings and sides.  Point data for two-colour rendering of a
perversion: radius, arclength, curvature, twist density kappa3, Frenet torsion and the handedness
sign (+1 right-handed, -1 left-handed, from the sign of the torsion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._frozen import immutable
from .._validate import ParameterError, check_choice, check_int, check_real, check_size
from ..model.solution import RodSolution
from .frame import MAX_STEPS, Shape, _arclengths, arclength_grid, default_half_length, rod_shape

__all__ = ["TubeMesh", "tube_mesh", "shape_of", "MAX_SIDES", "MAX_VERTICES", "MAX_RINGS_PER_LENGTH"]

#: Largest number of vertices of one ring of a tube.
MAX_SIDES = 1024
#: Largest number of vertices of one tube mesh (memory: ~0.3 kB a vertex while it is built, measured,
#: so ~1.5 GB at the cap), and of the points of one .vtp export.
MAX_VERTICES = 5e6
#: Largest density of rings (or, for .vtp, points) per unit arclength.
MAX_RINGS_PER_LENGTH = 1e4


@immutable
@dataclass(frozen=True)
class TubeMesh:
    """A triangulated tube.

    ``vertices`` (nv, 3), ``faces`` (nf, 3) vertex indices (counter-clockwise seen from outside),
    ``normals`` (nv, 3) unit outward vertex normals, ``point_data`` name -> (nv,) array
    ('radius', 's', 'curvature', 'twist_density', 'torsion', 'handedness').  The first
    ``rings * sides`` vertices are the rings (ring-major); with caps, each end adds ``sides``
    rim vertices and one centre.
    """

    vertices: NDArray
    faces: NDArray
    normals: NDArray
    point_data: dict[str, NDArray] = field(repr=False)
    diameter: float
    rings: int
    sides: int
    caps: bool
    frame: str


def shape_of(source: RodSolution | Shape, *, s: ArrayLike | None = None,
             rings_per_length: float | None = None) -> Shape:
    """The :class:`tendril.frame.Shape` to draw: ``source`` itself if it is a Shape and neither
    ``s`` nor ``rings_per_length`` is given; else ``source`` at the arclengths ``s``, or on a
    uniform grid with ``rings_per_length`` points per unit length (default 8, at most
    :data:`MAX_RINGS_PER_LENGTH`) over the Shape's range or, for an orbit, over its core plus three
    helix turns each way.  At most :data:`tendril.geometry.frame.MAX_STEPS` points."""
    return _shape_of(source, s, rings_per_length, 1, MAX_STEPS, "points")


def _shape_of(source: RodSolution | Shape, s: ArrayLike | None, rings_per_length: float | None,
              per_point: int, limit: float, what: str) -> Shape:
    """:func:`shape_of`, refusing (before any work) a grid whose points times ``per_point`` exceed ``limit``."""
    if s is not None and rings_per_length is not None:
        raise ParameterError("give at most one of s and rings_per_length")
    if not isinstance(source, (Shape, RodSolution)):
        raise ParameterError(f"source must be a RodSolution or a Shape, got {type(source).__name__}")
    if s is not None:
        s = _arclengths("s", s)
        check_size(f"{s.size} arclengths s" + (f" x {per_point} sides" if per_point > 1 else ""),
                   s.size * per_point, limit, f"fewer {what}")
        return source.resample(s) if isinstance(source, Shape) else rod_shape(source, s)
    if isinstance(source, Shape) and rings_per_length is None:
        check_size(f"a Shape of {source.s.size} points" + (f" x {per_point} sides" if per_point > 1 else ""),
                   source.s.size * per_point, limit, f"fewer {what}")
        return source
    rpl = check_real("rings_per_length", 8.0 if rings_per_length is None else rings_per_length, lo=0.0,
                     hi=MAX_RINGS_PER_LENGTH, hi_closed=True)
    if isinstance(source, Shape):
        a, b = float(source.s[0]), float(source.s[-1])
    else:
        S = default_half_length(source)
        a, b = -S, S
    n = max(math.ceil((b - a) * rpl), 1) + 1
    check_size(f"rings_per_length = {rpl:.6g} over an arclength of {b - a:.6g}"
               + (f" x {per_point} sides" if per_point > 1 else ""), n * per_point, limit,
               f"fewer {what}: a smaller rings_per_length or a shorter piece")
    if isinstance(source, Shape):
        return source.resample(np.linspace(a, b, n))
    return rod_shape(source, arclength_grid(source, ds=1.0 / rpl))


def tube_mesh(source: RodSolution | Shape, diameter: float, *, s: ArrayLike | None = None,
              rings_per_length: float | None = None, sides: int = 16, caps: bool = True,
              frame: str = "rmf") -> TubeMesh:
    """Tube of diameter ``diameter`` around the centerline of ``source``.

    ``s`` / ``rings_per_length`` choose the rings (see :func:`shape_of`); ``sides`` vertices per
    ring (3 to :data:`MAX_SIDES`); ``caps`` closes both ends with flat discs (a watertight solid, e.g. for
    3-D printing); ``frame`` 'directors' or 'rmf' (see the module docstring).  At most
    :data:`MAX_VERTICES` vertices (rings x sides), checked before any work.
    """
    D = check_real("diameter", diameter, lo=0.0)
    sides = check_int("sides", sides, lo=3, hi=MAX_SIDES)
    if not isinstance(caps, (bool, np.bool_)):
        raise ParameterError(f"caps = {caps!r} is not a boolean; valid: True or False")
    check_choice("frame", frame, ("directors", "rmf"))
    shape = _shape_of(source, s, rings_per_length, sides, MAX_VERTICES, "mesh vertices (rings x sides)")
    n = shape.s.size
    if n < 2:
        raise ParameterError(f"a tube needs at least 2 rings, got {n}")
    t = shape.tangent
    u1, u2 = shape.d[:, 0], shape.d[:, 1]
    if frame == "rmf":
        k3 = shape.twist_density
        phi = -np.concatenate([[0.0], np.cumsum(0.5 * np.diff(shape.s) * (k3[1:] + k3[:-1]))])
        i0 = int(np.argmin(np.abs(shape.s)))  # phi = 0 at the point nearest s = 0
        phi = phi - phi[i0]
        c, sn = np.cos(phi)[:, None], np.sin(phi)[:, None]
        u1, u2 = c * u1 + sn * u2, c * u2 - sn * u1
    r = 0.5 * D
    th = 2.0 * math.pi * np.arange(sides) / sides
    radial = np.cos(th)[None, :, None] * u1[:, None, :] + np.sin(th)[None, :, None] * u2[:, None, :]
    verts = (shape.x[:, None, :] + r * radial).reshape(-1, 3)
    normals = radial.reshape(-1, 3)

    i = np.arange(n - 1)[:, None] * sides
    j = np.arange(sides)[None, :]
    a, b = i + j, i + (j + 1) % sides
    c_, d_ = a + sides, b + sides
    faces = np.concatenate([np.stack([a, b, d_], -1).reshape(-1, 3), np.stack([a, d_, c_], -1).reshape(-1, 3)])
    ring_of = np.repeat(np.arange(n), sides)

    if caps:
        rim0, rim1 = verts[:sides], verts[-sides:]
        base = n * sides
        verts = np.concatenate([verts, rim0, shape.x[:1], rim1, shape.x[-1:]])
        normals = np.concatenate([normals, np.repeat(-t[:1], sides + 1, 0), np.repeat(t[-1:], sides + 1, 0)])
        c0, c1 = base + sides, base + 2 * sides + 1
        jj = np.arange(sides)
        fan0 = np.stack([np.full(sides, c0), base + (jj + 1) % sides, base + jj], -1)
        fan1 = np.stack([np.full(sides, c1), c0 + 1 + jj, c0 + 1 + (jj + 1) % sides], -1)
        faces = np.concatenate([faces, fan0, fan1])
        ring_of = np.concatenate([ring_of, np.zeros(sides + 1, int), np.full(sides + 1, n - 1)])

    data = {
        "radius": np.full(ring_of.size, r),
        "s": shape.s[ring_of],
        "curvature": shape.curvature[ring_of],
        "twist_density": shape.twist_density[ring_of],
        "torsion": shape.torsion[ring_of],
        "handedness": shape.handedness[ring_of],
    }
    return TubeMesh(vertices=verts, faces=faces.astype(np.int64), normals=normals, point_data=data,
                    diameter=D, rings=n, sides=sides, caps=caps, frame=frame)
