"""Point evaluation: the definition of a sweep's numbers, one grid point and one chunk."""

from __future__ import annotations

import contextlib
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..dynamics import slide_hold_slide
from ..errors import ParameterError, SolverError
from ..inputs.params import StrongBondParams
from ..relaxation import relax
from ..relaxation.events import COMPLETED
from ..steady import steady_state, steady_stress, zero_velocity_slope
from .types import (
    _FLAG_VARIABLES,
    _RESLIDE_OUTPUTS,
    _STEADY_OUTPUTS,
    EVENT_CODES,
    INTERIOR_PEAK_CODES,
    NO_JUMP_T_HAT,
    RESLIDE_EVENT_CODES,
    ReslideQuery,
    SweepSpec,
)


def evaluate_point(spec: SweepSpec, index: int) -> dict[str, Any]:
    """Every requested quantity at flat grid index *index*.

    This is the definition of a sweep's numbers: plain calls of
    :func:`softbond.steady_state`, :func:`softbond.zero_velocity_slope`,
    :func:`softbond.steady_stress` and :func:`softbond.relax` (with
    ``RelaxationResult.sigma_at`` and ``time_to_fraction`` at each time and
    fraction), and one :func:`softbond.slide_hold_slide` call for all the
    hold times. A value that does not exist (past a runaway, or the solver
    failed) is NaN and the ``event`` (``reslide_event``) entry says why; a
    relaxation through a fold jumps and completes (``n_jumps``,
    ``first_jump_t_hat``, :data:`NO_JUMP_T_HAT` where there is no jump).

    Returns
    -------
    dict
        Variable name -> float, 1-D array (for the V_hat, t_hat, fraction
        and hold_time dimensions) or int (``event``, ``reslide_event``;
        ``interior_peak`` is an int array); ``"message"`` holds the
        solvers' messages on a solver error, else "".
    """
    params, v0, kappa = spec.point(index)
    out: dict[str, Any] = {"message": ""}
    if spec.steady is not None:
        vs = np.asarray(spec.steady.V_hat, dtype=np.float64)
        try:
            s = steady_state(vs, params)
            vals = {"sigma_hat": s.sigma_hat, "bonds": s.bonds,
                    "weak_bonds": s.weak_bonds, "strong_bonds": s.strong_bonds}
        except (SolverError, ParameterError) as exc:
            vals = dict.fromkeys(_STEADY_OUTPUTS, np.full(vs.shape, np.nan))
            out["message"] = f"steady: {_why(exc)}"
        for o in spec.steady.outputs:
            out[_STEADY_OUTPUTS[o][0]] = np.asarray(vals[o], dtype=np.float64)
    q = spec.relaxation
    if q is not None:
        nt, nf = len(q.times), len(q.fractions)
        res: dict[str, Any] = {
            "decay_constant": np.nan, "sigma0_hat": np.nan, "tail_amplitude": np.nan,
            "event_t_hat": np.nan, "event": EVENT_CODES[COMPLETED],
            "n_jumps": np.nan, "first_jump_t_hat": np.nan,
            "sigma_c": np.full(nt, np.nan), "time_to_fraction": np.full(nf, np.nan)}
        if not q.needs_path:
            try:
                if "decay_constant" in q.outputs:
                    res["decay_constant"] = zero_velocity_slope(params)
                if "sigma0_hat" in q.outputs:
                    res["sigma0_hat"] = float(steady_stress(np.array([v0]), params)[0])
            except ParameterError as exc:
                res["decay_constant"] = res["sigma0_hat"] = np.nan
                res["event"] = EVENT_CODES["out_of_range"]
                out["message"] = _join(out["message"], f"relaxation: {_why(exc)}")
        else:
            try:
                r = relax(v0, params, t_end=q.t_end, n=2)
            except (SolverError, ParameterError) as exc:
                res["event"] = EVENT_CODES["out_of_range" if isinstance(exc, ParameterError)
                                           else "solver_error"]
                out["message"] = _join(out["message"], f"relaxation: {_why(exc)}")
                r = None
            if r is not None:
                if "tail_amplitude" in q.outputs:  # the panels continued to V̂ = 1e-300
                    res["tail_amplitude"] = r.tail_amplitude
                res.update(decay_constant=r.decay_constant, sigma0_hat=r.sigma0_hat,
                           event_t_hat=r.event_t_hat,
                           event=EVENT_CODES[r.event], n_jumps=float(len(r.jumps)),
                           first_jump_t_hat=r.jumps[0].t_hat if r.jumps else NO_JUMP_T_HAT)
                for i, t in enumerate(q.times):
                    with contextlib.suppress(ParameterError):
                        res["sigma_c"][i] = float(r.sigma_at(t))
                for i, f in enumerate(q.fractions):
                    with contextlib.suppress(ParameterError):
                        res["time_to_fraction"][i] = r.time_to_fraction(f)
                finite = all(np.all(np.isfinite(res[k])) for k in q.outputs if k != "event")
                if r.event == COMPLETED and not finite:
                    res["event"] = EVENT_CODES["solver_error"]
                    out["message"] = "relaxation: a summary came out non-finite"
        for o in q.outputs:
            out[o] = res[o]
    if spec.reslide is not None:
        out.update(_evaluate_reslide(spec.reslide, params, kappa, out))
    return out


