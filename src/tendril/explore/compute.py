"""What one explorer view shows, computed with the public API: the perversion (sections 3.2, 7) by
:func:`tendril.orbits.perversion.continue_perversion` (what :func:`tendril.solve_perversion` calls),
warm-started from the nearest recent orbit of the same rod, its 3-D rod (:func:`tendril.rod_shape`,
:func:`tendril.tube_mesh`), self-contact for the diameter D (double-critical pairs closer than D,
:func:`tendril.geometry.thickness.double_critical_pairs`; the curvature bound (72); the limit of the
asymptotic helices, :func:`tendril.contact.self_contact_limit`), the ellipse (50) and the contact
boundary (82)-(83) in the curvature-torsion plane, the profiles along s, the perversion spring (60)
and the files to download.

Large arrays go to the page as base64 little-endian float32 (what WebGL draws from); the tube's faces
are not sent: the page builds them from the number of rings and sides (see :func:`tube_data`).
"""

from __future__ import annotations

import base64
import functools
import io
import json
import math
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import ConvergenceError, ParameterError, check_size
from .._version import __version__
from ..geometry.export import export_obj, export_stl
from ..geometry.frame import Shape, default_half_length, rod_shape
from ..geometry.mesh import tube_mesh
from ..geometry.thickness import double_critical_pairs
from ..helices.contact import allowed_region_polygon, self_contact_limit
from ..helices.equilibria import ellipse_points
from ..helices.springs import perversion_spring_extension, perversion_spring_tension
from ..model.rod import Rod
from ..orbits.perversion import Perversion, continue_perversion
from ..orbits.vocabulary import json_safe
from .params import MAX_RINGS, MAX_STEPS, ClampedView, View

__all__ = ["Explorer", "DOWNLOADS", "python_call", "ORBIT_COLUMNS", "tube_data", "contact_points", "profile_data",
           "file_data", "plane_data", "spring_data", "ring_count"]

#: Vertices of one ring of the drawn tube.
SIDES = 10
#: Rings per unit length of the drawn tube where the window allows (:data:`MAX_RINGS` caps them).
RINGS_PER_LENGTH = 5.0
#: The number of rings is rounded up to a multiple of this, so that a slider step keeps it (and the
#: page keeps the tube's faces and WebGL buffers: a new vertex count costs the 3-D view ~30 ms).
RING_STEP = 64
#: Points of the drawn profiles (and of the orbit in the curvature-torsion plane).
PROFILE_POINTS = 300
#: Recent orbits kept for warm starts.
RECENT = 8
#: A warm start is tried from an orbit whose asymptotic curvature is within this log-ratio (a slider
#: step); from farther away a solve from scratch (~2-5 ms by shooting) is faster than the prediction.
WARM_RANGE = 0.1
#: format -> (media type, file name)
DOWNLOADS = {"csv": ("text/csv", "perversion_orbit.csv"), "json": ("application/json", "perversion.json"),
             "stl": ("model/stl", "perversion.stl"), "obj": ("model/obj", "perversion.obj")}
ORBIT_COLUMNS = ("s", "F1", "F2", "F3", "kappa1", "kappa2", "kappa3", "curvature")


def _b64(a: NDArray, dtype: str) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype=dtype).tobytes()).decode("ascii")


def _list(a: NDArray, digits: int = 6) -> list[float]:
    return [float(f"{v:.{digits}g}") for v in np.asarray(a, dtype=float).ravel()]


