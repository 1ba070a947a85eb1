"""Fitting: a 5-parameter joint fit to 500 points.

Synthetic data (the paper's Fig 7 set for gelatin on glass, made with the
exact solver ``softbond.relax``, 1% noise): relaxation curves after stops from
0.37 and 0.08 mm/s (200 points each) and a steady friction curve (100 points).
Free: sigma_star, V_star, t_wsw, gamma_hat, tau_ws, started 30% away.
Every model evaluation relaxes with softbond.relax's engine through the front
(relaxation_stresses: both stops on one shared path); ``engine="exact"`` and
the default ``"fast"`` are the same engine since the grid engine went, so the
single-start pair is a consistency check (its ratio should be ~1).
"""

from __future__ import annotations

import numpy as np

import softbond as sb
from softbond.fitting import fit, model_stress
from softbond.inputs.data import RelaxationData, SteadyData

from run import Case

P = sb.preset("gelatin-5pct")
TRUTH = {**P.to_dict(), "sigma_star": 1770.0, "V_star": 2.43e-4, "K_b": 230e3}
FREE = ("sigma_star", "V_star", "t_wsw", "gamma_hat", "tau_ws")
INIT = {n: TRUTH[n] * (1.3 if i % 2 == 0 else 0.7) for i, n in enumerate(FREE)}


def _data():
    rng = np.random.default_rng(0)
    sets = []
    for v0 in (0.37e-3, 0.08e-3):
        t = np.concatenate([[0.0], np.geomspace(0.01, 300.0, 199)])
        c = model_stress("relaxation", t, TRUTH, v0, engine="exact")
        sets.append(RelaxationData(t, c * (1 + 0.01 * rng.standard_normal(t.size)), 0.01 * c,
                                   V0=v0))
    v = np.geomspace(1e-6, 3e-3, 100)
    c = model_stress("steady", v, TRUTH)
    sets.append(SteadyData(v, c * (1 + 0.01 * rng.standard_normal(v.size)), 0.01 * c))
    return sets


DATA = _data()
_last: dict[tuple[str, int], object] = {}


def _fit(engine: str = "fast", n_starts: int = 4):
    # profile=False: the same work as before profiles existed (they have their own case)
    r = fit(DATA, FREE, params=P, values={"K_b": 230e3, **INIT}, engine=engine,
            n_starts=n_starts, profile=False)
    _last[engine, n_starts] = r
    return r


def _info(n_starts: int):
    def info() -> str:
        r = _last["fast", n_starts]
        s = f"[{r.nfev} model evaluations, chi2/N = {r.chisqr / r.ndata:.3f}"
        ref = _last.get(("exact", n_starts))
        if ref is not None:
            s += f"; reference: {ref.nfev} evaluations, chi2/N = {ref.chisqr / ref.ndata:.3f}"
        return s + "]"
    return info


# profile intervals: 3 free parameters, one relaxation curve of 300 points with an
# absolute noise of 3 Pa (the gelatin set; benchmarks/validate_coverage.py)
_T300 = np.concatenate([[0.0], np.geomspace(0.01, 300.0, 299)])
_C300 = model_stress("relaxation", _T300, TRUTH, 0.37e-3, engine="exact")
DATA300 = RelaxationData(_T300, _C300 + 3.0 * np.random.default_rng(1).standard_normal(300),
                         np.full(300, 3.0), V0=0.37e-3)
FREE3 = ("sigma_star", "V_star", "t_wsw")


def _fit3(profile: bool):
    def run():
        r = fit(DATA300, FREE3, params=P, values={"K_b": 230e3, **{n: 1.2 * TRUTH[n]
                                                                   for n in FREE3}},
                profile=profile)
        _last["profile", profile] = r
        return r
    return run


def _lmfit_conf_interval():
    """The same intervals the lmfit way: Minimizer (leastsq) + conf_interval with a
    Δχ² probability (one degree of freedom), from the same initial values."""
    import lmfit
    from scipy.stats import chi2

    def resid(pars):
        v = {**TRUTH, **pars.valuesdict()}
        return (model_stress("relaxation", _T300, v, 0.37e-3) - DATA300.sigma) / 3.0

    pars = lmfit.Parameters()
    for n in FREE3:
        pars.add(n, value=1.2 * TRUTH[n], min=0)
    mini = lmfit.Minimizer(resid, pars)
    best = mini.minimize(method="leastsq")
    return lmfit.conf_interval(mini, best, sigmas=[1, 2],
                               prob_func=lambda b, new: chi2.cdf(new.chisqr - b.chisqr, 1))


def _info_profile() -> str:
    r = _last["profile", True]
    return (f"[{len(r.profiles)} profiles, {r.nfev} model evaluations in all; "
            f"{_last['profile', False].nfev} without]")


CASES = [
    Case("fit + profile intervals: 3 free, 300 points (<= 10 s)", _fit3(True),
         reference=_fit3(False), reference_name="the same fit without profiles", repeat=3,
         info=_info_profile),
    Case("fit + profile intervals, against lmfit", _fit3(True), reference=_lmfit_conf_interval,
         reference_name="lmfit leastsq + conf_interval", repeat=3),
    Case("fit: 5 free, 500 points, 4 starts (default)", _fit, repeat=3, info=_info(4)),
    Case("fit: 5 free, 500 points, 1 start", lambda: _fit("fast", 1),
         reference=lambda: _fit("exact", 1), reference_name="same fit, engine='exact'",
         repeat=1, info=_info(1)),
]
