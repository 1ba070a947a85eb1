"""Physical units (compatibility module): the names now live in
:mod:`softbond.inputs.molecular` (quantity parsing, :class:`MolecularParameters`),
:mod:`softbond.inputs.physical` (:class:`PhysicalSystem`; the one home of t* and κ),
:mod:`softbond.inputs.consistency` (:class:`ConsistencyCheck`,
:class:`ConsistencyReport`) and :mod:`softbond.inputs.experiments`
(:class:`Experiment` and the named experiments of the one registry
:data:`softbond.inputs.params.REGISTRY`).

``from softbond.inputs.units import X`` keeps working for every name it had.
"""

from __future__ import annotations

from .consistency import ConsistencyCheck, ConsistencyReport
from .experiments import (
    EXPERIMENTS,
    GELATIN_MOLECULAR,  # noqa: F401 - kept importable
    Experiment,
    experiment,
    experiment_names,
    physical_preset_names,
)
from .molecular import BOLTZMANN, ROOM_TEMPERATURE, MolecularParameters
from .physical import SI_COLUMNS, PhysicalSystem

__all__ = [
    "BOLTZMANN",
    "EXPERIMENTS",
    "ROOM_TEMPERATURE",
    "SI_COLUMNS",
    "ConsistencyCheck",
    "ConsistencyReport",
    "Experiment",
    "MolecularParameters",
    "PhysicalSystem",
    "experiment",
    "experiment_names",
    "physical_preset_names",
]