class Explorer:
    """The computations behind the page; keeps the last orbits for warm starts (one per process: the
    server runs it in its worker process, one request at a time)."""

    def __init__(self) -> None:
        self._recent: list[Perversion] = []
        self._finite: Any = None

    def _clamped(self) -> Any:
        """The finite-rod part (:mod:`tendril.explore.clamped`), made on first use."""
        if self._finite is None:
            from .clamped import ClampedExplorer

            self._finite = ClampedExplorer()
        return self._finite

    # -- the orbit ---------------------------------------------------------------------------

    def perversion(self, view: View) -> tuple[Perversion, bool]:
        """(the perversion of ``view``, whether it was warm-started): from the recent orbit of the same
        rod nearest in asymptotic curvature when it is within :data:`WARM_RANGE`, else (or if that
        fails) from scratch."""
        h = view.helix
        prev = min((p for p in self._recent if p.rod == view.rod), default=None,
                   key=lambda p: abs(math.log(p.helix.curvature / h.curvature)))
        if prev is not None and prev.helix.curvature == h.curvature:
            return prev, True
        pv: Perversion | None = None
        if prev is not None and abs(math.log(prev.helix.curvature / h.curvature)) <= WARM_RANGE:
            try:
                pv = continue_perversion(view.rod, h, [(prev.helix.curvature, prev)])
            except ConvergenceError:
                pv = None
        warm = pv is not None
        if pv is None:
            pv = continue_perversion(view.rod, h, [])  # from scratch, at this very helix
        self._recent = [*(p for p in self._recent if p is not pv)][-(RECENT - 1):] + [pv]
        return pv, warm

    def shape(self, view: View, pv: Perversion) -> Shape:
        """The centerline on [-S, S], S = core + ``turns`` helix turns, at most :data:`MAX_RINGS` points
        and :data:`MAX_STEPS` integration steps."""
        S = default_half_length(pv, view.turns)
        check_size(f"the window s in [-{S:.6g}, {S:.6g}] (turns = {view.turns:g}) in steps <= 1", 2.0 * S, MAX_STEPS,
                   "fewer turns, or a tension farther from K^2/Gamma")
        return rod_shape(pv, np.linspace(-S, S, ring_count(2.0 * S)), max_step=min(1.0, max(0.05, 2.0 * S / MAX_STEPS)))

    # -- the view ----------------------------------------------------------------------------

    def view(self, view: View | ClampedView) -> dict[str, Any]:
        """Everything the page draws, as JSON values."""
        if isinstance(view, ClampedView):
            out: dict[str, Any] = self._clamped().view(view)
            return out
        t0 = time.perf_counter()
        pv, warm = self.perversion(view)
        t_solve = time.perf_counter() - t0
        shape = self.shape(view, pv)
        D = view.D
        numbers = self._numbers(view, pv, warm)
        contacts = contact_points(shape, D)
        numbers["contact_points"] = len(contacts["x"]) // 2
        numbers["solve_ms"] = 1e3 * t_solve
        out = {"query": view.query, "tube": tube_data(shape, D), "contacts": contacts,
                               "plane": plane_data(view.rod, D) | {"helices": {"kappa": [pv.helix.curvature] * 2,
                                                                           "tau": [pv.helix.torsion, -pv.helix.torsion]}},
                               "spring": {**spring_data(view.rod), "point": [numbers["extension"], pv.helix.tension]},
                               "python": python_call(view),
                               # the profiles along s; (curvature, twist) is also the orbit in the plane
                               "profiles": profile_data(shape)}
        numbers["compute_ms"] = 1e3 * (time.perf_counter() - t0)
        out["numbers"] = json_safe(numbers)  # NaN (no error estimate from shooting) is null
        return out

    def _numbers(self, view: View, pv: Perversion, warm: bool) -> dict[str, Any]:
        sec = pv.sections()
        d = sec["diagnostics"]
        h = pv.helix
        rod = view.rod
        nums: dict[str, Any] = {
            "T": h.tension, "mu": h.mu, "kappa": h.curvature, "tau": h.torsion, "spectrum": h.spectrum,
            "extension": perversion_spring_extension(rod, h.tension) * rod.K / (2.0 * math.pi),
            "width": pv.width, "length_excess": pv.length_excess, "max_kappa3": pv.max_twist_density,
            "kappa1_0": sec["summary"]["kappa1_0"], "drift": d["drift"],
            "connection_residual": d["connection_residual"], "error_estimate": d["error_estimate"],
            "end_distance": d["end_distance"], "method": d["method"], "iterations": d["iterations"],
            "warm_start": warm, "K": rod.K, "Lambda": rod.Lambda, "Gamma": rod.Gamma, "D": view.D,
        }
        nums |= _contact_limit(rod, view.D)
        if view.si and rod.scales is not None:
            sc = rod.scales
            nums["si"] = {"F_N": h.tension * sc.force_N, "kappa_per_m": h.curvature / sc.length_m,
                          "tau_per_m": h.torsion / sc.length_m, "width_m": pv.width * sc.length_m,
                          "length_excess_m": pv.length_excess * sc.length_m, "force_unit_N": sc.force_N,
                          "length_unit_m": sc.length_m}
        return nums

    # -- downloads ---------------------------------------------------------------------------

    def download(self, view: View | ClampedView, fmt: str) -> bytes:
        """The file ``fmt`` (:data:`DOWNLOADS`) of ``view``: the orbit as CSV (columns
        :data:`ORBIT_COLUMNS` on the drawn grid) or JSON (``Perversion.to_dict()`` with the version and
        the view), the tube as STL or OBJ (:func:`tendril.export_stl`, :func:`tendril.export_obj`)."""
        if isinstance(view, ClampedView):
            data: bytes = self._clamped().download(view, fmt)
            return data
        pv, _ = self.perversion(view)
        shape = self.shape(view, pv)
        return file_data(shape, fmt, {"tendril_version": __version__, "view": view.query, **pv.to_dict()}, view.D)


