"""Self-contact along the whole rod: the largest admissible diameter and self-intersection.

A rod of diameter D around the centerline x(s) does not overlap itself when D/2 is at most the
thickness of the curve (Gonzalez and Maddocks), i.e. when both

* the local bound (72) holds everywhere: kappa(s) <= 2/D, and
* D is at most the smallest *double-critical* distance |x(s1) - x(s2)|: pairs of points, not
  neighbours along the rod, whose chord is normal to both tangents and where each point is a
  local minimum of the distance from the other (for a helix these are the points on consecutive
  turns of (78)-(81); section 3.4 and docs/errata.md item 16 give their closed form for helices only).

So D_max = min(2/max kappa, min double-critical distance).  Candidate pairs come from a k-d tree
(``scipy.spatial.cKDTree``) on a grid along the centerline (:func:`tendril.frame.rod_shape`), are
kept where the grid distance is a discrete local minimum in both arclengths, and are refined by
Newton's method on the gradient of |x(s1) - x(s2)|^2 using the sixth-order interpolant of the
dense centerline (:meth:`tendril.frame.Shape.interpolate`).

A perversion's centerline is mirror-symmetric about the plane through x(0) normal to the axis, so
wherever z(s) returns to 0 at s != 0 the points s and -s coincide: the rod passes through itself
(for K = 1, Gamma = 0.75 once kappa > 0.954967; docs/numerics.md).  :func:`first_self_intersection`
finds such crossings for any orbit as double-critical pairs at zero distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .._frozen import immutable
from .._validate import ConvergenceError, ParameterError, check_int, check_real, check_size
from ..model.solution import RodSolution
from .frame import MAX_STEPS, Shape, default_half_length, rod_shape

__all__ = ["Contact", "Thickness", "SelfIntersection", "double_critical_pairs", "max_diameter",
           "first_self_intersection", "core_self_intersects", "MIN_WINDOW"]

#: Shortest arclength window searched (a shorter one has no room for a contact, and its grid steps
#: are too fine for the interpolant).
MIN_WINDOW = 1e-6


@immutable
@dataclass(frozen=True)
class Contact:
    """A double-critical pair: the chord x(s2) - x(s1) is normal to both unit tangents t_i (to
    ``residual`` = max |t_i . (x2 - x1)|), each point a local distance minimum of the other, s1 < s2."""

    distance: float
    s1: float
    s2: float
    x1: NDArray
    x2: NDArray
    residual: float


@immutable
@dataclass(frozen=True)
class Thickness:
    """Largest admissible rod diameter of a centerline and where contact happens first.

    ``diameter`` = min(``curvature_diameter``, ``contact_diameter``); ``active`` names the
    constraint that sets it: 'curvature' (kappa <= 2/D at ``s_kappa_max``, eq. (72)) or
    'contact' (the double-critical pair ``contact``).  ``s1``, ``s2`` are the arclengths where a
    rod of diameter ``diameter`` first touches itself (s1 = s2 = ``s_kappa_max`` for
    'curvature').  ``contacts`` lists every distinct double-critical pair found closer than
    ``search_radius`` (ascending distance); ``contact_diameter`` is inf when there is none.
    ``s_range`` and ``ds`` are the window and grid searched.
    """

    diameter: float
    active: str
    s1: float
    s2: float
    curvature_diameter: float
    kappa_max: float
    s_kappa_max: float
    contact_diameter: float
    contact: Contact | None
    contacts: tuple[Contact, ...]
    search_radius: float
    s_range: tuple[float, float]
    ds: float


@immutable
@dataclass(frozen=True)
class SelfIntersection:
    """A point where the centerline passes through itself: x(s1) = x(s2) to ``distance``."""

    s1: float
    s2: float
    point: NDArray
    distance: float


def max_diameter(orbit: RodSolution, s_range: tuple[float, float] | None = None, *, ds: float = 0.05,
                 turns: float = 3.0, search_factor: float = 1.25) -> Thickness:
    """Largest diameter D of a rod around the centerline of ``orbit`` that does not overlap itself.

    Parameters
    ----------
    orbit : a :class:`tendril.model.solution.RodSolution` (a perversion, a :class:`tendril.frame.HelixOrbit`, ...).
    s_range : arclength window (s_min, s_max); default [-S, S] with S half the orbit's width plus
        ``turns`` turns of the asymptotic helix (:func:`tendril.frame.default_half_length`).
    ds : grid spacing of the search (refinement is continuous).
    search_factor : double-critical pairs are searched up to ``search_factor`` times the
        curvature bound 2/max kappa (farther pairs cannot be active).
    """
    search_factor = check_real("search_factor", search_factor, lo=1.0, hi=100.0, lo_closed=True, hi_closed=True)
    shape, lo, hi, ds = _shape_on(orbit, s_range, ds, turns)
    kappa_max, s_k = _max_curvature(orbit, shape, lo, hi, ds)
    curv_d = 2.0 / kappa_max if kappa_max > 0 else math.inf
    r = search_factor * curv_d if math.isfinite(curv_d) else 2.0 * (hi - lo)
    contacts = double_critical_pairs(shape, min(r, hi - lo))
    best = contacts[0] if contacts else None
    cd = best.distance if best else math.inf
    if best is not None and cd < curv_d:  # without a contact cd = inf: never below curv_d
        active, s1, s2 = "contact", best.s1, best.s2
    else:
        active, s1, s2 = "curvature", s_k, s_k
    return Thickness(diameter=min(cd, curv_d), active=active, s1=s1, s2=s2, curvature_diameter=curv_d,
                     kappa_max=kappa_max, s_kappa_max=s_k, contact_diameter=cd, contact=best,
                     contacts=tuple(contacts), search_radius=min(r, hi - lo), s_range=(lo, hi), ds=ds)


def first_self_intersection(orbit: RodSolution, s_range: tuple[float, float] | None = None, *,
                            ds: float = 0.05, turns: float = 3.0, tol: float = 1e-7) -> SelfIntersection | None:
    """Where the centerline of ``orbit`` passes through itself, or None if it does not in the window.

    Returns the crossing (double-critical pair at distance <= ``tol``) closest to s = 0 (smallest
    max(|s1|, |s2|)).  ``s_range``, ``ds``, ``turns`` as for :func:`max_diameter`.
    """
    tol = check_real("tol", tol, lo=0.0, hi=1.0, hi_closed=True)
    shape, lo, hi, ds = _shape_on(orbit, s_range, ds, turns)
    hits = [c for c in double_critical_pairs(shape, 4.0 * ds) if c.distance <= tol]
    if not hits:
        return None
    c = min(hits, key=lambda c: max(abs(c.s1), abs(c.s2)))
    return SelfIntersection(s1=c.s1, s2=c.s2, point=0.5 * (c.x1 + c.x2), distance=c.distance)


def core_self_intersects(orbit: RodSolution, *, ds: float = 0.05) -> bool:
    """Whether the centerline of a reversible (R1-symmetric) orbit passes through itself at a
    symmetric pair s, -s: the flag of the family table, without integrating the frame.

    The centerline of an R1-symmetric connection is mirror-symmetric about the plane through x(0)
    normal to the axis e3 = F/|F| (docs/numerics.md), so x(-s) = x(s) exactly when x(s) lies in
    that plane, i.e. when the axial advance z(s) - z(0) = int_0^s d3.e3 = int_0^s F3/T (F3 is even
    in s) returns to 0 for some s > 0.  z is integrated (trapezoids on a grid ``ds``) over the core
    (``core_half_length``, half the width) plus two helix turns (on the helices z only grows).  A
    crossing at an unsymmetric pair is not seen; :func:`first_self_intersection` finds every
    crossing (and integrates the frame: several times slower).  An orbit with a method
    ``_axial_returns(s)`` (a :class:`tendril.Perversion`) answers for the grid itself, from the
    exact integral of its interpolant, evaluated only where z can decrease."""
    ds = check_real("ds", ds, lo=0.0, hi=1.0, hi_closed=True)
    S = float(orbit.core_half_length) + 2.0 * float(orbit.turn_length)
    n = max(32, math.ceil(S / ds))
    s = np.arange(n + 1) * (S / n)  # np.linspace(0, S, n + 1), without its 10 us of Python per call
    s[-1] = S
    returns = getattr(orbit, "_axial_returns", None)
    if returns is not None:
        return bool(returns(s))
    F3 = orbit.evaluate(s)[:, 2]
    z = np.concatenate([[0.0], np.cumsum(0.5 * (F3[1:] + F3[:-1]) * np.diff(s))])
    return bool(np.any(z[2:] <= 0.0))


def double_critical_pairs(shape: Shape, radius: float, *, max_refine: int = 24) -> list[Contact]:
    """Double-critical pairs of the centerline of ``shape`` closer than ``radius``, ascending.

    Grid pairs within ``radius`` (k-d tree) that are discrete local minima of the distance in
    both indices, away from the window ends, are grouped into valleys of neighbouring pairs; the
    closest pair of each valley is refined by Newton's method (least-squares steps,
    so the flat valley of a helix is handled) on the quintic Hermite interpolant; a refined pair is
    kept if its chord is normal to both tangents (|t_i . chord| <= 1e-8 max(1, |chord|)), each point is a local minimum of the
    distance from the other, and it is not a neighbour pair (|s2 - s1| > 2 grid steps).
    Duplicates (same pair within 1e-6) are merged.  At most ``max_refine`` valleys, the closest,
    are refined.
    """
    radius = check_real("radius", radius, lo=0.0)
    max_refine = check_int("max_refine", max_refine, lo=1, hi=10_000)
    if not isinstance(shape, Shape):
        raise ParameterError(f"shape must be a tendril Shape (rod_shape(orbit, s)), got {type(shape).__name__}")
    x, s = shape.x, shape.s
    n = s.size
    if n < 5:
        raise ParameterError(f"shape has {n} points; need at least 5 to search for contacts")
    h = float(np.max(np.diff(s)))
    stride = max(1, int(min(radius / 64.0, _turn_length(shape) / 32.0) // h))
    idx = np.arange(0, n, stride)
    xc = x[idx]
    pairs = cKDTree(xc).query_pairs(radius, output_type="ndarray")
    if pairs.size == 0:
        return []
    i, j = pairs.min(axis=1), pairs.max(axis=1)
    keep = (i >= 1) & (j <= idx.size - 2) & (j - i >= 2)
    i, j = i[keep], j[keep]

    def f(a: NDArray, b: NDArray) -> NDArray:
        return np.sum((xc[a] - xc[b]) ** 2, axis=1)

    f0 = f(i, j)
    loc = (f0 <= f(i - 1, j)) & (f0 <= f(i + 1, j)) & (f0 <= f(i, j - 1)) & (f0 <= f(i, j + 1))
    i, j, f0 = i[loc], j[loc], f0[loc]
    if i.size == 0:
        return []
    # one start per valley: connected groups of neighbouring candidates (a helix's turn contact
    # is a whole line of them), each started from its closest member
    ij = np.stack([i, j], axis=1)
    links = cKDTree(ij).query_pairs(1.5, output_type="ndarray")
    graph = coo_matrix((np.ones(len(links)), (links[:, 0], links[:, 1])), shape=(i.size, i.size)) \
        if links.size else coo_matrix((i.size, i.size))
    _, group = connected_components(graph, directed=False)
    by_f = np.argsort(f0, kind="stable")
    _, first = np.unique(group[by_f], return_index=True)
    best = by_f[first]
    best = best[np.argsort(f0[best], kind="stable")][:max_refine]
    starts = np.stack([s[idx[i[best]]], s[idx[j[best]]]], axis=1)
    found: list[Contact] = []
    for s1, s2 in starts:
        c = _refine(shape, float(s1), float(s2), 2.0 * stride * h)
        if c is not None and not any(abs(c.s1 - o.s1) < 1e-6 and abs(c.s2 - o.s2) < 1e-6 for o in found):
            found.append(c)
    return sorted(found, key=lambda c: c.distance)


def _refine(shape: Shape, s1: float, s2: float, min_sep: float) -> Contact | None:
    """Newton on grad |x(s1) - x(s2)|^2 = 0 from a grid candidate; None if it does not land on a
    double-critical pair of local-minimum partners inside the window."""
    lo, hi = float(shape.s[0]), float(shape.s[-1])
    u = np.array([s1, s2])
    for _ in range(50):
        X, dX, d2X = shape.interpolate(u)
        D = X[0] - X[1]
        g = np.array([D @ dX[0], -(D @ dX[1])])
        H = np.array([[dX[0] @ dX[0] + D @ d2X[0], -(dX[0] @ dX[1])],
                      [-(dX[0] @ dX[1]), dX[1] @ dX[1] - D @ d2X[1]]])
        step = np.linalg.lstsq(H, -g, rcond=1e-10)[0]
        lim = 0.5 * (hi - lo)
        if np.max(np.abs(step)) > lim:
            step *= lim / np.max(np.abs(step))
        u = np.clip(u + step, lo, hi)
        if np.max(np.abs(step)) <= 1e-14 * max(1.0, float(np.max(np.abs(u)))):
            break
    X, dX, d2X = shape.interpolate(u)
    D = X[0] - X[1]
    dist = float(np.linalg.norm(D))
    if min(u[0] - lo, hi - u[0], u[1] - lo, hi - u[1]) <= 0.0 or abs(u[1] - u[0]) <= min_sep:
        return None
    t = dX / np.linalg.norm(dX, axis=1, keepdims=True)
    res = float(np.max(np.abs(t @ D)))
    partners = (dX[0] @ dX[0] + D @ d2X[0] > 0) and (dX[1] @ dX[1] - D @ d2X[1] > 0)
    if res > 1e-8 * max(dist, 1.0) or not partners:
        return None
    a, b = (0, 1) if u[0] < u[1] else (1, 0)
    return Contact(distance=dist, s1=float(u[a]), s2=float(u[b]), x1=X[a].copy(), x2=X[b].copy(), residual=res)


def _shape_on(orbit: RodSolution, s_range: tuple[float, float] | None, ds: float,
              turns: float) -> tuple[Shape, float, float, float]:
    ds = check_real("ds", ds, lo=0.0, hi=1.0, hi_closed=True)
    if not isinstance(orbit, RodSolution):
        raise ParameterError(f"orbit must be a RodSolution (a perversion, a HelixOrbit, ...), got {type(orbit).__name__}")
    if s_range is None:
        S = default_half_length(orbit, turns)
        lo, hi = -S, S
    else:
        try:
            a, b = s_range
        except (TypeError, ValueError):
            raise ParameterError(f"s_range = {s_range!r} must be a pair (s_min, s_max)") from None
        lo, hi = check_real("s_range[0]", a), check_real("s_range[1]", b)
        if not hi - lo >= MIN_WINDOW:
            raise ParameterError(f"s_range = {s_range!r} must have s_max - s_min >= {MIN_WINDOW:g}")
    # grid points, and the integration steps (at most min(ds, 0.05), outward from s = 0)
    n = (hi - lo) / ds
    steps = n + (max(hi, 0.0) - min(lo, 0.0)) / min(ds, 0.05)
    check_size(f"the window s in [{lo:.6g}, {hi:.6g}] with ds = {ds:.6g}", steps, MAX_STEPS,
               "a shorter s_range or a larger ds")
    grid = np.linspace(lo, hi, max(math.ceil(n), 4) + 1)
    return rod_shape(orbit, grid, max_step=min(ds, 0.05)), lo, hi, float(grid[1] - grid[0])


def _max_curvature(orbit: RodSolution, shape: Shape, lo: float, hi: float, ds: float) -> tuple[float, float]:
    """Largest curvature on the window: grid maximum refined by a bounded scalar search."""
    k = shape.curvature
    i = int(np.argmax(k))
    if np.ptp(k) <= 1e-14 * max(k[i], 1.0):
        return float(k[i]), float(shape.s[i])
    a, b = max(lo, shape.s[i] - ds), min(hi, shape.s[i] + ds)
    r = minimize_scalar(lambda t: -float(orbit.curvature(t)), bounds=(a, b), method="bounded",
                        options={"xatol": 1e-12})
    if not r.success:
        raise ConvergenceError(f"the curvature maximum near s = {shape.s[i]:.12g} was not located: "
                               f"{r.message}; try a smaller ds")
    return max(float(-r.fun), float(k[i])), float(r.x) if -r.fun >= k[i] else float(shape.s[i])


def _turn_length(shape: Shape) -> float:
    orbit = shape.orbit
    if orbit is None:
        return float(shape.s[-1] - shape.s[0])
    return orbit.turn_length