def _why(exc: Exception) -> str:
    """A model error as a point's message (ParameterError: outside the model's range)."""
    return f"outside the model's range: {exc}" if isinstance(exc, ParameterError) else str(exc)


def _join(*messages: str) -> str:
    return "; ".join(m for m in messages if m)


def _evaluate_reslide(q: ReslideQuery, params: StrongBondParams, kappa: float | None,
                      out: dict[str, Any]) -> dict[str, Any]:
    assert kappa is not None  # parse_spec requires it
    n = len(q.hold_times)
    res: dict[str, Any] = {name: np.full(n, np.nan) for name in _RESLIDE_OUTPUTS}
    res["interior_peak"] = np.full(n, INTERIOR_PEAK_CODES["not_computed"], dtype=np.int8)
    res["reslide_event"] = RESLIDE_EVENT_CODES[COMPLETED]
    message = ""
    code = RESLIDE_EVENT_CODES["solver_error"]
    try:
        holds, re = q.inputs(kappa)  # a time beyond the float range in tau_w: out of range
        r = slide_hold_slide(q.V_hat, holds, params, kappa=kappa, reslide_duration=re, dt=q.dt)
    except (SolverError, ParameterError) as exc:
        r = None
        message = f"reslide: {_why(exc)}"
        if isinstance(exc, ParameterError):
            code = RESLIDE_EVENT_CODES["out_of_range"]
    if r is not None:
        res.update(peak_sigma_hat=r.peak_sigma_hat, peak_minus_steady=r.peak_minus_steady,
                   peak_delay_t_hat=r.peak_delay_t_hat,
                   hold_end_sigma_hat=r.hold_end_sigma_hat,
                   hold_end_strong_bonds=r.hold_end_strong_bonds,
                   interior_peak=r.interior_peak.astype(np.int8))
        if not all(np.all(np.isfinite(res[o])) for o in q.outputs
                   if o not in ("interior_peak", "reslide_event")):
            message = "reslide: a result came out non-finite"
    if message:
        res = {name: np.full(n, np.nan) for name in _RESLIDE_OUTPUTS}
        res["interior_peak"] = np.full(n, INTERIOR_PEAK_CODES["not_computed"], dtype=np.int8)
        res["reslide_event"] = code
        out["message"] = _join(out["message"], message)
    return {o: res[o] for o in q.outputs}


def compute_chunk(spec: SweepSpec, chunk: int) -> dict[str, Any]:
    """Evaluate every grid point of chunk number *chunk* (one dask task).

    Returns
    -------
    dict
        ``"chunk"``, ``"start"``, ``"stop"``, ``"spec_hash"``, one array per
        output variable of shape ``(stop - start, *extra dims)`` (NaN where
        masked; ``event`` int8), ``"messages"``: up to five
        ``(flat index, message)`` pairs of solver errors, ``"seconds"``: the
        wall time taken, and ``"cpu_seconds"``: the CPU time of the thread
        that ran it (what the chunk itself cost, whatever else the process
        or the machine was doing), s.
    """
    import time

    t0, c0 = time.perf_counter(), time.thread_time()
    start, stop = spec.chunk_bounds(chunk)
    n = stop - start
    extra = spec.extra_coords()
    arrays: dict[str, NDArray] = {}
    for name, edims in spec.variables().items():
        shape = (n, *(len(extra[d]) for d in edims))
        arrays[name] = np.zeros(shape, dtype=np.int8) if name in _FLAG_VARIABLES \
            else np.empty(shape)
    messages: list[tuple[int, str]] = []
    for j in range(n):
        vals = evaluate_point(spec, start + j)
        for name in arrays:
            arrays[name][j] = vals[name]
        if vals["message"] and len(messages) < 5:
            messages.append((start + j, vals["message"]))
    return {"chunk": chunk, "start": start, "stop": stop, "spec_hash": spec.hash,
            **arrays, "messages": messages, "seconds": time.perf_counter() - t0,
            "cpu_seconds": time.thread_time() - c0}


def warm_up() -> float:
    """Load the compiled kernels of a relaxation or steady point into this process.

    Called on each new worker of a LocalCluster (:func:`~softbond.sweep.open_client`),
    all at once, so that loading numba's cached machine code (about 0.5 s of
    CPU a process, 0.4 s more for the imports) is done at cluster start and
    not inside the first chunk each worker runs, where it would also set
    the scheduler's first estimate of a chunk's duration. A failure here is
    not an error: the first chunk then loads what it needs.

    Returns
    -------
    float
        CPU seconds it took in this process, s.
    """
    import time

    t0 = time.process_time()
    params = StrongBondParams()
    r = relax(2.0, params, t_end=20.0, n=2)
    float(r.sigma_at(5.0))
    r.time_to_fraction(0.5)
    _ = r.decay_constant, r.sigma0_hat, r.tail_amplitude
    steady_state(np.array([0.5, 2.0]), params)
    float(steady_stress(np.array([2.0]), params)[0])
    zero_velocity_slope(params)
    return time.process_time() - t0
