"""Force-extension branches of the clamped rod (issue 9, item 3): :func:`force_extension`.

From the straight state (x = s e3 at z = L, an equilibrium for every tension, whose stability
under force control changes at each critical tension, :func:`~tendril.finite.critical_tensions`)
the branch that bifurcates at the j-th critical tension (largest first; the branch with j
perversions) is followed by pseudo-arclength continuation (:func:`tendril.continuation.palc`
through :func:`~tendril.finite.branch_from_straight`) in the end distance z, through folds, down to
``z_min`` L or to the first self-contact; or, under rotation control, in the end rotation n at a
fixed z (the Dilly experiment: the axial torque against n).  Every point carries its energy
(eq. (20)), perversion count, end torque and its stability index under displacement and under
force control (:mod:`tendril.finite.stability`).

The result is one :class:`~tendril.continuation.Branch` holding the pieces one after the other:
column "mode" is 0 for the straight state (a few tensions around the critical ones, at z = L) and j
for the branch from the j-th bifurcation; its special points are the bifurcations
("branch_point" at the first point of each piece, test_value the critical tension of the linear
problem), the folds and secondary branch points palc located on the way ("fold", "branch_point") and the end of each piece ("end": test_value 0 where it ended at the first self-contact,
with table["contact"] = 1 at that point; the tension bound ``tension_max`` where it ended at its
first point above it, a loop tightening in tension; NaN where it reached z_min or the rotation bound).  A point
where Newton's method failed keeps its Status and reason and NaN in the table; the piece ends there
and the next one starts.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._validate import ParameterError, Status, check_int, check_real
from .problem import ClampedRod

if TYPE_CHECKING:
    from ..continuation import Branch, PALCSettings, SpecialPoint
    from .solution import ClampedSolution

__all__ = ["force_extension", "branches_through", "BRANCH_COLUMNS", "point_quantities"]

#: the columns of the branch table besides the parameter and palc's own (ds, residual, iterations)
BRANCH_COLUMNS = ("z", "tension", "rotation", "torque", "energy", "perversions", "max_curvature",
                  "index_displacement", "index_force", "mode", "contact")


def point_quantities(sol: ClampedSolution, *, stability: bool = True, diameter: float | None = None
                     ) -> dict[str, float]:
    """The table entries of one equilibrium (``BRANCH_COLUMNS`` less "mode"): contact is 1.0 where
    the centerline passes through itself (``diameter`` None) or the largest admissible diameter is
    below ``diameter``."""
    from .stability import stability as index_of

    out = {"z": sol.z, "tension": sol.tension, "rotation": sol.rotation, "torque": sol.torque,
           "energy": sol.energy, "perversions": float(sol.perversions), "max_curvature": sol.max_curvature}
    if stability:
        st = index_of(sol)
        out["index_displacement"], out["index_force"] = float(st.index_displacement), float(st.index_force)
    else:
        out["index_displacement"] = out["index_force"] = math.nan
    step = 0.2 / sol.rod.K  # a fine enough sampling to find coils passing through each other
    if diameter is None:
        touch = not _apart(sol) and sol.self_intersection(ds=step) is not None
    else:
        touch = sol.max_diameter(ds=step).diameter < diameter
    out["contact"] = 1.0 if touch else 0.0
    return out


def _apart(sol: ClampedSolution) -> bool:
    """True when the centerline certainly does not pass through itself, from the mesh values alone.

    A crossing x(s1) = x(s2) closes a loop of length l = s2 - s1 with total curvature at least pi
    (Fenchel's theorem for the loop with one corner), so l >= pi / kappa_max; the mesh points
    nearest s1 and s2 (unit speed: within h/2 of them, h the largest mesh step) are then at most h
    apart and at least l - h apart in arclength.  No mesh pair that far apart in arclength closer
    than h (k-d tree) rules out every crossing; otherwise the full search decides.  kappa_max is
    taken 25 % above the sampled maximum curvature."""
    from scipy.spatial import cKDTree

    s, x = sol.s, np.asarray(sol.Y[:, 0:3])
    h = float(np.max(np.diff(s)))
    kappa = 1.25 * max(sol.max_curvature, 1e-300)
    sep = math.pi / kappa - h
    r = 1.01 * h + 1e-9
    pairs = cKDTree(x).query_pairs(r, output_type="ndarray")
    return not bool(np.any(np.abs(s[pairs[:, 1]] - s[pairs[:, 0]]) >= sep)) if pairs.size else True


#: the default tension bound of a piece in z, in units of K^2/Gamma (where the straight rod of
#: infinite length loses its stability, section 4): a branch above it is a loop tightening in tension
TIGHT_LOOP = 4.0

#: points per palc run along a piece in z: a piece is followed run after run, so that it ends at
#: its first contact without continuing past it
_CHUNK = 16


def _z_chunks(problem: ClampedRod, mode: int, st: PALCSettings) -> Iterator[tuple[Branch, Any, int]]:
    """The piece in z from the ``mode``-th bifurcation as palc runs of at most ``_CHUNK`` points,
    each from the last point of the one before with its tangent and the step palc would have taken
    next (the same points as one run of ``st.max_steps``): (branch, equations, skip), skip = 1 where
    the run's point 0 is the last point of the run before."""
    from dataclasses import replace

    from ..continuation import palc
    from ..continuation.palc import _FAST, _GROW
    from .solve import branch_from_straight

    limit = st.max_steps
    br, eq = branch_from_straight(problem, mode=mode, control="z", settings=replace(st, max_steps=min(_CHUNK, limit)),
                                  throw=False)
    yield br, eq, 0
    total = len(br)
    while br.stop is Status.MAX_STEPS and total < limit and br.states is not None:
        k = len(br) - 1
        end = [sp for sp in br.special_points if sp.kind == "end" and sp.index == k]
        if not end or end[0].tangent is None or not br.status[k].ok:
            return
        ds = float(br.table["ds"][k])
        if br.table["iterations"][k] <= _FAST:
            ds = min(_GROW * ds, st.ds_max)
        nxt = replace(st, ds=ds, max_steps=min(_CHUNK, limit - total) + 1)
        br = palc(eq.problem_for_continuation(), br.states[k], float(br.values[k]), settings=nxt,
                  tangent=end[0].tangent, throw=False)
        yield br, eq, 1
        total += len(br) - 1


def _straight_rows(problem: ClampedRod, modes: Sequence[int], points: int) -> tuple[list[dict[str, float]], NDArray]:
    """Rows of the straight state at z = L for tensions around the critical ones."""
    from .linear import critical_tensions
    from .stability import stability_of_frames

    cts = [c.tension for c in critical_tensions(problem, max(modes))]
    hi, lo = cts[0], cts[-1]
    pad = 0.25 * max(hi - lo, 0.05 * abs(hi) + 1e-3)
    Ts = np.unique(np.concatenate([np.linspace(lo - pad, hi + pad, points), cts]))[::-1]
    rod, L = problem.rod, problem.L
    frames = np.repeat(np.eye(3)[None], 65, axis=0)
    rows = []
    for T in Ts:
        st = stability_of_frames(frames, L, rod, tension=float(T))
        rows.append({"z": L, "tension": float(T), "rotation": 0.0, "torque": 0.0, "energy": 0.5 * rod.K**2 * L,
                     "perversions": 0.0, "max_curvature": 0.0, "index_displacement": 0.0,
                     "index_force": float(st.index_force), "mode": 0.0, "contact": 0.0})
    return rows, Ts


def _rotation_branch(problem: ClampedRod, mode: int, z: float, rotation_max: float,
                     settings: PALCSettings | None, max_points: int) -> tuple[Branch, Any]:
    from ..continuation import Branch, PALCSettings, palc
    from .equations import ClampedEquations
    from .solve import branch_from_straight

    bz, eqz = branch_from_straight(problem, mode=mode, control="z", target=z, throw=False)
    if not bz.status[-1].ok or not math.isclose(float(bz.table["z"][-1]), z, rel_tol=1e-9, abs_tol=1e-12):
        # the start of the rotation branch was not reached: one failed point, with the reason
        failed = bz.status[-1] if not bz.status[-1].ok else bz.stop if not bz.stop.ok else Status.NOT_COMPUTED
        why = (f"the branch in z from the straight rod stopped at z = {float(bz.table['z'][-1]):.10g} before the "
               f"fixed z = {z:.10g} ({bz.reasons[-1] or bz.stop.message})")
        return Branch("rotation", {"rotation": [math.nan], "ds": [0.0]}, [failed], [why]), eqz
    req = ClampedEquations(problem, "rotation", z=z, s=eqz.s, first=eqz.first)
    lo, hi = (-math.inf, rotation_max) if rotation_max > 0 else (rotation_max, math.inf)
    st = settings or PALCSettings(ds=0.02, ds_max=0.1, tol=1e-10, max_steps=max_points, p_min=lo, p_max=hi)
    br = palc(req.problem_for_continuation(), bz.states[-1], 0.0, settings=st,  # type: ignore[index]
              direction=1 if rotation_max > 0 else -1, throw=False)
    return br, req


def force_extension(problem: ClampedRod, *, perversions: int | Sequence[int] = (1, 2, 3), control: str = "z",
                    z_min: float = 0.2, z: float | None = None, rotation_max: float = 1.0,
                    diameter: float | None = None, stability: bool = True, straight_points: int = 9,
                    max_points: int = 400, settings: PALCSettings | None = None,
                    tension_max: float | None = None) -> Branch:
    """The force-extension diagram of the clamped rod ``problem`` as one
    :class:`~tendril.continuation.Branch` (module docstring).

    Main arguments: ``perversions`` (the branches: from the j-th bifurcation for each j given),
    ``control`` ("z": continuation in the end distance down to ``z_min`` L, a fraction in (0, 1);
    "rotation": in the end rotation n (turns) from 0 to ``rotation_max`` at end distance ``z``).
    Other arguments: ``diameter`` (stop at contact of a rod of this thickness instead of the first
    self-intersection of the centerline), ``stability`` (compute the indices), ``straight_points``
    (rows of the straight state; 0: none), ``max_points`` (per piece; palc's ``MAX_STEPS`` ends a
    piece that reaches it, recorded as the branch's stop), ``settings`` (palc's; default ds = 0.05,
    ds_max = max(0.5, L/50), tol = 1e-10), ``tension_max`` (a piece in z ends, regularly, at its
    first point above this tension; default ``TIGHT_LOOP`` K^2/Gamma: past a fold a branch can turn
    into a loop that tightens under a growing tension while z creeps towards a limit, without ever
    touching itself when ``diameter`` is None; e.g. the two-perversion piece of a 2-turn rod, which
    otherwise spends its 400 points between z/L = 0.880 and 0.901 as T grows from 7 to 10.5)."""
    from ..continuation import Branch, PALCSettings, SpecialPoint

    if not isinstance(problem, ClampedRod):
        raise ParameterError(f"problem = {problem!r} is not a ClampedRod")
    modes = (perversions,) if isinstance(perversions, int | np.integer) else tuple(perversions)
    if not modes:
        raise ParameterError("perversions = () is empty; give the perversion counts of the branches, e.g. (1, 2, 3)")
    modes = tuple(check_int("perversions", j, lo=1, hi=20) for j in modes)
    if control not in ("z", "rotation"):
        raise ParameterError(f"control = {control!r} is not a force-extension control; choose 'z' or 'rotation'")
    L = problem.L
    zmin = check_real("z_min", z_min, lo=0.0, hi=1.0, why=" (a fraction of L, 0 < z_min < 1)")
    if control == "rotation":
        if z is None:
            raise ParameterError("control = 'rotation' needs z, the fixed end distance (0 < z < L)")
        z = check_real("z", z, lo=0.0, hi=L, why=f" (0 < z < L = {L:.12g})")
        rotation_max = check_real("rotation_max", rotation_max, lo=-1e3, hi=1e3, why=" (turns, 0 < |n| <= 1000)")
        if rotation_max == 0.0:
            raise ParameterError("rotation_max = 0 is out of range; valid range: 0 < |rotation_max| <= 1000")
    elif z is not None:
        raise ParameterError(f"z = {z!r} and control = 'z' are inconsistent: z is the fixed end distance of "
                             "control = 'rotation'; use z_min for the end of a force-extension branch")
    straight_points = check_int("straight_points", straight_points, lo=0, hi=10_000)
    T_top = TIGHT_LOOP * problem.rod.K**2 / problem.rod.Gamma if tension_max is None else \
        check_real("tension_max", tension_max, lo=0.0, why=" (an axial force, > 0)")
    max_points = check_int("max_points", max_points, lo=2, hi=1_000_000)

    rows: list[dict[str, float]] = []
    status: list[Status] = []
    reasons: list[str] = []
    states: list[NDArray] = []
    members: list[Any] = []
    special: list[SpecialPoint] = []
    stops: list[Status] = []
    param = control
    size = None
    if control == "z" and straight_points:
        srows, Ts = _straight_rows(problem, modes, straight_points)
        from .equations import ClampedEquations

        eq0 = ClampedEquations(problem, "z")
        for r, T in zip(srows, Ts, strict=True):
            rows.append(r)
            status.append(Status.SUCCESS)
            reasons.append("")
            states.append(eq0.straight(float(T)))
            members.append((eq0, eq0.straight(float(T)), L))
        size = states[0].size

    for j in modes:
        if control == "z":
            st = settings or PALCSettings(ds=0.05, ds_max=max(0.5, 0.02 * L), tol=1e-10, max_steps=max_points,
                                          p_min=zmin * L)
            chunks: Iterator[tuple[Branch, Any, int]] = _z_chunks(problem, j, st)
        else:
            assert z is not None
            chunks = iter([(*_rotation_branch(problem, j, z, rotation_max, settings, max_points), 0)])
        start = len(rows)
        contact_at = None
        tight = False
        piece_stop = Status.SUCCESS
        for br, eq, skip in chunks:
            piece_stop = br.stop
            base = len(rows) - skip  # the row of the chunk's point 0
            for i in range(skip, len(br)):
                ok = br.status[i].ok
                u = np.asarray(br.states[i]) if br.states is not None else None
                if ok and u is not None:
                    p = float(br.values[i])
                    sol = eq.unpack(u, p)
                    q = point_quantities(sol, stability=stability, diameter=diameter)
                    q["mode"] = float(j)
                    members.append((eq, u, p))
                else:
                    q = {k: math.nan for k in BRANCH_COLUMNS}
                    q["mode"] = float(j)
                    members.append(None)
                rows.append(q)
                status.append(br.status[i])
                reasons.append(br.reasons[i])
                states.append(u if u is not None else np.full(size or 1, np.nan))
                size = size or (u.size if u is not None else None)
                if ok and (q["contact"] == 1.0 or (control == "z" and q["tension"] > T_top)):
                    contact_at = i
                    tight = q["contact"] != 1.0
                    break
            for sp in br.special_points:  # folds and secondary branch points palc located on the piece
                if sp.kind != "end" and sp.index + base <= len(rows) - 1:
                    special.append(SpecialPoint(sp.kind, sp.index + base, sp.parameter, sp.u, sp.test_value,
                                                sp.located))
            if contact_at is not None:  # the piece ends at its first contact or the tension bound: a regular end
                piece_stop = Status.SUCCESS if piece_stop is Status.MAX_STEPS else piece_stop
                break
        stops.append(piece_stop)
        end = len(rows) - 1
        if control == "z":
            from .linear import critical_tensions

            Tc = critical_tensions(problem, j)[j - 1].tension
            special.insert(next((k for k, sp in enumerate(special) if sp.index >= start), len(special)),
                           SpecialPoint("branch_point", start, L, states[start], Tc, True))
        last = rows[end][param]
        why = math.nan if contact_at is None else T_top if tight else 0.0
        special.append(SpecialPoint("end", end, last if math.isfinite(last) else math.nan, states[end], why, True))

    width = max(s.size for s in states)
    S = np.array([np.pad(s, (0, width - s.size), constant_values=np.nan) for s in states])
    table: dict[str, list[float]] = {k: [r[k] for r in rows] for k in BRANCH_COLUMNS}
    table["ds"] = [0.0] * len(rows)

    def member(k: int) -> ClampedSolution | None:
        m = members[k]
        if m is None:
            return None
        eqk, u, p = m
        return eqk.unpack(u, p)

    stop = next((s for s in status if not s.ok), Status.SUCCESS)
    for piece_stop in stops:
        if stop.ok and not piece_stop.ok:
            stop = piece_stop
    return Branch(param, table, status, reasons, special, member, stop=stop, states=S)


def branches_through(problem: ClampedRod, states: Sequence[ClampedSolution], *, z_min: float, z_max: float,
                     diameter: float | None = None, max_points: int = 200, ds_max: float = 0.15) -> Branch:
    """The branches under displacement control through each of the equilibria ``states`` (all with
    one end rotation n, held fixed; e.g. the start and the landing states of a
    :func:`~tendril.finite.quasistatic` loop at n != 0, whose branches do not come from the straight
    rod), followed by palc in z both ways from each state, through folds, to z_min L and z_max L
    (fractions, 0 < z_min < z_max <= 1), the first self-contact or ``max_points`` points a side, as
    one :class:`~tendril.continuation.Branch` with the columns of :func:`force_extension`.  A piece
    runs from its z_min end to its z_max end; its "mode" is the perversion count of the state it
    was started from; a state on a piece followed already starts none (a branch through two of the
    states is drawn once, the pieces of connected branches may overlap).  Special points: the folds and branch points palc located and an "end" at the last
    point of each piece (test_value 0 at a contact).  ``ds_max`` bounds palc's step (large
    steps can cross a sharp fold onto its other half)."""
    from ..continuation import Branch, PALCSettings, SpecialPoint, palc
    from .equations import ClampedEquations

    if not isinstance(problem, ClampedRod):
        raise ParameterError(f"problem = {problem!r} is not a ClampedRod")
    if not states:
        raise ParameterError("states is empty; give at least one ClampedSolution to follow")
    zlo = check_real("z_min", z_min, lo=0.0, hi=1.0, why=" (a fraction of L, 0 < z_min < z_max)")
    zhi = check_real("z_max", z_max, lo=zlo, hi=1.0, hi_closed=True, why=f" (a fraction of L, z_min = {zlo:g} < "
                     "z_max <= 1)")
    rot = float(states[0].rotation)
    if any(not math.isclose(s.rotation, rot, abs_tol=1e-12) or s.problem != problem for s in states):
        raise ParameterError("states must all be solutions of this problem with the same end rotation")
    max_points = check_int("max_points", max_points, lo=2, hi=1_000_000)
    eq = ClampedEquations(problem, "z", rotation=rot)
    L = problem.L
    rows: list[dict[str, float]] = []
    members: list[Any] = []
    status: list[Status] = []
    special: list[SpecialPoint] = []
    pieces: list[tuple[int, int]] = []  # (first row, last row + 1) of each piece
    for sol in states:
        if any(_on_rows(rows[a:b], sol) for a, b in pieces):
            continue  # on a piece followed already
        u0 = eq.pack(sol.state)
        piece: list[tuple[list[Any], Branch]] = []
        for sense in (-1, 1):
            st = PALCSettings(ds=0.05, ds_max=ds_max, tol=1e-10, max_steps=max_points, p_min=zlo * L, p_max=zhi * L)
            br = palc(eq.problem_for_continuation(), u0, float(sol.z), settings=st, direction=sense, throw=False)
            piece.append((_side_rows(eq, br, diameter), br))
        (down, bd), (up, bu) = piece
        order = [(r, bd, len(down) - 1 - k) for k, r in enumerate(reversed(down))] + \
            [(r, bu, k) for k, r in enumerate(up) if k > 0]
        for r, br, k in order:
            q, mem, stt = r
            q["mode"] = float(sol.perversions)
            rows.append(q)
            members.append(mem)
            status.append(stt)
            for sp in br.special_points:
                if sp.kind != "end" and sp.index == k and (br is bu or k > 0):
                    special.append(SpecialPoint(sp.kind, len(rows) - 1, sp.parameter, sp.u, sp.test_value,
                                                sp.located))
        end = len(rows) - 1
        pieces.append((end + 1 - len(order), end + 1))
        special.append(SpecialPoint("end", end, rows[end]["z"], np.asarray(members[end][1]) if members[end] else
                                    np.zeros(1), 0.0 if rows[end]["contact"] == 1.0 else math.nan, True))
    table: dict[str, list[float]] = {k: [r[k] for r in rows] for k in BRANCH_COLUMNS}
    table["ds"] = [0.0] * len(rows)

    def member(k: int) -> ClampedSolution | None:
        m = members[k]
        return None if m is None else m[0].unpack(m[1], m[2])

    stop = next((s for s in status if not s.ok), Status.SUCCESS)
    return Branch("z", table, status, [""] * len(rows), special, member, stop=stop)


def _on_rows(rows: list[dict[str, float]], sol: ClampedSolution) -> bool:
    """True where ``sol`` lies on the piece ``rows``: between two consecutive points that bracket
    its z, the tension and the energy interpolated linearly within 1e-3 (1 + |value|) of its own
    (two branches crossing in the (z, T) plane differ in energy there)."""
    for a, b in zip(rows[:-1], rows[1:], strict=True):
        if not min(a["z"], b["z"]) <= sol.z <= max(a["z"], b["z"]) or a["z"] == b["z"]:
            continue
        w = (sol.z - a["z"]) / (b["z"] - a["z"])
        if all(abs(a[k] + w * (b[k] - a[k]) - v) <= 1e-3 * (1.0 + abs(v))
               for k, v in (("tension", sol.tension), ("energy", sol.energy))):
            return True
    return False


def _side_rows(eq: Any, br: Branch, diameter: float | None) -> list[tuple[dict[str, float], Any, Status]]:
    """(row, member, status) of the points of one palc run, up to its first contact or failure."""
    out: list[tuple[dict[str, float], Any, Status]] = []
    for i in range(len(br)):
        if not br.status[i].ok or br.states is None:
            q = {k: math.nan for k in BRANCH_COLUMNS}
            out.append((q, None, br.status[i]))
            break
        u, p = np.asarray(br.states[i]), float(br.values[i])
        q = point_quantities(eq.unpack(u, p), diameter=diameter)
        out.append((q, (eq, u, p), Status.SUCCESS))
        if q["contact"] == 1.0:
            break
    return out
