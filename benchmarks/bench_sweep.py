"""Parameter sweep: 2 dask workers against 1 on the same grid.

Each case runs a whole sweep (submit, compute, save the chunk files,
assemble the netCDF file) of quasi-steady relaxation summaries on a
LocalCluster that is started once, before the timing, and kept for all
repeats; the reference is the same sweep on a cluster of one worker, so
the ratio is the parallel speed-up (at most the number of cores).

The second case is the machine's own ceiling for that speed-up: the same
chunks on a plain process pool of 2 against 1, without dask. On a shared
machine whose cores are busy with other work both ratios fall towards 1;
the load average printed beside the cases says how busy it was.
"""

from __future__ import annotations

import atexit
import contextlib
import multiprocessing
import os
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from softbond import sweep as sw

from run import Case

SPEC = sw.parse_spec("""
preset = "base"
[sweep]
chunk_size = 8

[grid]
V0 = { log = [0.5, 8.0, 32] }
t_wsw = { linear = [1.5, 3.0, 10] }

[quantities.relaxation]
times = [1.0, 5.0, 20.0]
fractions = [0.5, 0.1]
""", "bench_sweep")

_clients: dict[int, object] = {}
_stack = contextlib.ExitStack()
atexit.register(_stack.close)
_tmp = Path(_stack.enter_context(tempfile.TemporaryDirectory()))


def _client(n: int):
    if n not in _clients:
        _clients[n] = _stack.enter_context(sw.open_client(n_workers=n))
    return _clients[n]


def _sweep(n: int):
    def fn():
        return sw.run_sweep(SPEC, _tmp / f"w{n}.nc", client=_client(n), fresh=True)
    return fn


_pools: dict[int, ProcessPoolExecutor] = {}


def _pool(n: int) -> ProcessPoolExecutor:
    if n not in _pools:
        _pools[n] = ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"))
        _stack.callback(_pools[n].shutdown)
    return _pools[n]


def _plain(n: int):
    def fn():
        return list(_pool(n).map(sw.compute_chunk, [SPEC] * SPEC.n_chunks,
                                 range(SPEC.n_chunks)))
    return fn


def _dask_map(n: int):
    """The same chunks as _plain through dask (map and gather, no files)."""
    def fn():
        c = _client(n)
        futs = c.map(sw.compute_chunk, [SPEC] * SPEC.n_chunks, range(SPEC.n_chunks),
                     pure=False)
        return c.gather(futs)
    return fn


def _load() -> str:
    return f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"


CASES = [
    Case(f"sweep {SPEC.n_points} relaxations, 2 workers", _sweep(2), reference=_sweep(1),
         reference_name="1 worker (LocalCluster)", repeat=5,
         info=lambda: f"({SPEC.n_chunks} chunks of {SPEC.chunk_size}; {_load()})"),
    Case("same chunks, plain process pool of 2", _plain(2), reference=_plain(1),
         reference_name="pool of 1 (no dask)", repeat=5, info=lambda: f"({_load()})"),
    # dask's overhead: ratio = pool / dask, so 1/ratio is dask's cost over a plain pool
    Case("same chunks on dask (map, gather), 2 workers", _dask_map(2), reference=_plain(2),
         reference_name="process pool of 2 (no dask)", repeat=5, info=lambda: f"({_load()})"),
    Case("whole sweep (files, netCDF), dask 2 workers", _sweep(2), reference=_plain(2),
         reference_name="process pool of 2, chunks only", repeat=5,
         info=lambda: f"({_load()})"),
]
