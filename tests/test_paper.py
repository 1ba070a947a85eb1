"""The parametric study's trend verdicts follow from the numbers."""

from __future__ import annotations

import numpy as np

import softbond as sb
from softbond.paper import paper_figures, report_markdown


def test_paper_figures_verdicts_are_consistent():
    figs = paper_figures(n=40)
    assert [f.number for f in figs] == [1, 2, 3, 4, 5, 6]
    f1 = figs[0]
    late = [float(r.sigma_at(20.0)) for r in f1.results]
    assert f1.holds == (max(late) <= 1.1 * min(late))
    # Fig 6, weak-bond limit: the stress decays to zero with c = 1/2 for u_w = 1
    # (rest survival e^{-a}: c = ∫ a e^{-a} / (1 + ∫ e^{-a}) = 1/2)
    f6 = figs[5]
    assert f6.results[0].decay_constant == 0.5 and f6.holds
    # curves that hit an impasse sit at a local minimum of the steady law
    for f in figs:
        for r in f.results:
            if r.event == "impasse":
                mins = [e.V_hat for e in sb.steady_extrema(r.params) if e.kind == "minimum"]
                assert np.min(np.abs(np.array(mins) / r.event_V_hat - 1)) < 1e-6
    text = report_markdown(figs)
    assert text.count("*Trend*") == 6
