"""The inputs of a run: model quantities, parameter sets, physical scales and files.

Modules (each imported on its own; this package imports none of them, so a
low layer such as the steady law can take :mod:`softbond.inputs.params`
without pulling in the file readers above it):

- :mod:`~softbond.inputs.params`: the dimensionless bond parameters
  (:class:`StrongBondParams`) and the registry of named sets;
- :mod:`~softbond.inputs.molecular`, :mod:`~softbond.inputs.physical`,
  :mod:`~softbond.inputs.consistency`: molecular values, physical scales
  (the one home of t* and κ) and their consistency report;
- :mod:`~softbond.inputs.experiments`: an :class:`Experiment` (bonds,
  physical system, V̂0) and the named experiments;
- :mod:`~softbond.inputs.config`, :mod:`~softbond.inputs.protocol`,
  :mod:`~softbond.inputs.data`: parameter files, protocol files and
  measured data files;
- ``_pint``, ``_toml``, ``_tables``: unit parsing, TOML reading and the one
  checker of TOML tables.
"""
