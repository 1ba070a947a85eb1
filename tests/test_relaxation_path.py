"""The compiled panel path (softbond.relaxation._path): one algorithm for the
closed-form law (compiled) and a custom law (the same source uncompiled), the
shared path of several stops, the Chebyshev basis, and the grid engine's
deprecation."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from numpy.polynomial import chebyshev as cheb
from scipy.integrate import quad

import softbond as sb
from softbond.relaxation import FrictionLaw, relaxation_stress, relaxation_stresses
from softbond.relaxation._chebyshev import cheb_basis
from softbond.steady import closed_form_stress

BASE = sb.preset("base")
FOLD = BASE.replace(u_s=0.3)  # one fold below V0 = 5
GEL = sb.preset("gelatin-5pct")


@pytest.mark.parametrize("n", [1, 2, 3, 16, 17, 33])
def test_cheb_basis_is_chebvander(n):
    out = np.empty(n)
    for x in (-1.0, -0.93, -0.2, 0.0, 0.41, 0.999, 1.0):
        cheb_basis(x, out)
        ref = cheb.chebvander(np.array([x]), n - 1)[0]
        np.testing.assert_allclose(out, ref, rtol=0, atol=2e-14)


def _python_law(p):
    """The same closed form as a custom law: relax runs the path uncompiled."""
    return FrictionLaw(closed_form_stress(p), name="closed form, as a callable")


@pytest.mark.parametrize("p", [BASE, FOLD], ids=["no fold", "one fold"])
def test_compiled_and_python_paths_agree(p):
    """Two evaluators of one algorithm: the compiled closed form and the law as a
    Python callable give the same curve, jumps and panels."""
    a = sb.relax(5.0, p, t_end=30.0, n=300)
    b = sb.relax(5.0, _python_law(p), t_end=30.0, n=300)
    assert a._path.hi.size == b._path.hi.size
    np.testing.assert_allclose(b.sigma_hat, a.sigma_hat, rtol=1e-13)
    assert len(a.jumps) == len(b.jumps) == (1 if p is FOLD else 0)
    for ja, jb in zip(a.jumps, b.jumps, strict=True):
        assert jb.V_after == pytest.approx(ja.V_after, rel=1e-13)
        assert jb.t_hat == pytest.approx(ja.t_hat, rel=1e-13)


def test_width_prediction_rejects_few_panels():
    """Each panel's width comes from the previous one's coefficient decay, so the
    friction law is sampled on few more panels than the path keeps."""
    f = closed_form_stress(BASE)
    calls = []

    def law(v):
        calls.append(v.size)
        return f(v)

    r = sb.relax(5.0, FrictionLaw(law), t_end=50.0, n=10)
    panels = r._path.hi.size
    assert len(calls) - 1 <= panels + 3  # the -1: sigma0 at V0
    assert sum(calls) <= 16 * 25


def _time_to(v, v0, p):
    """t̂ for the creep velocity to fall from v0 to v: ∫_v^{v0} F'(u)/u du (Eq 45),
    by adaptive quadrature of the analytic slope, in ln u."""
    val, _ = quad(lambda s: float(sb.steady_stress_slope(math.exp(s), p)), math.log(v),
                  math.log(v0), epsabs=1e-13, epsrel=1e-12, limit=200)
    return val


@pytest.mark.parametrize("v0s", [(1.52, 0.33), (0.33, 1.52, 0.9), (5.0, 0.01)])
def test_shared_path_solves_each_stop(v0s):
    """Stops sharing the highest one's path (shifted in time) relax as Eq 45 says:
    at each output time t̂, the creep velocity V̂ has t̂ = ∫_V̂^{V̂0} F'/v dv."""
    p = GEL
    ts = [np.concatenate([[0.0], np.geomspace(1e-3, 12.0, 40)]) for _ in v0s]
    ts[-1] = ts[-1] * 3.0  # a lower stop relaxing past the top one's path
    curves = relaxation_stresses(list(v0s), p, ts)
    for v0, t, s in zip(v0s, ts, curves, strict=True):
        alone = relaxation_stress(v0, p, t)
        np.testing.assert_allclose(s, alone, rtol=1e-12)
        for k in (5, 20, 40):
            v = float(sb.relax(v0, p, times=t).V_hat[k])
            assert _time_to(v, v0, p) == pytest.approx(t[k], rel=1e-9)


def test_shared_path_through_a_fold_relaxes_each_alone():
    t = np.linspace(0.0, 5.0, 30)
    a, b = relaxation_stresses([5.0, 3.0], FOLD, [t, t])
    np.testing.assert_allclose(a, sb.relax(5.0, FOLD, times=t).sigma_at(t), rtol=1e-13)
    np.testing.assert_allclose(b, sb.relax(3.0, FOLD, times=t).sigma_at(t), rtol=1e-13)


def test_the_grid_engine_is_deprecated():
    t = np.linspace(0.0, 5.0, 20)
    with pytest.warns(DeprecationWarning, match="grid engine"):
        g = relaxation_stress(5.0, BASE, t, engine="grid")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        e = relaxation_stress(5.0, BASE, t)
    np.testing.assert_array_equal(g, e)
    with pytest.warns(DeprecationWarning):
        v = sb.relaxation.velocity_grid(5.0)
    assert v.size == 768 and v[0] == pytest.approx(5.0) and v[-1] == pytest.approx(1e-9)
    with pytest.raises(sb.errors.ParameterError, match="engine"):
        relaxation_stress(5.0, BASE, t, engine="fast")
