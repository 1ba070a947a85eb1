"""The text report of a fit, in lmfit's form (a printer, apart from the result)."""

from __future__ import annotations

import math

from .model import _UNITS


def _g(v: float, digits: int = 8) -> str:
    if not math.isfinite(v):
        return str(v)
    return f"{v:.{digits}g}"


def _pair(v: float, err: float) -> str:
    """value +/- error with the value rounded to the error's 2 significant digits."""
    e_exp = math.floor(math.log10(err))
    if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
        v_exp = math.floor(math.log10(abs(v)))
        sig = max(v_exp - e_exp + 2, 2)
        return f"{v:.{sig - 1}e} +/- {err:.2g}"
    dec = max(0, -e_exp + 1)
    return f"{v:.{dec}f} +/- {err:.{dec}f}" if dec > 0 or err >= 10 else f"{v:.0f} +/- {err:.2g}"


def _unit(n: str) -> str:
    u = _UNITS.get(n, ("", ""))[1]
    return f" {u}" if u else ""


def chisqr_label(r) -> str:
    """χ² with its unit: dimensionless when weighted, else Pa² (and the RMS residual)."""
    if any(d["sigma_err"] is not None for d in r.datasets):
        return f"{_g(r.chisqr)} (dimensionless: residuals in data uncertainties)"
    rms = math.sqrt(r.chisqr / r.ndata)
    return f"{_g(r.chisqr)} Pa^2 (no data uncertainties; RMS residual {rms:.4g} Pa)"


def _statistics(r) -> list[str]:
    kinds = [d["kind"] for d in r.datasets]
    lines = ["[[Model]]",
             f"    softbond strong bond model: {kinds.count('relaxation')} relaxation "
             f"curve(s), {kinds.count('steady')} steady friction curve(s)"]
    for d in r.datasets:
        v0 = f", V0 = {d['V0']:.4g} m/s" if d.get("V0") else ""
        if v0 and d.get("V0_source"):
            v0 += f" from {d['V0_source']}"
        lines.append(f"    {d['kind']:10s} {d['source']} ({len(d['x'])} points{v0})")
    return [
        *lines,
        "[[Fit Statistics]]",
        f"    # fitting method   = least_squares (trf), {r.n_starts} starts "
        f"({r.n_best} reached the best chi-square)",
        f"    # function evals   = {r.nfev}",
        f"    # data points      = {r.ndata}",
        f"    # variables        = {r.nvarys}",
        f"    chi-square         = {chisqr_label(r)}",
        f"    reduced chi-square = {_g(r.redchi)}",
        f"    Akaike info crit   = {_g(r.aic)}",
        f"    Bayesian info crit = {_g(r.bic)}",
        "    # error bars       = " + (
            "from the Jacobian, scaled by sqrt(reduced chi-square) "
            "(no data uncertainties given)" if r.errors_scaled else
            "from the Jacobian and the data uncertainties (not rescaled)"),
        f"    # success          = {r.success}: {r.message}",
    ]


def _bounded(r, n: str) -> bool:
    """True if *n* is flagged only for a strong correlation and its profile is
    bounded at 1σ on both sides (so the data do determine it)."""
    if not r.flags.get(n, "").startswith("|corr"):
        return False
    p = next((q for q in r.profiles if q.name == n), None)
    return p is not None and not p.flat and all(math.isfinite(v) for v in p.intervals[1]) \
        and r.bounds[n][0] < p.intervals[1][0] and p.intervals[1][1] < r.bounds[n][1]


def _variables(r, width: int) -> list[str]:
    lines = ["[[Variables]]"]
    for n in (*r.free, *r.fixed, *r.derived):
        u, v = _unit(n), r.values[n]
        head = f"    {n + ':':{width}s} "
        if n in r.fixed:
            src = r.provenance.get(n)
            lines.append(f"{head}{_g(v, 6)}{u} (fixed{': ' + src if src else ''})")
            continue
        err = r.stderr.get(n, math.nan)
        if _bounded(r, n):
            pct = f" ({abs(err / v) * 100:.2g}%)" if v != 0 else ""
            body = f"{_pair(v, err)}{u}{pct} (strongly correlated, {r.flags[n]}; see the profile)"
        elif n in r.flags:
            body = f"{_g(v, 6)}{u} +/- (not identifiable: {r.flags[n]})"
        elif math.isfinite(err) and err > 0:
            pct = f" ({abs(err / v) * 100:.2g}%)" if v != 0 else ""
            body = f"{_pair(v, err)}{u}{pct}"
        else:
            body = f"{_g(v, 6)}{u} +/- (error not available)"
        if n in r.free:
            body += f" (init = {_g(r.init[n], 6)}{u})"
        else:
            body += {"t_star": " == 'sigma_star/(K_b*V_star)'",
                     "V_star": " == 'sigma_star/(K_b*t_star)'"}.get(
                         n, " == 'sigma_star/(t_star*V_star)'")
        lines.append(head + body)
    return lines


