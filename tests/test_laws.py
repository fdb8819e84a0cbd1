"""Radius laws checked against their geometric meaning on an explicitly built circle.

For each θ the cross section of the rolling ball is built from scratch: ball centre
S at the origin, radius r = law(θ), contact points M and N at angles ±θ/2, and O the
intersection of the tangent lines at M and N (solved as a 2×2 linear system).  The
quantity each law keeps constant is then *measured* on that figure — arc length by
summing a finely sampled polyline, areas by the shoelace formula on sampled polygons,
distances between the constructed points — and compared with the law's constant.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cq_vrfillet import VRFilletError, laws
from cq_vrfillet.errors import LawError
from cq_vrfillet.laws import RadiusLaw

THETAS = np.array([0.05, 0.3, 0.7, 1.0, math.pi / 2, 2.0, 2.6, 3.0])
N_ARC = 20001  # samples of the cross-section arc


# -- the cross section, built and measured independently of the law's formula -----
class CrossSection:
    """Ball of radius r centred at S = 0 touching two lines at M, N (angle MSN = θ)."""

    def __init__(self, r: float, theta: float) -> None:
        self.r = r
        self.theta = theta
        self.S = np.zeros(2)
        self.M = r * np.array([math.cos(theta / 2), math.sin(theta / 2)])
        self.N = r * np.array([math.cos(-theta / 2), math.sin(-theta / 2)])
        # Tangent line at X: (P - X) · X = 0.  Intersect the two.
        A = np.array([self.M, self.N])
        b = np.array([self.M @ self.M, self.N @ self.N])
        self.O = np.linalg.solve(A, b)
        phi = np.linspace(-theta / 2, theta / 2, N_ARC)
        self.arc = r * np.stack([np.cos(phi), np.sin(phi)], axis=1)  # from N to M

    def measured_theta(self) -> float:
        a, b = self.M - self.S, self.N - self.S
        return math.atan2(abs(a[0] * b[1] - a[1] * b[0]), float(a @ b))

    def arc_length(self) -> float:
        return float(np.sum(np.linalg.norm(np.diff(self.arc, axis=0), axis=1)))

    @staticmethod
    def _shoelace(poly: np.ndarray) -> float:
        x, y = poly[:, 0], poly[:, 1]
        return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))

    def sector_area(self) -> float:
        return self._shoelace(np.vstack([self.S, self.arc]))

    def area_between_tangents_and_arc(self) -> float:
        # M -> O -> N, then back along the arc from N to M.
        return self._shoelace(np.vstack([self.M, self.O, self.arc]))

    def range_distance(self) -> float:
        return float(np.linalg.norm(self.O - self.N))

    def range_distance_other(self) -> float:
        return float(np.linalg.norm(self.O - self.M))

    def circular_distance(self) -> float:
        return float(np.linalg.norm(self.O - self.S))

    def chord(self) -> float:
        return float(np.linalg.norm(self.M - self.N))

    def radius_measured(self) -> float:
        return float(np.linalg.norm(self.M - self.S))


def _sections(law: RadiusLaw, thetas=THETAS):
    for th in thetas:
        yield CrossSection(float(law(float(th))), float(th))


def test_cross_section_sanity():
    # The construction itself: O lies on the bisector, tangents touch the circle.
    cs = CrossSection(2.0, 1.2)
    assert cs.measured_theta() == pytest.approx(1.2, abs=1e-14)
    assert cs.O[1] == pytest.approx(0.0, abs=1e-14)
    assert (cs.O - cs.M) @ cs.M == pytest.approx(0.0, abs=1e-12)
    assert cs.arc_length() == pytest.approx(2.4, rel=1e-8)
    assert cs.sector_area() == pytest.approx(0.5 * 4 * 1.2, rel=1e-8)


def test_constant_radius_on_circle():
    law = laws.constant(2.5)
    for cs in _sections(law):
        assert cs.radius_measured() == pytest.approx(2.5, rel=1e-12)


@pytest.mark.parametrize("L", [0.4, 1.0, 7.0])
def test_arc_length_is_L(L):
    law = laws.arc_length(L)
    for cs in _sections(law):
        assert cs.arc_length() == pytest.approx(L, rel=1e-8)


@pytest.mark.parametrize("A", [0.3, 2.0])
def test_circular_area_is_sector_area(A):
    law = laws.circular_area(A)
    for cs in _sections(law):
        assert cs.sector_area() == pytest.approx(A, rel=1e-8)


@pytest.mark.parametrize("A", [0.3, 2.0])
def test_area_between_tangents_and_arc(A):
    law = laws.area(A)
    for cs in _sections(law):
        assert cs.area_between_tangents_and_arc() == pytest.approx(A, rel=1e-6)


@pytest.mark.parametrize("D", [0.5, 3.0])
def test_range_distance_is_OM_and_ON(D):
    law = laws.range_distance(D)
    for cs in _sections(law):
        assert cs.range_distance() == pytest.approx(D, rel=1e-10)
        assert cs.range_distance_other() == pytest.approx(D, rel=1e-10)


@pytest.mark.parametrize("Dc", [0.5, 3.0])
def test_circular_distance_is_OS(Dc):
    law = laws.circular_distance(Dc)
    for cs in _sections(law):
        assert cs.circular_distance() == pytest.approx(Dc, rel=1e-10)


@pytest.mark.parametrize("W", [0.5, 3.0])
def test_chord_is_MN(W):
    law = laws.chord(W)
    for cs in _sections(law):
        assert cs.chord() == pytest.approx(W, rel=1e-10)


@pytest.mark.parametrize("p", [-1.0, 0.0, 1.0, 1.4, 2.0])
def test_power_law_radius_times_theta_power(p):
    c = 1.3
    law = laws.power(c, p)
    for cs in _sections(law):
        th = cs.measured_theta()
        assert cs.radius_measured() * th ** p == pytest.approx(c, rel=1e-10)


def test_power_special_cases_match_geometry():
    # p = 1 keeps the arc length, p = 0 the radius, p = -1 gives r = c θ.
    for cs in _sections(laws.power(0.8, 1.0)):
        assert cs.arc_length() == pytest.approx(0.8, rel=1e-8)
    for cs in _sections(laws.power(0.8, 0.0)):
        assert cs.radius_measured() == pytest.approx(0.8, rel=1e-12)
    for cs in _sections(laws.power(0.8, -1.0)):
        assert cs.radius_measured() == pytest.approx(0.8 * cs.measured_theta(), rel=1e-12)


def test_power_1_4_differs_from_arc_length():
    # Guard against a constructor ignoring p.
    a = laws.power(1.0, 1.4)
    b = laws.arc_length(1.0)
    assert abs(a(0.5) - b(0.5)) > 0.1


# -- evaluation on floats and arrays -------------------------------------------------
ALL_LAWS = [
    laws.constant(2.0),
    laws.arc_length(1.0),
    laws.circular_area(1.5),
    laws.area(0.7),
    laws.range_distance(1.2),
    laws.circular_distance(1.1),
    laws.power(1.0, -1.0),
    laws.power(1.0, 1.4),
    laws.power(1.0, 2.0),
    laws.chord(0.9),
    laws.arc_length(1.0, r_max=6.0),
    laws.range_distance(1.0, eps=0.2),
]
LAW_IDS = [law.name + (f"-eps{law.eps:g}" if law.eps else "") for law in ALL_LAWS]


@pytest.mark.parametrize("law", ALL_LAWS, ids=LAW_IDS)
def test_float_and_array_evaluation(law):
    r = law(0.9)
    assert isinstance(r, float)
    assert isinstance(law.dr(0.9), float)
    grid = np.linspace(0.1, 3.0, 12).reshape(3, 4)
    values = law(grid)
    assert isinstance(values, np.ndarray) and values.shape == (3, 4)
    assert law.dr(grid).shape == (3, 4)
    for idx in np.ndindex(3, 4):
        assert values[idx] == pytest.approx(law(float(grid[idx])), rel=1e-15)
    # The definition r = c / (f + eps), on arrays as on floats.
    assert np.allclose(values, law.c / (law.f(grid) + law.eps), rtol=1e-14)
    assert np.all(values > 0)


@pytest.mark.parametrize("law", ALL_LAWS, ids=LAW_IDS)
def test_a_float_angle_takes_the_array_path_s_value_bit_for_bit(law):
    """A float θ skips the array machinery (the march asks one angle at a time): the
    same radius as a 0-d array gives, bit for bit, on (0, π), at its ends, past them
    and at NaN (inf wherever f + ε is not positive)."""
    thetas = np.r_[np.linspace(1e-9, math.pi - 1e-9, 97), 0.0, math.pi, -0.5, 4.0, np.nan]
    for theta in thetas:
        with np.errstate(all="ignore"):  # f itself, outside (0, π), on both paths
            fast, slow = law(float(theta)), law(np.asarray(theta))
        assert isinstance(fast, float)
        assert fast == slow or (math.isnan(fast) and math.isnan(slow)), (theta, fast, slow)


@pytest.mark.parametrize("law", ALL_LAWS, ids=LAW_IDS)
def test_dr_matches_finite_difference(law):
    th = np.linspace(0.15, 2.9, 25)
    h = 1e-5
    fd = (law(th + h) - law(th - h)) / (2 * h)
    scale = np.maximum(1.0, np.abs(fd))
    assert np.all(np.abs(law.dr(th) - fd) <= 1e-6 * scale)


def test_dr_sign_follows_geometry():
    # Flatter edges (smaller θ) need larger balls for constant arc length; r = cθ grows.
    assert laws.arc_length(1.0).dr(1.0) == pytest.approx(-1.0, rel=1e-12)
    assert laws.power(2.0, -1.0).dr(1.0) == pytest.approx(2.0, rel=1e-12)
    assert laws.constant(3.0).dr(1.0) == 0.0


@pytest.mark.parametrize(
    "f, df",
    [
        (lambda t: t ** 1.4, lambda t: 1.4 * t ** 0.4),
        (lambda t: np.tan(0.5 * t), lambda t: 0.5 / np.cos(0.5 * t) ** 2),
        (lambda t: 1.0 + np.sin(3 * t) ** 2, lambda t: 6 * np.sin(3 * t) * np.cos(3 * t)),
    ],
)
def test_numeric_df_matches_analytic(f, df):
    numeric = RadiusLaw(1.0, f)
    analytic = RadiusLaw(1.0, f, df)
    th = np.concatenate([np.linspace(0.01, 3.1, 60), [1e-3, math.pi - 1e-3]])
    assert np.allclose(numeric.df(th), analytic.df(th), rtol=1e-7, atol=1e-8)
    assert np.allclose(numeric.dr(th), analytic.dr(th), rtol=1e-7, atol=1e-8)
    assert isinstance(numeric.df(0.5), float)


# -- regularisation ---------------------------------------------------------------------
def test_r_max_sets_eps_and_bounds_radius():
    law = laws.arc_length(1.0, r_max=6.0)
    assert law.eps == pytest.approx(1.0 / 6.0, rel=1e-15)
    assert law.r_max == pytest.approx(6.0, rel=1e-15)
    th = np.geomspace(1e-12, math.pi - 1e-9, 2000)
    r = law(th)
    assert np.all(r <= 6.0 * (1 + 1e-15))
    assert r[0] == pytest.approx(6.0, rel=1e-10)  # θ → 0 approaches r_max
    assert law(1.0) == pytest.approx(1.0 / (1.0 + 1.0 / 6.0), rel=1e-15)
    # The unregularised law is unbounded there.
    assert laws.arc_length(1.0)(1e-12) > 1e11
    assert laws.arc_length(1.0).r_max == math.inf


@pytest.mark.parametrize("make", [laws.constant, laws.chord, laws.circular_area, laws.area])
def test_every_constructor_takes_eps_and_r_max(make):
    a = make(1.0, eps=0.25)
    assert a.eps == 0.25
    assert a(1.0) == pytest.approx(a.c / (a.f(1.0) + 0.25), rel=1e-14)
    b = make(1.0, r_max=4.0)
    assert b.eps == pytest.approx(b.c / 4.0)
    assert np.all(b(np.linspace(0.01, 3.1, 100)) <= 4.0 * (1 + 1e-15))


def test_eps_explicit():
    law = laws.range_distance(2.0, eps=0.5)
    th = np.linspace(0.1, 3.0, 11)
    assert np.allclose(law(th), 2.0 / (np.tan(th / 2) + 0.5), rtol=1e-14)
    assert law.r_max == pytest.approx(4.0)


# -- immutability -------------------------------------------------------------------------
@pytest.mark.parametrize("attr", ["c", "eps", "_c", "_eps", "_f", "r_max", "new_attribute"])
def test_law_is_immutable(attr):
    law = laws.arc_length(1.0)
    with pytest.raises(AttributeError):
        setattr(law, attr, 5.0)
    assert law.c == 1.0 and law.eps == 0.0
    assert law(0.5) == pytest.approx(2.0)


# -- invalid parameters --------------------------------------------------------------------
def _raises_naming(fn, *words):
    with pytest.raises(LawError) as info:
        fn()
    assert isinstance(info.value, VRFilletError)
    message = str(info.value)
    for word in words:
        assert word in message, message
    return message


@pytest.mark.parametrize("c", [0.0, -1.0, math.nan, math.inf])
def test_invalid_c(c):
    _raises_naming(lambda: RadiusLaw(c, lambda t: t), "c")


@pytest.mark.parametrize(
    "make, param",
    [
        (lambda: laws.constant(0.0), "R"),
        (lambda: laws.arc_length(-1.0), "L"),
        (lambda: laws.circular_area(0.0), "A"),
        (lambda: laws.area(-2.0), "A"),
        (lambda: laws.range_distance(0.0), "D"),
        (lambda: laws.circular_distance(-0.1), "Dc"),
        (lambda: laws.power(0.0, 1.0), "c"),
        (lambda: laws.power(1.0, math.nan), "p"),
        (lambda: laws.chord(0.0), "W"),
    ],
)
def test_invalid_constructor_constant(make, param):
    _raises_naming(make, param)


def test_f_negative_somewhere_on_open_interval():
    _raises_naming(lambda: RadiusLaw(1.0, lambda t: np.cos(t)), "f")  # negative past π/2
    _raises_naming(lambda: RadiusLaw(1.0, lambda t: t - 1.0), "f")  # negative near 0


def test_f_non_finite():
    _raises_naming(lambda: RadiusLaw(1.0, lambda t: 1.0 / (t - 1.0) ** 2 + np.where(t > 2, np.nan, 0.0)), "f")
    _raises_naming(lambda: RadiusLaw(1.0, lambda t: np.where(t > 1.0, np.inf, t)), "f")


def test_both_eps_and_r_max():
    msg = _raises_naming(lambda: laws.arc_length(1.0, eps=0.1, r_max=5.0), "eps", "r_max")
    assert "both" in msg
    _raises_naming(lambda: RadiusLaw(1.0, lambda t: t, eps=0.1, r_max=5.0), "eps", "r_max")


@pytest.mark.parametrize("eps", [-0.1, math.nan, -math.inf])
def test_negative_or_nan_eps(eps):
    _raises_naming(lambda: laws.arc_length(1.0, eps=eps), "eps")


@pytest.mark.parametrize("r_max", [0.0, -3.0, math.nan])
def test_invalid_r_max(r_max):
    _raises_naming(lambda: laws.arc_length(1.0, r_max=r_max), "r_max")


def test_f_not_callable():
    _raises_naming(lambda: RadiusLaw(1.0, 3.0), "f")
    _raises_naming(lambda: RadiusLaw(1.0, lambda t: t, df=2.0), "df")


def test_law_error_is_value_error_subclass():
    assert issubclass(LawError, VRFilletError)


def test_list_input_and_scalar_valued_f():
    law = laws.arc_length(2.0)
    assert np.allclose(law([0.5, 1.0, 2.0]), [4.0, 2.0, 1.0], rtol=1e-15)
    flat = RadiusLaw(3.0, lambda t: 2.0)  # f returns a plain scalar
    out = flat(np.full((2, 5), 0.7))
    assert out.shape == (2, 5) and np.allclose(out, 1.5)
    assert np.allclose(flat.dr(np.linspace(0.2, 3.0, 7)), 0.0, atol=1e-9)


def test_a_law_knows_whether_its_radius_is_constant():
    """``is_constant``: f takes one value on (0, π), as sampled (the march then steps
    along Sect. 5.1's n_P × n_Q): constant(R), with or without r_max, power(c, 0) and a
    custom constant f; not the θ laws nor a custom f whose given derivative is not 0."""
    assert laws.constant(2.0).is_constant and laws.constant(2.0, r_max=5.0).is_constant
    assert laws.power(1.0, 0.0).is_constant
    assert laws.RadiusLaw(1.5, lambda th: np.full_like(th, 2.0)).is_constant
    assert not laws.RadiusLaw(1.5, lambda th: np.full_like(th, 2.0), lambda th: np.ones_like(th)).is_constant
    for law in (laws.arc_length(1.0), laws.chord(1.0), laws.area(1.0), laws.circular_area(1.0),
                laws.range_distance(1.0), laws.circular_distance(1.0), laws.power(1.0, 1.4), laws.power(1.0, -1.0)):
        assert not law.is_constant, law.name
