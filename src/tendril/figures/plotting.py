"""Plot functions for tendril results, and the 3-D tube renderer: drawing only.

Every ``plot_*`` function draws on the Axes it is given (a new one when ``ax`` is None) and
returns it; none calls ``plt.show()``.  matplotlib is imported inside the functions only, never by
``import tendril``.  The model quantities drawn come from the model side: the ellipse (50) from
:func:`tendril.helices.equilibria.ellipse_points`, the contact curve (82)-(83) and the allowed
region from :func:`tendril.helices.contact.contact_branches` and
:func:`~tendril.helices.contact.allowed_region_polygon` (all three are importable from here too).

Conventions: scaled units of section 2.3 (lengths in L, curvature in 1/L, forces in EI1/L^2);
for the paper's rods K = 1, so L = 1/K.  In 3-D drawings right-handed parts of a rod (Frenet
torsion > 0, the X+ side) are drawn in :data:`RIGHT_COLOR`, left-handed parts in
:data:`LEFT_COLOR`.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import ParameterError, check_real
from ..helices.contact import XI_C, allowed_region_polygon, contact_branches, contact_curve, optimal_helix
from ..helices.equilibria import ellipse_points

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.typing import RcKeyType
    from mpl_toolkits.mplot3d.axes3d import Axes3D

    from ..geometry.frame import Shape
    from ..geometry.mesh import TubeMesh
    from ..helices.contact import ContactLimit
    from ..helices.equilibria import Helix
    from ..model.rod import Rod
    from ..model.solution import RodSolution

__all__ = [
    "RIGHT_COLOR", "LEFT_COLOR", "NEUTRAL_COLOR", "PAPER_RC", "paper_style", "ellipse_points", "plot_ellipse",
    "plot_helices_vs_tension", "contact_branches", "plot_contact_curve", "allowed_region_polygon",
    "plot_allowed_region", "plot_contact_limits", "orbit_projection", "plot_orbit_projection",
    "mesh_polygons", "plot_rods", "finish_rod_axes", "label_3d",
]

RIGHT_COLOR = "#c0392b"  # right-handed (torsion > 0)
LEFT_COLOR = "#2166ac"  # left-handed (torsion < 0)
NEUTRAL_COLOR = "#8c8c8c"  # no handedness (zero torsion: a straight rod)

#: matplotlib settings of the paper figures (used by :func:`paper_style`).
PAPER_RC: dict[RcKeyType, Any] = {
    "font.size": 9, "axes.labelsize": 9, "axes.titlesize": 9, "legend.fontsize": 7.5,
    "xtick.labelsize": 8, "ytick.labelsize": 8, "lines.linewidth": 1.3, "axes.linewidth": 0.8,
    "legend.frameon": True, "legend.edgecolor": "none", "legend.framealpha": 0.85, "legend.fancybox": False,
    "figure.dpi": 100, "savefig.dpi": 200, "pdf.fonttype": 42,
    "mathtext.fontset": "dejavuserif", "font.family": "DejaVu Serif", "axes.grid": False,
    "xtick.direction": "in", "ytick.direction": "in", "xtick.top": True, "ytick.right": True,
}


@contextlib.contextmanager
def paper_style() -> Iterator[None]:
    """Context in which new figures use :data:`PAPER_RC`."""
    import matplotlib

    with matplotlib.rc_context(PAPER_RC):
        yield


def _axes(ax: Axes | None, projection: str | None = None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    return plt.figure().add_subplot(projection=projection)


def _axes3d(ax: Axes3D | None) -> Axes3D:
    """``ax``, or a new 3-D axes (matplotlib's stubs type ``add_subplot`` as returning a plain Axes)."""
    if ax is not None:
        return ax
    return _axes(None, "3d")


def _root_figure(ax: Axes3D) -> Figure:
    """The Figure holding ``ax``; the 3-D helpers draw, resize and place text on it."""
    from matplotlib.figure import Figure

    fig = ax.figure
    if not isinstance(fig, Figure):
        raise ParameterError("the 3-D axes must be on a top-level Figure, not on a SubFigure")
    return fig


# --- helices and the ellipse (50) ---------------------------------------------------------------

def plot_ellipse(rod: Rod, ax: Axes | None = None, *, upper_only: bool = False, **kw: Any) -> Axes:
    """The ellipse (50) of asymptotic helices in the kappa-tau plane (Fig. 8)."""
    ax = _axes(ax)
    k, t = ellipse_points(rod, upper_only=upper_only)
    style: dict[str, Any] = {"color": "0.35", "lw": 1.0, "ls": "--", "label": "ellipse (50)"}
    ax.plot(k, t, **(style | kw))
    return ax


def plot_helices_vs_tension(helices: Sequence[Helix], quantity: str, ax: Axes | None = None,
                            **kw: Any) -> Axes:
    """Curvature or torsion of asymptotic helices against their tension (Fig. 9)."""
    if quantity not in ("curvature", "torsion"):
        raise ParameterError(f"quantity = {quantity!r} is not a known option; "
                             "choose 'curvature' or 'torsion'")
    ax = _axes(ax)
    ax.plot([h.tension for h in helices], [getattr(h, quantity) for h in helices], **({"color": "k"} | kw))
    return ax


# --- self-contact (section 3.4, docs/errata.md item 16) ------------------------------------------------------

def plot_contact_curve(D: float, ax: Axes | None = None, *, n: int = 400, tau_max: float | None = None,
                       label: str | None = None, **kw: Any) -> Axes:
    """Fig. 12a: the contact curve (82)-(83), its valid branch xi' in (xi'_c, 2 pi) solid and the
    branch of distance maxima dotted, the cusp at xi'_c, the bound kappa = 2/D (72) and the optimal
    helix (the corner of the two constraints)."""
    ax = _axes(ax)
    br = contact_branches(D, n)
    color = kw.pop("color", "k")
    _, kv, tv = br["valid"]
    _, km, tm = br["maxima"]
    ax.plot(kv, tv, color=color, label=label or r"(82)-(83), $\xi'\in(\xi'_c,2\pi)$: turns touch", **kw)
    ax.plot(km, tm, color="0.55", ls=":", lw=1.1, label=r"(82)-(83), $\xi'\in(\pi,\xi'_c)$: distance maxima")
    kc, tc = contact_curve(D, XI_C)
    ax.plot([kc], [tc], "x", color="0.4", ms=5, label=r"cusp $\xi'=\xi'_c$")
    top = tau_max if tau_max is not None else 1.15 * float(tv.max())
    ax.plot([2.0 / D, 2.0 / D], [0.0, top], color=color, ls="--", lw=1.0, label=r"$\kappa = 2/D$ (72)")
    opt = optimal_helix(D)
    ax.plot([opt.kappa], [opt.tau], "o", color=color, ms=4.5, label="optimal helix")
    return ax


def plot_allowed_region(D: float, ax: Axes | None = None, *, tau_max: float, **kw: Any) -> Axes:
    """Fig. 12b: the allowed helices of a rod of diameter D shaded in the kappa-tau plane."""
    ax = _axes(ax)
    k, t = allowed_region_polygon(D, tau_max)
    style: dict[str, Any] = {"facecolor": "#d9e6f2", "edgecolor": "k", "lw": 1.0, "label": "allowed helices"}
    ax.fill(k, t, **(style | kw))
    return ax


def plot_contact_limits(limits: Sequence[ContactLimit], quantity: str, ax: Axes | None = None,
                        **kw: Any) -> Axes:
    """Fig. 14: kappa_max ('kappa') or the minimal tension ('tension') against D."""
    if quantity not in ("kappa", "tension"):
        raise ParameterError(f"quantity = {quantity!r} is not a known option; choose 'kappa' or 'tension'")
    ax = _axes(ax)
    y = [lim.kappa_max if quantity == "kappa" else lim.tension_min for lim in limits]
    ax.plot([lim.D for lim in limits], y, **({"color": "k"} | kw))
    return ax


# --- orbits in the curvature-twist plane ----------------------------------------------------------

def orbit_projection(orbit: RodSolution, s: ArrayLike) -> tuple[NDArray, NDArray]:
    """(curvature sqrt(kappa1^2 + kappa2^2), twist density kappa3) of ``orbit`` at ``s`` (eq. (6))."""
    s = np.asarray(s, dtype=float)
    return np.asarray(orbit.curvature(s)), np.asarray(orbit.twist_density(s))


def plot_orbit_projection(orbit: RodSolution, s: ArrayLike, ax: Axes | None = None, **kw: Any) -> Axes:
    """An orbit projected on the curvature-twist plane (Figs. 15, 17, 20, 21); x: curvature."""
    ax = _axes(ax)
    k, t = orbit_projection(orbit, s)
    ax.plot(k, t, **({"color": "k"} | kw))
    return ax


# --- the 3-D tube renderer ------------------------------------------------------------------------

# the drawn points of plot_rods, kept on the axes for finish_rod_axes (an attribute tendril adds to
# matplotlib's Axes, hence getattr/setattr)
_POINTS_ATTR = "_tendril_points"


def _view_vectors(elev: float, azim: float) -> tuple[NDArray, NDArray, NDArray]:
    """Unit vectors towards the viewer, screen-right and screen-up of mplot3d's camera."""
    e, a = math.radians(elev), math.radians(azim)
    view = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.array([-math.sin(a), math.cos(a), 0.0])
    return view, right, np.cross(view, right)


def mesh_polygons(mesh: TubeMesh) -> tuple[NDArray, NDArray, NDArray]:
    """A :class:`tendril.mesh.TubeMesh` as polygons for drawing: the quadrilaterals between
    consecutive rings and the cap triangles (as quadrilaterals with a repeated vertex), shape
    (m, 4, 3); their outward unit normals (m, 3); and the handedness sign of each (m,)."""
    n, k = mesh.rings, mesh.sides
    V = mesh.vertices[: n * k].reshape(n, k, 3)
    N = mesh.normals[: n * k].reshape(n, k, 3)
    tors = mesh.point_data["torsion"][: n * k].reshape(n, k)[:, 0]
    nxt = np.roll(np.arange(k), -1)
    quads = np.stack([V[:-1], V[:-1, nxt], V[1:, nxt], V[1:]], axis=2).reshape(-1, 4, 3)
    normal = (N[:-1] + N[:-1, nxt] + N[1:, nxt] + N[1:]).reshape(-1, 3)
    hands = np.repeat(np.sign(tors[:-1] + tors[1:]), k)  # a segment takes the sign of its mean torsion
    if mesh.caps:
        tri = mesh.faces[2 * (n - 1) * k:]
        quads = np.concatenate([quads, mesh.vertices[tri[:, [0, 1, 2, 2]]]])
        normal = np.concatenate([normal, mesh.normals[tri[:, 0]]])
        hands = np.concatenate([hands, np.sign(mesh.point_data["torsion"][tri[:, 0]])])
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    return quads, normal, hands


def _shade(base: NDArray, normal: NDArray, view: NDArray, light: NDArray) -> NDArray:
    """Blinn-Phong shading: ambient + Lambert diffuse + a soft white highlight."""
    half = (light + view) / np.linalg.norm(light + view)
    diff = np.clip(normal @ light, 0.0, None)[:, None]
    spec = np.clip(normal @ half, 0.0, None)[:, None] ** 24
    rgb = base * (0.30 + 0.72 * diff) + 0.28 * spec
    return np.clip(rgb, 0.0, 1.0)


def plot_rods(rods: Sequence[Shape], diameter: float, ax: Axes3D | None = None, *,
              offsets: Sequence[ArrayLike] | None = None, horizontal: bool = True, sides: int = 14,
              colors: tuple[str, str] = (RIGHT_COLOR, LEFT_COLOR), elev: float = 0.0,
              azim: float = -38.0) -> Axes3D:
    """Draw rods (:class:`tendril.frame.Shape`, e.g. ``rod_shape(perversion, s)``) as shaded tubes
    of the given diameter, one ring per arclength point of the shape.

    The tube is :func:`tendril.mesh.tube_mesh` (capped), coloured by the local handedness (sign of
    the Frenet torsion; ``colors`` = (right, left)), lit by a light above-left of the camera
    (Blinn-Phong) and culled of faces turned away from the viewer; all faces go into one
    Poly3DCollection so that they are depth-sorted together.  With ``horizontal`` the helix axis e3
    is drawn along the screen's horizontal (drawn coordinates (z, x, y)); the default camera looks
    obliquely along the axis, 38 degrees from it (zero elevation, so that the axis stays horizontal):
    each turn shows as an open loop (the circles as ellipses of axis ratio cos 38 = 0.79 against the
    axis foreshortened to sin 38 = 0.62), so that a helix looks like a helix also where its pitch is
    several radii, not the flat wave of a side view; ``offsets`` shift each rod in drawn coordinates.  Call :func:`finish_rod_axes`
    afterwards (equal aspect, orthographic camera, scale bar, zoom to fill).
    """
    from matplotlib.colors import to_rgb
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from ..geometry.mesh import tube_mesh

    check_real("diameter", diameter, lo=0.0)
    ax = _axes3d(ax)
    ax.view_init(elev=elev, azim=azim)
    view, right, up = _view_vectors(elev, azim)
    light = 0.75 * view + 0.45 * up - 0.35 * right
    light /= np.linalg.norm(light)
    rgb = np.array([to_rgb(NEUTRAL_COLOR), to_rgb(colors[0]), to_rgb(colors[1])])  # sign 0, +1, -1
    offsets = [np.zeros(3)] * len(rods) if offsets is None else [np.asarray(o, float) for o in offsets]
    if len(offsets) != len(rods):
        raise ParameterError(f"offsets has {len(offsets)} entries for {len(rods)} rods")
    perm = [2, 0, 1] if horizontal else [0, 1, 2]
    verts: list[NDArray] = []
    cols: list[NDArray] = []
    pts: list[NDArray] = []
    for shape, off in zip(rods, offsets, strict=True):
        quads, normal, hand = mesh_polygons(tube_mesh(shape, diameter, sides=sides, caps=True))
        quads, normal = quads[..., perm] + off, normal[:, perm]
        front = (normal @ view) > -0.05
        base = rgb[hand[front].astype(int)]
        verts.append(quads[front])
        cols.append(_shade(base, normal[front], view, light))
        pts.append(quads[:, 0])
    coll = Poly3DCollection(np.concatenate(verts), facecolors=np.concatenate(cols), edgecolors="none",
                            linewidths=0.0, antialiased=False)
    ax.add_collection3d(coll)
    drawn = np.concatenate(pts)
    old = getattr(ax, _POINTS_ATTR, None)
    setattr(ax, _POINTS_ATTR, drawn if old is None else np.concatenate([old, drawn]))
    return ax


def finish_rod_axes(ax: Axes3D, *, rect: Sequence[float] | None = None, scale_bar: float | None = None,
                    scale_label: str | None = None, pad: float = 6.0, figure_height: bool = False) -> Axes3D:
    """Make a 3-D axes of :func:`plot_rods` fit for print: equal aspect (box aspect = data
    extents), an orthographic camera, no panes or ticks, transparent background, an optional scale
    bar of length ``scale_bar`` (drawn units) under the rods, and the drawing zoomed to fill
    ``rect`` (figure fraction, default the axes' position) up to a margin of ``pad`` points.

    mplot3d keeps its axes square; the axes are therefore made a square centred on ``rect`` (it may
    extend beyond it, its background is transparent) and zoomed until the drawing fills ``rect``.
    With ``figure_height`` the figure height is set to the drawing's aspect ratio first (for
    figures that are one rod drawing; ``rect`` is then the whole figure).
    """
    from mpl_toolkits.mplot3d import proj3d

    pts = getattr(ax, _POINTS_ATTR)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = hi - lo
    if scale_bar:
        bar_y = lo[2] - 0.1 * max(span[1], span[2]) - 0.02 * span.max()
        x0 = lo[0]
        ax.plot([x0, x0 + scale_bar], [lo[1], lo[1]], [bar_y, bar_y], color="k", lw=1.2,
                solid_capstyle="butt")
        bar = np.array([[x0, lo[1], bar_y], [x0 + scale_bar, lo[1], bar_y]])
        pts = np.concatenate([pts, bar])
        lo[2] = bar_y
    span = hi - lo
    c = 0.5 * (lo + hi)
    half = 0.5 * span * (1 + 1e-3)
    ax.set_xlim(c[0] - half[0], c[0] + half[0])
    ax.set_ylim(c[1] - half[1], c[1] + half[1])
    ax.set_zlim(c[2] - half[2], c[2] + half[2])
    ax.set_proj_type("ortho")
    ax.set_axis_off()
    ax.set_facecolor("none")
    fig = _root_figure(ax)
    rect = list(ax.get_position(original=True).bounds) if rect is None else list(rect)
    text_h = 0.0
    if scale_bar:
        label = ax.text2D(0.0, 0.0, scale_label or f"{scale_bar:g}", transform=ax.transAxes,
                          ha="center", va="top", fontsize=7.5)

    def extent() -> tuple[float, float, float, float]:
        fig.draw_without_rendering()
        xs, ys, _ = proj3d.proj_transform(pts[:, 0], pts[:, 1], pts[:, 2], ax.get_proj())
        d = ax.transData.transform(np.column_stack([xs, ys]))
        return float(d[:, 0].min()), float(d[:, 1].min() - text_h), float(d[:, 0].max()), float(d[:, 1].max())

    def place(zoom: float) -> None:
        W, H = fig.get_size_inches()
        side = max(rect[2] * W, rect[3] * H)
        cx, cy = rect[0] + 0.5 * rect[2], rect[1] + 0.5 * rect[3]
        ax.set_position((cx - 0.5 * side / W, cy - 0.5 * side / H, side / W, side / H))
        ax.set_box_aspect(tuple(span), zoom=zoom)

    zoom = 1.0
    place(zoom)
    if scale_bar:
        text_h = 1.4 * label.get_fontsize() / 72.0 * fig.dpi
    pad_in = pad / 72.0
    if figure_height:
        x0, y0, x1, y1 = extent()
        W, _ = fig.get_size_inches()
        fig.set_size_inches(W, ((W * rect[2] - 2 * pad_in) * (y1 - y0) / (x1 - x0) + 2 * pad_in) / rect[3])
        place(zoom)
    for _ in range(3):
        x0, y0, x1, y1 = extent()
        W, H = fig.get_size_inches()
        rx0, ry0 = rect[0] * W * fig.dpi, rect[1] * H * fig.dpi
        rw, rh = rect[2] * W * fig.dpi, rect[3] * H * fig.dpi
        cx, cy = rx0 + 0.5 * rw, ry0 + 0.5 * rh
        hw = max(cx - x0, x1 - cx)
        hh = max(cy - y0, y1 - cy)
        margin = pad_in * fig.dpi
        zoom *= min((0.5 * rw - margin) / hw, (0.5 * rh - margin) / hh)
        place(zoom)
    if scale_bar:
        fig.draw_without_rendering()
        xs, ys, _ = proj3d.proj_transform(bar[:, 0], bar[:, 1], bar[:, 2], ax.get_proj())
        mid = ax.transData.transform([[xs.mean(), ys.mean()]])[0] - [0.0, 0.25 * text_h]
        label.set_position(ax.transAxes.inverted().transform(mid))
    return ax


def label_3d(ax: Axes3D, points: ArrayLike, texts: Sequence[str], *, dx: float = 0.0, dy: float = 0.0,
             **kw: Any) -> list[Any]:
    """Put 2-D text at the screen positions of the drawn 3-D ``points`` (k, 3), shifted by
    (``dx``, ``dy``) points; call after :func:`finish_rod_axes` (the zoom must be final)."""
    from mpl_toolkits.mplot3d import proj3d

    p = np.atleast_2d(np.asarray(points, dtype=float))
    fig = _root_figure(ax)
    fig.draw_without_rendering()
    xs, ys, _ = proj3d.proj_transform(p[:, 0], p[:, 1], p[:, 2], ax.get_proj())
    disp = ax.transData.transform(np.column_stack([xs, ys])) + np.array([dx, dy]) * fig.dpi / 72.0
    pos = fig.transFigure.inverted().transform(disp)
    return [fig.text(x, y, t, **({"fontsize": 7.5} | kw)) for (x, y), t in zip(pos, texts, strict=True)]
