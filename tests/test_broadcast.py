"""Arrays in: the closed-form helpers of section 3 and Rod.si broadcast like NumPy ufuncs, and the
vectorised call equals the loop of scalar calls (issue 12, item 2)."""

import dataclasses
import math

import numpy as np
import pytest

from tendril import CrossSection, ParameterError, Rod, asymptotic_helix
from tendril.helices import contact, springs
from tendril.helices.equilibria import helix_state, kappa_of_tension, tension_of_kappa

ROD = Rod()
HELICAL = Rod(tau0=0.6)


def _same(a, b):
    if isinstance(b, str):
        assert a == b
    else:
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def _check_dataclass(vec, loop, shape):
    for f in dataclasses.fields(loop[0]):
        arr = np.asarray(getattr(vec, f.name))
        assert arr.shape[: len(shape)] == shape, f.name
        for idx, r in zip(np.ndindex(shape), loop, strict=True):
            _same(arr[idx], getattr(r, f.name))


@pytest.mark.parametrize("key,values", [
    ("tension", np.array([[0.05, 0.5], [1.0, 1.3]])),
    ("kappa", np.linspace(0.05, 0.95, 4)),
    ("mu", [-1.0, -0.5, -0.1]),
])
def test_asymptotic_helix_vectorised_equals_the_loop(key, values):
    vec = asymptotic_helix(ROD, **{key: values})
    flat = np.asarray(values, dtype=float)
    loop = [asymptotic_helix(ROD, **{key: float(v)}) for v in flat.ravel()]
    _check_dataclass(vec, loop, flat.shape)
    assert vec.state.shape == flat.shape + (6,) and vec.rates.shape == flat.shape + (2,)
    # a closed form on the array: the helices lie on the ellipse (50), (kappa - K/2)^2 + Gamma tau^2 = K^2/4
    np.testing.assert_allclose((vec.curvature - 0.5) ** 2 + ROD.Gamma * vec.torsion**2, 0.25, rtol=1e-13)
    np.testing.assert_allclose(vec.wavenumber, np.hypot(vec.curvature, vec.torsion), rtol=0)


def test_scalars_stay_scalars():
    h = asymptotic_helix(ROD, 0.5)
    assert isinstance(h.curvature, float) and h.state.shape == (6,) and h.handedness == "right"
    assert isinstance(springs.perversion_spring_tension(ROD, 0.5), float)


def test_spring_laws_broadcast():
    d = np.linspace(0.0, 2 * math.pi, 7)
    T = springs.perversion_spring_tension(ROD, d)
    assert T.shape == (7,)
    np.testing.assert_array_equal(T, [springs.perversion_spring_tension(ROD, float(x)) for x in d])
    x = d / (2 * math.pi)  # the closed form (60) on the array
    np.testing.assert_allclose(T, ROD.Gamma * x / (1 - x * x * (1 - ROD.Gamma)) ** 2, rtol=1e-14)
    back = springs.perversion_spring_extension(ROD, T[1:-1])  # the inverse (59), through (52)
    np.testing.assert_allclose(back, d[1:-1], rtol=1e-12)
    delta, G = np.linspace(0, 1, 5)[:, None], np.array([0.5, 0.75, 1.0])  # (5, 1) x (3,) -> (5, 3)
    f = springs.perversion_spring_fraction(delta, G)
    assert f.shape == (5, 3)
    np.testing.assert_allclose(f, delta / (1 - delta**2 * (1 - G)) ** 2, rtol=1e-15)
    dl = np.linspace(springs.helical_rest_fraction(HELICAL) + 0.01, 0.9, 4)
    Th = springs.helical_spring_tension(HELICAL, dl)
    np.testing.assert_array_equal(Th, [springs.helical_spring_tension(HELICAL, float(v)) for v in dl])
    np.testing.assert_allclose(springs.helical_spring_extension(HELICAL, Th), dl, rtol=1e-10, atol=1e-15)


def test_contact_functions_broadcast():
    D = np.array([0.05, 0.5, 2.0, 5.0])
    lim = contact.self_contact_limit(ROD, D)
    _check_dataclass(lim, [contact.self_contact_limit(ROD, float(x)) for x in D], D.shape)
    assert list(lim.active) == ["turn contact", "turn contact", "turn contact", "kappa <= 2/D"]
    opt = contact.optimal_helix(D)
    np.testing.assert_allclose(opt.kappa * D, 2.0, rtol=1e-14)  # the corner lies on kappa = 2/D (72)
    np.testing.assert_allclose(opt.pitch_over_radius, 2.512047, rtol=1e-6)  # Maritan et al.
    k, t = np.meshgrid([0.2, 0.5], [0.1, 0.3, 0.6])
    dist = contact.turn_contact_distance(k, t)
    assert dist.shape == (3, 2)
    np.testing.assert_array_equal(dist.ravel(), [contact.turn_contact_distance(a, b) for a, b in zip(k.ravel(), t.ravel(), strict=True)])


def test_round_trips_and_states():
    T = np.linspace(0.01, 1.32, 9)
    np.testing.assert_allclose(tension_of_kappa(ROD, kappa_of_tension(ROD, T)), T, rtol=1e-12)
    X = helix_state(ROD, np.array([0.3, 0.6]), np.array([0.4, -0.2]))
    assert X.shape == (2, 6)
    np.testing.assert_array_equal(X[1], helix_state(ROD, 0.6, -0.2))


def test_rod_si_broadcasts():
    rod = Rod.from_material(E=2e11, poisson=0.3, section=CrossSection.circle(1e-3), curvature=10.0)
    x = np.array([[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_allclose(rod.si(x, "length"), 0.1 * x, rtol=1e-15)  # L = 1/curvature = 0.1 m
    EI1 = 2e11 * math.pi * 1e-12 / 64
    np.testing.assert_allclose(rod.si(x, "force"), EI1 / 0.01 * x, rtol=1e-14)
    np.testing.assert_allclose(rod.si(x, "stiffness"), EI1 / 0.001 * x, rtol=1e-14)
    np.testing.assert_allclose(rod.scales.from_si(rod.si(x, "moment"), "moment"), x, rtol=1e-15)


def test_bad_array_input_names_the_parameter_and_the_index():
    with pytest.raises(ParameterError, match=r"tension = 2.*index \(1,\)"):
        asymptotic_helix(ROD, [0.5, 2.0])
    with pytest.raises(ParameterError, match="broadcast"):
        springs.perversion_spring_fraction(np.zeros(3), np.array([0.5, 0.7]))
    with pytest.raises(ParameterError, match="empty"):
        contact.self_contact_limit(ROD, [])
    with pytest.raises(ParameterError, match="value"):
        Rod.from_material(E=2e11, poisson=0.3, section=CrossSection.circle(1e-3), curvature=10.0).si([1, np.nan],
                                                                                                      "length")
