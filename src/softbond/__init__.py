"""softbond: friction and stress relaxation of soft solids on hard surfaces.

The strong bond model of Singh & Juvekar: a population balance of
interfacial bonds that form weak and turn strong with age. See docs/tour.md
for a tour; every quantity is dimensionless unless its name says otherwise.
"""

# (no "from __future__ import annotations" here: it would put the name
# "annotations" into dir(softbond))
from . import steady
from .dynamics import (
    AgeSnapshot,
    HoldSlideSeries,
    Segment,
    Simulation,
    hold,
    quasi_steady_validity,
    relaxation_validity,
    simulate,
    slide,
    slide_hold_slide,
)
from .errors import (
    ConfigError,
    DataFileError,
    ParameterError,
    SoftbondError,
    SoftbondWarning,
    SolverError,
)
from .example_data import copy_example, example_names, example_path
from .inputs.config import dumps_config, load_config, loads_config
from .inputs.consistency import ConsistencyReport
from .inputs.experiments import Experiment, experiment, experiment_names, physical_preset_names
from .inputs.molecular import MolecularParameters
from .inputs.params import PRESETS, StrongBondParams, preset, preset_names
from .inputs.physical import PhysicalSystem
from .linear_stability import StabilityResult, stability
from .relaxation import BondFrictionLaw, FoldJump, FrictionLaw, RelaxationResult, relax
from .special import e1, e1_g1, e1_scaled, g1, g1_scaled, k_scaled

# re-exported (x as x) because __all__ takes steady.__all__ whole, at its end
from .steady import SteadyState as SteadyState
from .steady import StressExtremum as StressExtremum
from .steady import steady_extrema as steady_extrema
from .steady import steady_state as steady_state
from .steady import steady_stress as steady_stress
from .steady import steady_stress_slope as steady_stress_slope
from .steady import stress_maximum as stress_maximum
from .steady import zero_velocity_slope as zero_velocity_slope

__version__ = "0.1.0"

#: Imported on first use (PEP 562): fitting and rsf pull in scipy.optimize,
#: data pint.
_LAZY = {
    "fit": "fitting",
    "FitResult": "fitting",
    "Posterior": "fitting",
    "RelaxationData": "inputs.data",
    "SteadyData": "inputs.data",
    "read_data": "inputs.data",
    "read_relaxation": "inputs.data",
    "read_steady": "inputs.data",
    "rate_state": "rsf",
    "healing": "rsf",
    "RateStateResult": "rsf",
    "HealingResult": "rsf",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'softbond' has no attribute {name!r}")

__all__ = [  # noqa: RUF022 - the lazy names are listed after the eager ones
    "PRESETS",
    "AgeSnapshot",
    "BondFrictionLaw",
    "ConfigError",
    "ConsistencyReport",
    "DataFileError",
    "Experiment",
    "FoldJump",
    "FrictionLaw",
    "HoldSlideSeries",
    "MolecularParameters",
    "ParameterError",
    "PhysicalSystem",
    "RelaxationResult",
    "Segment",
    "Simulation",
    "SoftbondError",
    "SoftbondWarning",
    "SolverError",
    "StabilityResult",
    "StrongBondParams",
    "__version__",
    "dumps_config",
    "e1",
    "e1_g1",
    "e1_scaled",
    "copy_example",
    "example_names",
    "example_path",
    "experiment",
    "experiment_names",
    "g1",
    "g1_scaled",
    "hold",
    "k_scaled",
    "load_config",
    "loads_config",
    "physical_preset_names",
    "preset",
    "preset_names",
    "quasi_steady_validity",
    "relax",
    "relaxation_validity",
    "simulate",
    "slide",
    "slide_hold_slide",
    "stability",
    "FitResult",
    "Posterior",
    "RelaxationData",
    "SteadyData",
    "fit",
    "read_data",
    "read_relaxation",
    "read_steady",
    "HealingResult",
    "RateStateResult",
    "healing",
    "rate_state",
]
__all__ += steady.__all__  # the steady law's public names
