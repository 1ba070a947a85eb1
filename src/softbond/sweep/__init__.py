"""Parameter sweeps: the model mapped over a grid of parameters, on dask.

A sweep is described by a TOML *spec* (:func:`load_spec`): the grid axes
(lists, linear or log ranges over ``u_w``, ``u_ws`` or ``u_s``, ``t_wsw``,
``tau_ws``, ``lambda_ws``, ``gamma_hat``, ``V0`` and ``kappa``), the fixed
values, and the quantities to compute at every grid point:

- ``[quantities.steady]``: steady stress σ̂0 and the bond fractions N/N0,
  N_w/N0, N_s/N0 at given sliding velocities V̂ (Eq 42;
  :func:`softbond.steady_state`);
- ``[quantities.relaxation]``: summaries of the quasi-steady relaxation
  from V̂0 (Eqs 43-45; :func:`softbond.relax`): the decay constant c,
  σ̂0(V̂0), σ̂c at given times, the times to fall to given fractions of
  σ̂0, the tail amplitude and how it ended (the *event*);
- ``[quantities.reslide]``: slide-hold-slide in the time-dependent model
  (:func:`softbond.slide_hold_slide`, which needs κ = ``kappa``): per hold
  time the peak stress on re-sliding, the peak minus σ̂0(V̂), whether the
  peak lies inside the re-slide, and how the simulation ended
  (``reslide_event``).

The grid is flattened in C order and cut into contiguous *chunks* of
``chunk_size`` points; one chunk is one task (:func:`compute_chunk`), so a
task is many model evaluations. :class:`SweepRun` runs the chunks on a
dask.distributed client (or in-process), keeps each finished chunk as a
file in ``OUT.parts/`` (written atomically) with a manifest keyed by the
hash of the spec and an append-only log, and on the next run with the same
spec computes only the chunks that are missing. :meth:`SweepRun.assemble`
builds an :class:`xarray.Dataset` (one dimension per axis, units and
long names in the attributes, the spec in the global attributes) and
writes it to netCDF atomically (netCDF-3 with 64-bit offsets through
scipy, netCDF-4 through h5netcdf for datasets over 2 GiB:
:func:`~softbond.sweep.assembly.netcdf_engine`). Resume state is verified, not
trusted: each chunk's SHA-256 is kept in the manifest (rewritten at most
once a second while chunks come in, and at the end of every run), a chunk
that does not match or has no record is judged by its contents, damaged
chunks are computed again and a damaged manifest or log is rebuilt
(:mod:`softbond.sweep._verify`).

The package's modules: :mod:`~softbond.sweep.types` (axes, queries, the spec
object, event codes), :mod:`~softbond.sweep.spec` (the TOML format, plot
slices, cost estimates), :mod:`~softbond.sweep.evaluate` (one point, one
chunk), :mod:`~softbond.sweep.store` (the parts directory: lock, manifest,
log, verified chunks, and removing exactly what the sweep made),
:mod:`~softbond.sweep.assembly` (the Dataset and its netCDF file) and
:mod:`~softbond.sweep.runner` (dask, interruption, lost workers; a
:class:`SweepRun` has a store and holds its lock until the netCDF file is
in place).

Points where the relaxation runs away or the solver fails, or where the
model refuses the point's parameters (``out_of_range``), are data, not
errors (a relaxation through a fold of the steady law jumps to the slow
branch and completes; ``n_jumps`` and ``first_jump_t_hat`` say so): the
``event`` variable (int8 with CF ``flag_values``/``flag_meanings``) says
what happened and the quantities that do not exist there are masked (NaN
in memory, ``_FillValue`` in the file; the file holds no NaN). Every
masked value has a non-zero event (``reslide_event`` for the re-slide
outputs).
"""


from ._paths import check_distinct_files as check_distinct_files
from .assembly import open_result
from .evaluate import compute_chunk, evaluate_point, warm_up
from .runner import MAX_CONNECT_TIMEOUT as MAX_CONNECT_TIMEOUT
from .runner import ChunkDone, SweepRun, open_client, run_sweep
from .runner import scheduler_address as scheduler_address
from .spec import PlotOptions, estimate_seconds, load_spec, parse_spec, plot_options
from .spec import plot_table as plot_table
from .store import PartsStore as PartsStore
from .store import check_outside_parts as check_outside_parts
from .types import AXIS_NAMES as AXIS_NAMES
from .types import (
    EVENT_CODES,
    FILL_VALUE,
    INTERIOR_PEAK_CODES,
    RESLIDE_EVENT_CODES,
    Axis,
    SweepSpec,
)
from .types import FORMAT_VERSION as FORMAT_VERSION
from .types import MAX_AXIS_POINTS as MAX_AXIS_POINTS
from .types import NO_JUMP_T_HAT as NO_JUMP_T_HAT
from .types import RelaxationQuery as RelaxationQuery
from .types import ReslideQuery as ReslideQuery
from .types import SteadyQuery as SteadyQuery

__all__ = [
    "EVENT_CODES",
    "FILL_VALUE",
    "INTERIOR_PEAK_CODES",
    "RESLIDE_EVENT_CODES",
    "Axis",
    "ChunkDone",
    "PlotOptions",
    "SweepRun",
    "SweepSpec",
    "compute_chunk",
    "estimate_seconds",
    "evaluate_point",
    "load_spec",
    "open_client",
    "open_result",
    "parse_spec",
    "plot_options",
    "run_sweep",
    "warm_up",
]

#: Format of the parts directory and of the spec hash; bump on any change
