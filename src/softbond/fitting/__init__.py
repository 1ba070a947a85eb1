"""Fitting the strong bond model to measured relaxation and friction data.

The package, read in the order a fit runs:

* :mod:`.model` — the forward model of a dataset (:func:`model_stress`)
  and the parameter names;
* :mod:`.parameters` — :class:`Parameter` (name, value, vary, min, max)
  and the :class:`Parameters` set a fit's parameters travel in;
* :mod:`.objective` — datasets from what :func:`fit` accepts, and the
  weighted residuals;
* :mod:`.core` — :func:`fit` as prepare → search (:mod:`.search`, multi-start
  least squares) → errors (:mod:`.uncertainty`, the Jacobian;
  :mod:`.profile`, profile likelihood) → result (:mod:`.result`,
  :class:`FitResult`, printed by :mod:`.report`);
* :mod:`.mcmc` — posterior sampling with emcee (``softbond[mcmc]``);
* :mod:`.design` — identifiability and experiment design from the Fisher
  information.

All values going in and out are SI floats for the scales (σ* Pa, V* m/s,
t* s, K_b Pa/m) and plain numbers for the dimensionless parameters.
"""

from .core import fit
from .model import DIMENSIONLESS, ENGINES, PARAMETER_NAMES, SCALES, model_stress
from .objective import as_datasets
from .parameters import Parameter, Parameters
from .result import FitResult, Posterior, Profile

__all__ = [
    "DIMENSIONLESS",
    "ENGINES",
    "PARAMETER_NAMES",
    "SCALES",
    "FitResult",
    "Parameter",
    "Parameters",
    "Posterior",
    "Profile",
    "as_datasets",
    "fit",
    "model_stress",
]