def _profiles(r, width: int) -> list[str]:
    if not r.profiles:
        return []
    lines = ["[[Confidence Intervals]] (profile likelihood, beside the Jacobian's +/- 1 and 2 "
             "stderr)"]
    for p in r.profiles:
        u, v, se = _unit(p.name), r.values[p.name], r.stderr.get(p.name, math.nan)
        parts = []
        for k in (1, 2):
            lo, hi = p.intervals[k]
            jac = (f"; Jacobian [{_g(v - k * se, 5)}, {_g(v + k * se, 5)}]"
                   if math.isfinite(se) else "")
            parts.append(f"{k}sigma [{_g(lo, 5)}, {_g(hi, 5)}] (-{_g(v - lo, 2)}/+{_g(hi - v, 2)})"
                         f"{jac}")
        flat = "  FLAT: the data do not determine it" if p.flat else ""
        lines.append(f"    {p.name + ':':{width}s} " + "  ".join(parts[:1]) + f"{u}{flat}")
        lines.append(f"    {'':{width}s} " + parts[1] + u)
    return lines


def _correlations(r, min_correl: float) -> list[str]:
    k = len(r.free)
    pairs = []
    for i in range(k):
        for j in range(i + 1, k):
            c = r.correlation[i, j]
            if math.isfinite(c) and abs(c) > min_correl:
                pairs.append((abs(c), f"    C({r.free[i]}, {r.free[j]}) = {c:+.4f}"))
    if not pairs:
        return []
    return [f"[[Correlations]] (unreported correlations are < {min_correl:.3f})",
            *[s for _, s in sorted(pairs, reverse=True)]]


def _posterior(r, width: int) -> list[str]:
    po = r.posterior
    if po is None:
        return []
    lines = [f"[[Posterior]] (emcee: {po.n_walkers} walkers x {po.n_steps} steps, "
             f"burn-in {po.burn}, thin {po.thin}, acceptance {po.acceptance:.2f})"]
    for n in po.names:
        m, lo, hi = po.median[n], po.lower[n], po.upper[n]
        lines.append(f"    {n + ':':{width}s} {_g(m, 6)}{_unit(n)} (+{_g(hi - m, 2)} / "
                     f"-{_g(m - lo, 2)}) 68% interval [{_g(lo, 6)}, {_g(hi, 6)}], "
                     f"tau = {po.autocorr_time[n]:.1f} steps")
    return [*lines, f"    # {po.message}"]


def fit_report(r, min_correl: float = 0.1) -> str:
    """The report of a :class:`FitResult`: statistics, variables, intervals,
    correlations, posterior, warnings."""
    width = max(len(n) for n in (*r.free, *r.fixed, *r.derived)) + 1
    lines = [*_statistics(r), *_variables(r, width), *_profiles(r, width),
             *_correlations(r, min_correl), *_posterior(r, width)]
    warnings = [*r.notes]
    unbounded = {n: why for n, why in r.flags.items() if not _bounded(r, n)}
    if unbounded:
        warnings.append("not identifiable: " + "; ".join(f"{n} ({why})"
                                                         for n, why in unbounded.items()))
    corr = [n for n in r.flags if _bounded(r, n)]
    if corr:
        warnings.append("strongly correlated, but bounded by their profiles (use the profile "
                        "intervals): " + ", ".join(corr))
    flat = [p.name for p in r.profiles if p.flat]
    if flat:
        warnings.append("flat profile (undetermined): " + ", ".join(flat))
    if not r.success:
        warnings.append(f"the optimiser did not converge: {r.message}")
    if warnings:
        lines += ["[[Warnings]]", *[f"    {w}" for w in warnings]]
    return "\n".join(lines)