def ring_count(length: float) -> int:
    """Rings of a drawn tube of this length: :data:`RINGS_PER_LENGTH` per unit length rounded up to a
    multiple of :data:`RING_STEP`, at least 64, at most :data:`MAX_RINGS`, plus the closing one."""
    n = RING_STEP * math.ceil(length * RINGS_PER_LENGTH / RING_STEP)
    return int(min(MAX_RINGS, max(64, n))) + 1


def file_data(shape: Shape, fmt: str, doc: dict[str, Any], D: float) -> bytes:
    """The download ``fmt`` of a drawn rod: the orbit on the drawn grid as CSV (:data:`ORBIT_COLUMNS`),
    the document ``doc`` as JSON, the tube as STL or OBJ (:func:`tendril.export_stl`, :func:`tendril.export_obj`)."""
    if fmt == "csv":
        X = shape.states
        buf = io.StringIO()
        np.savetxt(buf, np.column_stack([shape.s, X, np.hypot(X[:, 3], X[:, 4])]), delimiter=",",
                   header=",".join(ORBIT_COLUMNS), comments="", fmt="%.17g")
        return buf.getvalue().encode()
    if fmt == "json":
        return json.dumps(json_safe(doc), indent=1, allow_nan=False).encode()
    writer = {"stl": export_stl, "obj": export_obj}[fmt]
    with tempfile.TemporaryDirectory(prefix="tendril-explore-") as tmp:
        path = Path(tmp) / DOWNLOADS[fmt][1]
        writer(shape, path, diameter=max(D, 1e-3), sides=24)
        return path.read_bytes()


def tube_data(shape: Shape, D: float) -> dict[str, Any]:
    """The tube of diameter D around ``shape`` (:func:`tendril.tube_mesh`): the vertices in base64
    float32, the handedness sign per ring (+1 right-handed, -1 left-handed) in base64 int8, and the
    ``rings`` and ``sides`` from which the page builds the faces (the layout of :func:`tendril.tube_mesh`
    with caps: ring quads as two triangles, then a fan at each end), so the faces, the same for every
    view with the same number of rings, never travel."""
    mesh = tube_mesh(shape, max(D, 1e-3), sides=SIDES, caps=True)
    v = mesh.vertices
    return {"x": _b64(v[:, 0], "<f4"), "y": _b64(v[:, 1], "<f4"), "z": _b64(v[:, 2], "<f4"),
            "hand": _b64(mesh.point_data["handedness"][: mesh.rings * mesh.sides : mesh.sides], "i1"), "rings": int(mesh.rings), "sides": int(mesh.sides),
            "vertices": int(v.shape[0]), "faces": int(mesh.faces.shape[0])}


def profile_data(shape: Shape) -> dict[str, str]:
    """Curvature and twist along s (at most :data:`PROFILE_POINTS`), in base64."""
    every = max(1, math.ceil(shape.s.size / PROFILE_POINTS))
    return {k: _b64(a[::every], "<f4") for k, a in (("s", shape.s), ("curvature", shape.curvature),
                                                    ("twist", shape.twist_density))}


