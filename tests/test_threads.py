"""The public compute functions from threads: the same answers as in one
thread, and the process's warnings machinery intact afterwards.

Library code must not swap process-global state (warnings filters, numpy's
error state, signal handlers, the working directory) around work that runs
in threads: ``warnings.catch_warnings`` from 8 threads left the warnings
module pointing at a stale record list (issue 27, item 4), after which no
warning showed in the process. The references are each call made once in
the main thread before the threads start.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import warnings
from pathlib import Path

import numpy as np
import pytest

import softbond as sb
from softbond.errors import SoftbondWarning

P = sb.preset("base")
GEL = sb.preset("gelatin-5pct")
V = np.array([0.05, 0.4, 2.0, 7.0])
T_FIT = np.concatenate([[0.0], np.geomspace(0.01, 30.0, 39)])


def _calls() -> dict[str, object]:
    """Name -> zero-argument call of a public compute function (small sizes)."""
    data = sb.RelaxationData(T_FIT, sb.relax(5.0, GEL, times=T_FIT / 31.7).sigma_hat * 1770.0,
                             V0=5.0 * 2.43e-4)
    return {
        "steady_stress closed": lambda: sb.steady_stress(V, P),
        "steady_stress quadrature": lambda: sb.steady_stress(V, P, method="quadrature"),
        "steady_state": lambda: sb.steady_state(V, GEL).strong_bonds,
        "steady_extrema": lambda: np.array([e.V_hat for e in sb.steady_extrema(
            sb.StrongBondParams(u_ws=5.0, gamma_hat=0.1895))]),
        "zero_velocity_slope": lambda: sb.zero_velocity_slope(GEL),
        "relax": lambda: sb.relax(5.0, P, n=300).sigma_hat,
        "simulate": lambda: sb.simulate([sb.slide(1.0, 15.0), sb.hold(15.0)], P,
                                        kappa=0.05, dt=0.05).sigma_hat,
        "fit": lambda: np.array(list(sb.fit(
            data, ("sigma_star",), params=GEL, n_starts=1, profile=False,
            values={"sigma_star": 1500.0, "V_star": 2.43e-4, "K_b": 230e3}).values.values())),
    }


def _same(a, b) -> bool:
    return np.array_equal(np.asarray(a), np.asarray(b))


def test_eight_threads_agree_with_one_and_warnings_still_show(recwarn):
    calls = _calls()
    reference = {name: call() for name, call in calls.items()}
    filters, show = warnings.filters, warnings.showwarning
    failures: list[str] = []
    barrier = threading.Barrier(8)

    def work(k: int) -> None:
        barrier.wait()  # all eight start together
        names = list(calls)
        for r in range(6):
            for name in names[k % len(names):] + names[:k % len(names)]:
                if name == "fit" and r > 0:
                    continue  # (the slowest: once a thread)
                try:
                    got = calls[name]()
                except Exception as exc:  # reported below, in the main thread
                    failures.append(f"{name}: {type(exc).__name__}: {exc}")
                    continue
                if not _same(got, reference[name]):
                    failures.append(f"{name}: differs from the one-thread answer")

    threads = [threading.Thread(target=work, args=(k,)) for k in range(8)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert failures == []
    # the warnings machinery is where it was: the same filter list and hook ...
    assert warnings.filters is filters
    assert warnings.showwarning is show
    # ... and a warning raised now is seen (the pytest record list entered before)
    recwarn.clear()
    sb.experiment("gelatin-5pct").consistency()
    assert any(issubclass(w.category, SoftbondWarning) and "MISMATCH" in str(w.message)
               for w in recwarn.list)


@pytest.mark.slow
def test_after_threads_a_plain_process_still_shows_warnings():
    """Outside pytest (whose own recorder could hide a broken state): 8 threads of
    the quadrature route, then the consistency warning reaches stderr."""
    script = """
import threading, numpy as np, softbond as sb
p = sb.preset("base")
def work():
    for _ in range(40):
        sb.steady_stress(np.array([0.05, 0.4, 2.0, 7.0]), p, method="quadrature")
ts = [threading.Thread(target=work) for _ in range(8)]
[t.start() for t in ts]
[t.join() for t in ts]
sb.experiment("gelatin-5pct").consistency()
"""
    src = Path(sb.__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(src), os.environ.get(
        "PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "SoftbondWarning" in out.stderr and "MISMATCH" in out.stderr


def test_quadrature_reports_a_missed_tolerance_without_catching_warnings(monkeypatch):
    """quad's complaint comes back in its return value (full_output) and is said
    once, as the package's warning; scipy's own IntegrationWarning never shows."""
    import scipy.integrate

    real = scipy.integrate.quad

    def complaining(*args, **kw):
        return (*real(*args, **kw)[:3], "the tolerance was not reached")

    monkeypatch.setattr(scipy.integrate, "quad", complaining)
    with pytest.warns(SoftbondWarning, match="did not reach its tolerance at 2 velocities"):
        sb.steady_stress([0.5, 2.0], P, method="quadrature")


#: process-global state a library must leave alone (it may run in threads):
#: the warnings filters and hooks, numpy's global error state, signal
#: handlers, the working directory
_GLOBAL_STATE = ("catch_warnings", "simplefilter(", "filterwarnings(", "resetwarnings(",
                 "warnings.showwarning =", "np.seterr(", "numpy.seterr(", "signal.signal(",
                 "os.chdir(")
#: the process's owners: the command line (one main thread; it decides how warnings
#: and signals show) and the sweep runner's ignoring of signals while it starts worker
#: processes (main thread only: tested there)
_OWNERS = {"cli/__init__.py": ("catch_warnings", "simplefilter(", "warnings.showwarning ="),
           "sweep/runner.py": ("signal.signal(",),
           # the program's own handlers: the explorer command keeps the CLI's SIGINT
           # handler against Panel's (main thread only), and figures' second process
           # (a process of its own) ignores Ctrl-C that the first answers
           "cli/explore.py": ("signal.signal(",),
           "cli/figures.py": ("signal.signal(",)}


def test_no_library_module_touches_process_global_state():
    root = Path(sb.__file__).resolve().parent
    found = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        allowed = _OWNERS.get(rel, ())
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("#", 1)[0]
            found += [f"{rel}:{n}: {w}" for w in _GLOBAL_STATE
                      if w in code and w not in allowed]
    assert found == []
