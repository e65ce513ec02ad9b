"""Topology of a clamped rod: handedness segments and perversions, turns, Fuller's writhe.

* Local handedness: the sign of the torsion of the centerline,
  tau_F = kappa3 + (kappa1 kappa2' - kappa2 kappa1') / (kappa1^2 + kappa2^2) (eq. (6) and the
  Frenet frame; tau_F = kappa3 on a helix), with kappa' from (29)-(31).  A perversion is a change of
  that sign that lasts: samples with |tau_F| below a tenth of its typical size (90th percentile)
  are undecided, and a run of the other sign counts only when it is at least a quarter of a natural
  turn long (hysteresis plus a minimum segment length: noise and the clamps' boundary layers do
  not count).
* Turns of a segment: the change of the azimuth of the tangent d3 about e3 over it, / 2 pi
  (one per coil of a helix along e3; positive for a right-handed coil), leaving out the samples
  where d3 is nearly along the axis (:func:`_azimuth_steps`).
* Writhe (Fuller 1978): Wr = (1/2 pi) int (e3 x t) . t' / (1 + e3 . t) ds, the writhe of the rod
  closed by half-lines along e3 at both ends (the ends of a clamped rod are along e3, with q = 1
  at s = 0), valid while t != -e3; with Tw = (1/2 pi) int kappa3 ds the link Lk = Tw + Wr equals the
  end rotation n of the clamp for states reached from the straight rod (Calugareanu-White-Fuller).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..model import clamped as cm
from ..model.rod import Rod

__all__ = ["Segment", "handedness_segments", "fuller_writhe", "frenet_torsion"]


@dataclass(frozen=True)
class Segment:
    """A helical segment [start, end] of one ``handedness`` (+1 right, -1 left) with ``turns``."""

    start: float
    end: float
    handedness: int
    turns: float


def frenet_torsion(X: NDArray, rod: Rod) -> NDArray:
    """tau_F along the rows of the 13-component states X."""
    k = X[:, 10:13]
    dk = cm.rhs(X, rod)[:, 10:13]
    c2 = k[:, 0] ** 2 + k[:, 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        t = k[:, 2] + (k[:, 0] * dk[:, 1] - k[:, 1] * dk[:, 0]) / c2
    return np.where(c2 > 0, t, k[:, 2])


def _azimuth_steps(X: NDArray) -> NDArray:
    """The change of the azimuth of d3 about e3 between consecutive samples, in (-pi, pi]; zero
    where d3 is within a twentieth of the median of |d3 x e3| from the axis (at the clamps, and at
    a perversion of a symmetric state, where the tangent passes through the axis and its azimuth
    jumps by pi: no turn of the coil)."""
    t = cm.rotation_matrix(X[:, 3:7])[:, :, 2]
    perp = np.hypot(t[:, 0], t[:, 1])
    phi = np.arctan2(t[:, 1], t[:, 0])
    d = np.angle(np.exp(1j * np.diff(phi)))
    small = perp < 0.05 * float(np.median(perp))
    d[small[:-1] | small[1:]] = 0.0
    return d


def handedness_segments(s: NDArray, X: NDArray, rod: Rod, turn_length: float) -> tuple[Segment, ...]:
    """The segments of one handedness along the samples (s, X) (module docstring)."""
    tau = frenet_torsion(X, rod)
    scale = float(np.percentile(np.abs(tau), 90))
    if not scale > 0:
        return (Segment(float(s[0]), float(s[-1]), 0, 0.0),)
    sign = np.where(np.abs(tau) > 0.1 * scale, np.sign(tau), 0.0).astype(int)
    min_len = 0.25 * turn_length
    # runs of a decided sign (undecided samples join the run before them)
    runs: list[list[float]] = []  # [start index, end index, sign]
    for i, sg in enumerate(sign):
        if sg == 0:
            continue
        if runs and runs[-1][2] == sg:
            runs[-1][1] = i
        else:
            runs.append([i, i, sg])
    if not runs:
        return (Segment(float(s[0]), float(s[-1]), 0, 0.0),)
    # drop runs shorter than min_len (merge them into their neighbours), repeatedly from the shortest
    while len(runs) > 1:
        lengths = [s[int(r[1])] - s[int(r[0])] for r in runs]
        j = int(np.argmin(lengths))
        if lengths[j] >= min_len:
            break
        del runs[j]
        merged: list[list[float]] = []
        for r in runs:
            if merged and merged[-1][2] == r[2]:
                merged[-1][1] = r[1]
            else:
                merged.append(r)
        runs = merged
    # boundaries: the zero of tau between consecutive runs, by linear interpolation next to the
    # sample of smallest |tau| between them (that sample itself where tau only grazes zero)
    cuts = [float(s[0])]
    for a, b in zip(runs[:-1], runs[1:], strict=True):
        lo, hi = int(a[1]), int(b[0])
        cuts.append(_zero_near(s, tau, lo + int(np.argmin(np.abs(tau[lo:hi + 1])))))
    cuts.append(float(s[-1]))
    # turns: the azimuth of d3 summed along the samples, interpolated linearly at the cuts
    phi = np.concatenate([[0.0], np.cumsum(_azimuth_steps(X))])
    return tuple(Segment(c0, c1, int(r[2]), float(np.interp(c1, s, phi) - np.interp(c0, s, phi)) / (2 * math.pi))
                 for (c0, c1), r in zip(zip(cuts[:-1], cuts[1:], strict=True), runs, strict=True))


def _zero_near(s: NDArray, tau: NDArray, j: int) -> float:
    """The zero of the linear interpolant of tau on the sample step next to sample j where tau
    changes sign (s[j] if neither neighbouring step has a sign change)."""
    for k in (j, j - 1):
        if 0 <= k < s.size - 1 and tau[k] * tau[k + 1] < 0.0:
            return float(s[k] + (s[k + 1] - s[k]) * tau[k] / (tau[k] - tau[k + 1]))
    return float(s[j])


def fuller_writhe(weights: NDArray, X: NDArray) -> float:
    """Fuller's writhe (module docstring) by the quadrature ``weights`` at the states X."""
    R = cm.rotation_matrix(X[:, 3:7])
    t = R[:, :, 2]
    kb = np.stack([X[:, 11], -X[:, 10], np.zeros(len(X))], axis=1)  # kappa x e3 in the body frame
    dt = np.einsum("nij,nj->ni", R, kb)
    e3 = np.array([0.0, 0.0, 1.0])
    num = np.sum(np.cross(e3, t) * dt, axis=1)
    return float(np.sum(weights * num / (1.0 + t[:, 2])) / (2 * math.pi))
