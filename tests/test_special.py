"""E1, G1 and their scaled forms against mpmath at 30 digits."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

import softbond as sb
from softbond.special import G1_ZERO, scaled_log_form

from conftest import mp_g1

X = np.logspace(-10, 6, 2000)
TINY = 1e-300  # below this a double cannot hold a relative error


@pytest.fixture(scope="module")
def reference():
    mp.mp.dps = 30
    e = [mp.e1(mp.mpf(x)) for x in X]
    g = [mp_g1(x) for x in X]
    ex = [mp.exp(mp.mpf(x)) for x in X]
    return e, g, ex


def _rel(values, refs, mask=None):
    errs = []
    for i, (v, r) in enumerate(zip(values, refs, strict=True)):
        if mask is not None and not mask[i]:
            continue
        if abs(r) < TINY:  # reference underflows a double: value must too
            assert abs(v) < 1e-290
            continue
        errs.append(float(abs((mp.mpf(float(v)) - r) / r)))
    return max(errs)


@pytest.mark.slow
def test_e1_relative_error(reference):
    e, _, _ = reference
    assert _rel(sb.e1(X), e) <= 1e-14


def test_e1_scaled_relative_error(reference):
    e, _, ex = reference
    assert _rel(sb.e1_scaled(X), [a * b for a, b in zip(e, ex, strict=True)]) <= 1e-14


def test_g1_relative_error_away_from_zero(reference):
    _, g, _ = reference
    far = np.abs(X - 0.5396) > 0.05
    assert _rel(sb.g1(X), g, far) <= 1e-14


def test_g1_scaled_relative_error(reference):
    _, g, ex = reference
    far = np.abs(X - 0.5396) > 0.05
    assert _rel(sb.g1_scaled(X), [a * b for a, b in zip(g, ex, strict=True)], far) <= 1e-14


def test_g1_absolute_error_near_zero(reference):
    _, g, _ = reference
    near = np.abs(X - 0.5396) <= 0.05
    vals = sb.g1(X)
    err = max(float(abs(mp.mpf(float(v)) - r)) for v, r, m in zip(vals, g, near, strict=True) if m)
    assert err <= 1e-15


def test_g1_zero_constant():
    mp.mp.dps = 40
    root = mp.findroot(lambda x: mp_g1(x, 40), mp.mpf("0.5396"))
    assert abs(float(root) - G1_ZERO) < 2e-17
    assert abs(sb.g1(G1_ZERO)) < 1e-16


def test_k_scaled_against_defining_integral():
    # K(x) = ∫0^∞ e^{-s} ln(1 + s/x)/(x + s) ds, independent of G1's series
    mp.mp.dps = 30
    for x in [1e-9, 1e-3, 0.3, 0.54, 0.99, 1.0, 1.01, 3.0, 40.0, 1e3, 1e6]:
        X_ = mp.mpf(x)
        ref = mp.quad(lambda s, X_=X_: mp.exp(-s) * mp.log1p(s / X_) / (X_ + s),
                      [0, X_, 10 * X_, 1, mp.inf])
        assert abs(sb.k_scaled(x) / ref - 1) < 1e-14, x


def test_scaled_finite_to_1e300():
    x = np.logspace(0, 300, 301)
    for f in (sb.e1_scaled, sb.g1_scaled, sb.k_scaled):
        v = f(x)
        assert np.all(np.isfinite(v))
    # asymptotics e^x E1 ~ 1/x, e^x G1 ~ ln x / x
    assert sb.e1_scaled(1e300) * 1e300 == pytest.approx(1.0, rel=1e-15, abs=0)
    assert sb.g1_scaled(1e300) * 1e300 / np.log(1e300) == pytest.approx(1.0, rel=1e-15, abs=0)


def test_endpoints():
    assert sb.e1(0.0) == np.inf and sb.e1_scaled(0.0) == np.inf
    assert sb.g1(0.0) == -np.inf and sb.g1_scaled(0.0) == -np.inf
    assert sb.k_scaled(0.0) == np.inf
    for f in (sb.e1, sb.g1, sb.e1_scaled, sb.g1_scaled, sb.k_scaled):
        assert f(np.inf) == 0.0


@pytest.mark.parametrize("bad", [-1.0, -1e-300, np.nan, [1.0, -2.0], [np.nan]])
def test_bad_input_raises(bad):
    for f in (sb.e1, sb.g1, sb.e1_scaled, sb.g1_scaled, sb.k_scaled, sb.e1_g1):
        with pytest.raises(ValueError, match="x must be"):
            f(bad)


def test_shapes_and_scalars():
    assert isinstance(sb.e1(1.0), float)
    a = np.ones((3, 4))
    assert sb.g1(a).shape == (3, 4)
    e, g = sb.e1_g1([0.5, 2.0])
    assert np.allclose(e, sb.e1([0.5, 2.0]), rtol=0, atol=0)
    assert np.allclose(g, sb.g1([0.5, 2.0]), rtol=0, atol=0)


def test_derivatives_are_elementary():
    # E1' = -e^-x/x, G1' = -e^-x ln x / x (central differences, h = 1e-5 x)
    for x in [0.01, 0.3, 0.9, 1.0, 1.1, 5.0, 50.0]:
        h = 1e-5 * x
        de = (sb.e1(x + h) - sb.e1(x - h)) / (2 * h)
        dg = (sb.g1(x + h) - sb.g1(x - h)) / (2 * h)
        # central difference: truncation error (h x)^2 |E1'''|/6 ~ 4e-8 at x = 50
        assert de == pytest.approx(-np.exp(-x) / x, rel=1e-7, abs=0)
        if x != 1.0:
            assert dg == pytest.approx(-np.exp(-x) * np.log(x) / x, rel=1e-6, abs=0)


def test_scaled_log_form_matches_plain_forms():
    # exp(-ln x) carries the rounding of ln x: relative error |ln x|·eps
    x = np.array([1e-20, 0.2, 0.9, 1.0, 1.5, 30.0, 1e5, 1e100])
    m_e, s_e, m_k, s_k = scaled_log_form(x, np.log(x))
    tol = 2e-16 * (1 + 2 * np.abs(np.log(x)))
    assert np.all(np.abs(m_e * np.exp(s_e) / sb.e1_scaled(x) - 1) <= tol)
    assert np.all(np.abs(m_k * np.exp(s_k) / sb.k_scaled(x) - 1) <= tol)
    # an argument that underflowed to 0 is evaluated from its logarithm
    m_e, s_e, m_k, s_k = scaled_log_form(np.array([0.0]), np.array([-5000.0]))
    assert m_e[0] == pytest.approx(-np.euler_gamma + 5000.0, rel=1e-15, abs=0)


def test_taylor_band_within_two_ulp_of_mpmath():
    # 1 < x < 4: e^x E1 and K from the Taylor tables about the centres
    # 1.125 + 0.25 j; dense on the band, both edges of every sub-band included
    from softbond.special import _TAYLOR_BAND, _TAYLOR_STEP

    mp.mp.dps = 30
    lo, hi = _TAYLOR_BAND
    edges = np.arange(lo + _TAYLOR_STEP, hi, _TAYLOR_STEP)
    x = np.concatenate([np.linspace(lo, hi, 241)[1:-1], np.nextafter(edges, 0),
                        np.nextafter(edges, 10), [np.nextafter(lo, 2), np.nextafter(hi, 0)]])
    es, kk = sb.e1_scaled(x), sb.k_scaled(x)
    eps = np.finfo(float).eps
    for xi, e, k in zip(x, es, kk, strict=True):
        xm = mp.mpf(float(xi))
        e_ref = mp.exp(xm) * mp.e1(xm)
        k_ref = mp.exp(xm) * (mp_g1(float(xi)) - mp.log(xm) * mp.e1(xm))
        assert abs(mp.mpf(float(e)) / e_ref - 1) <= 2 * eps, xi
        assert abs(mp.mpf(float(k)) / k_ref - 1) <= 2 * eps, xi