def contact_points(shape: Shape, D: float) -> dict[str, list[float]]:
    """Points where a rod of diameter D overlaps itself: both ends of every double-critical pair
    closer than D, and where the curvature exceeds 2/D (72)."""
    pts: list[NDArray] = []
    if D > 0.0:
        for c in double_critical_pairs(shape, D):
            if c.distance < D:
                pts += [c.x1, c.x2]
        over = shape.curvature > 2.0 / D
        if np.any(over):
            i = int(np.argmax(np.where(over, shape.curvature, -np.inf)))
            pts += [shape.x[i], shape.x[i]]
    P = np.array(pts).reshape(-1, 3)
    return {"x": _list(P[:, 0]), "y": _list(P[:, 1]), "z": _list(P[:, 2])}


@functools.lru_cache(maxsize=64)
def _contact_limit(rod: Rod, D: float) -> dict[str, Any]:
    """The tightest asymptotic helix a rod of diameter D allows (Figs. 13-14)."""
    try:
        lim = self_contact_limit(rod, D)
    except ParameterError:  # D = 0 or thinner than double precision resolves: no contact limit
        return {"contact_tension": 0.0, "contact_kappa": rod.K, "contact_active": "none"}
    return {"contact_tension": lim.tension_min, "contact_kappa": lim.kappa_max, "contact_active": lim.active}


@functools.lru_cache(maxsize=64)
def plane_data(rod: Rod, D: float) -> dict[str, Any]:
    """The ellipse (50) and the boundary of the helices allowed for diameter D (82)-(83), Fig. 13."""
    ek, et = ellipse_points(rod, 121)
    plane: dict[str, Any] = {"ellipse": {"kappa": _list(ek), "tau": _list(et)}}
    if D > 0.0:
        bk, bt = allowed_region_polygon(D, 0.55 * rod.K / math.sqrt(rod.Gamma), 100)
        plane["boundary"] = {"kappa": _list(bk), "tau": _list(bt)}
    return plane


@functools.lru_cache(maxsize=64)
def spring_data(rod: Rod) -> dict[str, list[float]]:
    """T(delta) of the perversion spring (60), delta = d K/(2 pi) the fractional extension (63)."""
    delta = np.linspace(0.0, 1.0, 101)
    return {"ext": _list(delta), "T": [float(f"{perversion_spring_tension(rod, 2 * math.pi * x / rod.K):.6g}")
                                       for x in delta]}


def python_call(view: View) -> str:
    """The ``tendril`` calls that reproduce ``view`` (the orbit, the 3-D rod and its mesh)."""
    q = view.query
    if view.si:
        rod = (f"rod = tendril.Rod.from_material(E={q['E']!r}, poisson={q['nu']!r}, "
               f"section=tendril.CrossSection.circle({q['wire']!r}), curvature=1 / {q['R']!r})\n"
               f"T = {q['F']!r} / rod.scales.force_N  # the force in N, in units of EI1 K^2\n")
        call = "tendril.solve_perversion(rod, T)"
    else:
        if "nu" in q:
            rod = f"rod = tendril.Rod(Lambda=1.0, Gamma=1 / (1 + {q['nu']!r}))  # circular section, nu = {q['nu']!r}\n"
        else:
            rod = f"rod = tendril.Rod(Lambda={q['Lambda']!r}, Gamma={q['Gamma']!r})\n"
        if "ext" in q:
            rod += (f"T = tendril.springs.perversion_spring_tension(rod, 2 * math.pi * {q['ext']!r})"
                    "  # fractional extension (63)\n")
            call = "tendril.solve_perversion(rod, T)"
        elif "T" in q:
            call = f"tendril.solve_perversion(rod, {q['T']!r})"
        else:
            call = f"tendril.solve_perversion(rod, mu={q['mu']!r})"
    return ("import math\n\nimport numpy as np\n\nimport tendril\n\n" + rod + f"pv = {call}\n"
            f"S = pv.core_half_length + {view.turns!r} * pv.turn_length  # the core and {view.turns:g} helix turns\n"
            "shape = tendril.rod_shape(pv, np.linspace(-S, S, 801))\n"
            f"mesh = tendril.tube_mesh(shape, {view.D!r})\n"
            "print(pv.helix.curvature, pv.width, pv.length_excess)\n")
