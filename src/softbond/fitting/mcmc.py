"""Posterior sampling with emcee, run until its own autocorrelation check passes.

Flat priors in the fit's coordinates (log-uniform for positive parameters)
within the bounds; a Gaussian likelihood with the data uncertainties (or
the noise level fixed at the best fit's √(reduced χ²)). By default the
chain grows in blocks until it is at least 50 integrated autocorrelation
times long and the estimate of τ has settled (changed < 5% over the last
block), or a cap is reached; a progress bar on stderr shows the steps.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError, SoftbondError
from .objective import _Objective
from .result import Posterior

#: chain length in autocorrelation times that the check asks for
N_TAU = 50


def _log_prob(obj: _Objective, lo, hi, noise_var: float):
    def log_prob(x):
        if np.any(x < lo) or np.any(x > hi):
            return -np.inf
        before = obj.rejections
        r = obj(x)
        if obj.rejections > before:
            return -np.inf
        return -0.5 * float(r @ r) / noise_var
    return log_prob


def _initial(th, lo, hi, cov_int, noise_var, nw: int, rng) -> np.ndarray:
    """Walkers in a small ball shaped like the Jacobian covariance."""
    k = th.size
    c = cov_int * noise_var if np.all(np.isfinite(cov_int)) else np.eye(k) * 1e-6
    sd = np.sqrt(np.clip(np.diag(c), 1e-16, None))
    shrink = np.minimum(1.0, 0.1 / sd)
    c = c * np.outer(shrink, shrink) + np.diag((1e-8 * (1 + np.abs(th))) ** 2)
    try:
        L = np.linalg.cholesky(c)
    except np.linalg.LinAlgError:
        L = np.diag(np.sqrt(np.clip(np.diag(c), 1e-16, None)))
    p0 = th + 0.5 * rng.standard_normal((nw, k)) @ L.T
    with np.errstate(invalid="ignore"):
        lo_in = np.where(np.isfinite(lo), lo + 1e-9 * (1 + np.abs(lo)), -np.inf)
        hi_in = np.where(np.isfinite(hi), hi - 1e-9 * (1 + np.abs(hi)), np.inf)
    return np.clip(p0, lo_in, hi_in)


def _run(sampler, p0, n_steps: int | None, max_steps: int, progress: bool) -> tuple[int, float]:
    """Run the chain; returns (steps, longest τ). Fixed length if *n_steps* is given."""
    if n_steps is not None:
        sampler.run_mcmc(p0, n_steps, progress=progress)
        tau = sampler.get_autocorr_time(tol=0)
        return n_steps, float(np.max(tau)) if np.all(np.isfinite(tau)) else math.inf
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=max_steps, desc="emcee", unit="step", leave=False)
    state, done, old, tmax = p0, 0, math.inf, math.inf
    block = 200
    try:
        while done < max_steps:
            n = min(block, max_steps - done)
            state = sampler.run_mcmc(state, n, progress=False)
            done += n
            if bar is not None:
                bar.update(n)
            tau = sampler.get_autocorr_time(tol=0)
            tmax = float(np.max(tau)) if np.all(np.isfinite(tau)) else math.inf
            if bar is not None:
                bar.set_postfix(tau=f"{tmax:.1f}", need=f"{N_TAU * tmax:.0f}")
            if done >= N_TAU * tmax and abs(old - tmax) < 0.05 * tmax:
                break
            old = tmax
            block = max(block, int(0.25 * done))
    finally:
        if bar is not None:
            bar.close()
    return done, tmax


def sample_posterior(obj: _Objective, th, lo, hi, cov_int, noise_var, n_walkers, n_steps,
                     burn, thin, progress, seed, max_steps: int = 20000) -> Posterior:
    """Sample the posterior of the free parameters around the best fit *th*."""
    try:
        import emcee
    except ImportError:
        raise SoftbondError("posterior sampling needs emcee: pip install 'softbond[mcmc]'") \
            from None
    k = th.size
    nw = n_walkers if n_walkers is not None else max(4 * k, 16)
    if nw < 2 * k or nw % 2:
        raise ParameterError(f"n_walkers must be even and >= 2 x free parameters ({2 * k}); "
                             f"got {nw}")
    if n_steps is not None and n_steps < 10:
        raise ParameterError(f"n_steps must be >= 10; got {n_steps}")
    if max_steps < 10:
        raise ParameterError(f"max_steps must be >= 10; got {max_steps}")
    rng = np.random.default_rng(seed + 1)
    p0 = _initial(th, lo, hi, cov_int, noise_var, nw, rng)
    # differential-evolution moves follow the long, narrow valleys of correlated
    # parameters far better than the default stretch move (shorter τ)
    moves = [(emcee.moves.DEMove(), 0.8), (emcee.moves.DESnookerMove(), 0.2)]
    log_prob = _log_prob(obj, lo, hi, noise_var)
    sampler = emcee.EnsembleSampler(nw, k, log_prob, moves=moves)
    # emcee wraps the function in one that prints its own 25-line report of any
    # exception, a KeyboardInterrupt included, to stdout before passing it on; the
    # function takes no extra arguments, so the wrapper adds nothing but that report
    if getattr(sampler, "log_prob_fn", None) is not None:
        sampler.log_prob_fn = log_prob
    sampler.random_state = np.random.RandomState(seed).get_state()
    steps, tmax = _run(sampler, p0, n_steps, max_steps, progress)
    tau = sampler.get_autocorr_time(tol=0)
    converged = math.isfinite(tmax) and steps >= N_TAU * tmax
    b = burn if burn is not None else (int(min(3 * tmax, steps // 2)) if math.isfinite(tmax)
                                       else steps // 2)
    chain = sampler.get_chain(discard=b, thin=thin, flat=True)
    ext = np.array([obj.space.to_external(x) for x in chain])
    names = obj.space.names
    q = np.percentile(ext, [16, 50, 84], axis=0)
    if converged:
        msg = (f"chain of {steps} steps is {steps / tmax:.0f} autocorrelation times "
               f"(longest tau = {tmax:.1f}); >= {N_TAU} is enough")
    else:
        msg = (f"chain too short: {steps} steps is only {steps / tmax:.1f} autocorrelation "
               f"times (longest tau = {tmax:.1f}); run >= {int(N_TAU * tmax) + 1} steps for "
               "trustworthy intervals")
    ext.setflags(write=False)
    return Posterior(
        names=names, samples=ext,
        median={n: float(q[1, i]) for i, n in enumerate(names)},
        lower={n: float(q[0, i]) for i, n in enumerate(names)},
        upper={n: float(q[2, i]) for i, n in enumerate(names)},
        autocorr_time={n: float(tau[i]) for i, n in enumerate(names)},
        n_walkers=nw, n_steps=steps, burn=b, thin=thin, converged=converged, message=msg,
        acceptance=float(np.mean(sampler.acceptance_fraction)))
