"""Parameter sweep of 320 relaxation points: 2 dask workers against 1, dask against a pool.

The two ratios of issue 15 ("2 workers at least 1.7x one, and dask within
1.15x of a plain process pool on the same chunks") are the first two cases:

1. ``sweep 320 relaxations, 2 workers``: the whole sweep (``run_sweep``:
   submit, compute, save the chunk files, assemble the netCDF file) on a
   LocalCluster of 2 workers against the same on a LocalCluster of 1.
2. ``sweep chunks on dask (map, gather), 2 workers``: the same chunks
   (``compute_chunk`` of the same spec, results back in the client) through
   dask against a plain ``ProcessPoolExecutor`` of 2; the printed ratio is
   pool/dask, and ``dask/pool`` beside it is the overhead (at most 1.15).

The rest say where the time goes: the pool of 2 against 1 (the machine's
own ceiling for the speed-up), dask's chunks alone on 2 workers against 1,
and the whole sweep against the pool's chunks (the cost of the files).
Every cluster and pool is started once, before the timing, and kept; the
runner warms each case up and then interleaves the pairs (A B A B ...).

Because the machine is shared, each case also prints the CPU time (not
wall time) per run that load does not spoil: ``chunks`` is the CPU the
chunks themselves took (each chunk's own thread time, summed), ``workers``
the CPU of the worker processes (the chunks plus dask's or the pool's work
there, nannies included), ``client`` that of this process (the client, the
dask scheduler of a LocalCluster, the chunk files and the netCDF file).
Read with them: on 2 free cores the wall time of 2 workers is at least
(workers + client) / 2, and the speed-up at most
(workers + client) of 1 worker over that.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import multiprocessing
import os
import statistics
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from softbond import sweep as sw

from run import Case

# 320 points, chunked by the spec's automatic size (4 chunks of 80 for this grid: the
# sweep holds about 0.3 s of work, and a chunk is at least 0.08 s so that dask's few ms
# a task stay small); the environment variable BENCH_SWEEP_CHUNK tries another
# chunk_size (more chunks: better balance, more dask and file work per point)
_CHUNK = os.environ.get("BENCH_SWEEP_CHUNK")
SPEC = sw.parse_spec(("" if _CHUNK is None else f"[sweep]\nchunk_size = {int(_CHUNK)}\n") + """
preset = "base"

[grid]
V0 = { log = [0.5, 8.0, 32] }
t_wsw = { linear = [1.5, 3.0, 10] }

[quantities.relaxation]
times = [1.0, 5.0, 20.0]
fractions = [0.5, 0.1]
""",
    "bench_sweep")

_stack = contextlib.ExitStack()
atexit.register(_stack.close)
_tmp = Path(_stack.enter_context(tempfile.TemporaryDirectory()))
logging.getLogger("distributed").setLevel(logging.ERROR)  # no shutdown chatter at exit


# -- CPU accounting -------------------------------------------------------------------
def _cpu(pids: list[int]) -> float:
    """CPU seconds (user + system) of the processes *pids* so far (from /proc)."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0.0
    for pid in pids:
        with contextlib.suppress(OSError):
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
    return total


class _Meter:
    """Per call of a case: CPU of the worker processes, of this process, of the chunks."""

    def __init__(self, pids) -> None:
        self._pids = pids  # callable: the worker processes (and nannies) now
        self.workers: list[float] = []
        self.client: list[float] = []
        self.chunks: list[float] = []

    def __call__(self, fn):
        def run():
            pids = self._pids()
            w0, c0 = _cpu(pids), time.process_time()
            out = fn()
            self.client.append(time.process_time() - c0)
            self.workers.append(_cpu(pids) - w0)
            if isinstance(out, list):
                self.chunks.append(sum(r["cpu_seconds"] for r in out))
            return out
        return run

    def reset(self) -> None:
        self.workers.clear()
        self.client.clear()
        self.chunks.clear()

    def text(self) -> str:
        def med(xs):
            return f"{statistics.median(xs[1:] or xs):.3f}" if xs else "-"  # past the warm-up
        chunks = f"chunks {med(self.chunks)} s, " if self.chunks else ""
        return f"{chunks}workers {med(self.workers)} s, client {med(self.client)} s"


def _children() -> list[int]:
    import psutil  # a dependency of distributed

    return [p.pid for p in psutil.Process().children(recursive=True)]


# -- the clusters and pools -----------------------------------------------------------
_clients: dict[int, object] = {}
_pids: dict[str, list[int]] = {}
_started: dict[int, float] = {}


def _client(n: int):
    if n not in _clients:
        before = set(_children())
        t0 = time.perf_counter()
        _clients[n] = _stack.enter_context(sw.open_client(n_workers=n))  # warms its workers
        _started[n] = time.perf_counter() - t0
        _pids[f"dask{n}"] = sorted(set(_children()) - before)
    return _clients[n]


_pools: dict[int, ProcessPoolExecutor] = {}


def _pool(n: int) -> ProcessPoolExecutor:
    if n not in _pools:
        _pools[n] = ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"))
        _stack.callback(_pools[n].shutdown)
        # start its processes and warm them, as open_client does a cluster's (the case's
        # own warm-up run finishes the job if one process took two of these)
        for f in [_pools[n].submit(sw.warm_up) for _ in range(n)]:
            f.result()
        _pids[f"pool{n}"] = sorted(_pools[n]._processes)
    return _pools[n]


_meters: dict[str, _Meter] = {}


def _meter(name: str) -> _Meter:
    if name not in _meters:
        _meters[name] = _Meter(lambda: _pids.get(name, []))
    return _meters[name]


def _sweep(n: int):
    """The whole sweep on a LocalCluster of *n* workers: chunks, files, netCDF."""
    def fn():
        return sw.run_sweep(SPEC, _tmp / f"w{n}.nc", client=_client(n), fresh=True)
    return _meter(f"dask{n}")(fn)


def _plain(n: int):
    """The sweep's chunks on a plain process pool of *n* (results back here, no files)."""
    def fn():
        return list(_pool(n).map(sw.compute_chunk, [SPEC] * SPEC.n_chunks,
                                 range(SPEC.n_chunks)))
    return _meter(f"pool{n}")(fn)


def _dask_map(n: int):
    """The same chunks as _plain through dask (one map, then gather; no files)."""
    def fn():
        c = _client(n)
        futs = c.map(sw.compute_chunk, [SPEC] * SPEC.n_chunks, range(SPEC.n_chunks),
                     pure=False)
        return c.gather(futs)
    return _meter(f"dask{n}")(fn)


def _load() -> str:
    return f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"


def _cpu_info(a: str, b: str) -> str:
    return f"[CPU per run: {a}: {_meters[a].text()}; {b}: {_meters[b].text()}]"


def _reset(*names: str):
    """Forget the CPU figures of *names* (each case prints its own runs only)."""
    def fn():
        for n in names:
            _meter(n).reset()
    return fn


def _first_info() -> str:
    return (f"({SPEC.n_chunks} chunks of {SPEC.chunk_size}; LocalCluster start with warm-up "
            f"{_started.get(1, float('nan')):.1f} s (1 worker), "
            f"{_started.get(2, float('nan')):.1f} s (2); {_load()}) {_cpu_info('dask2', 'dask1')}")


def _overhead_info() -> str:
    m = _meters
    # dask's cost over the pool on the same chunks: the must-show figure is wall time
    # (1/ratio); in CPU, the same quotient of all the work done (workers + client)
    cpu = ((statistics.median(m["dask2"].workers[1:]) + statistics.median(m["dask2"].client[1:]))
           / (statistics.median(m["pool2"].workers[1:])
              + statistics.median(m["pool2"].client[1:])))
    return (f"(ratio = pool/dask: dask/pool = 1/ratio, at most 1.15; in CPU dask/pool = "
            f"{cpu:.2f}; {_load()}) {_cpu_info('dask2', 'pool2')}")


def _named(fn, before):
    """*fn*, after calling *before* the first time (to reset the CPU figures)."""
    state = {"first": True}

    def run():
        if state["first"]:
            state["first"] = False
            before()
        return fn()
    return run


CASES = [
    Case(f"sweep {SPEC.n_points} relaxations, 2 workers",
         _named(_sweep(2), _reset("dask1", "dask2")), reference=_sweep(1),
         reference_name="1 worker (LocalCluster)", repeat=15, info=_first_info),
    Case("sweep chunks on dask (map, gather), 2 workers",
         _named(_dask_map(2), _reset("dask2", "pool2")), reference=_plain(2),
         reference_name="process pool of 2 (no dask)", repeat=15, info=_overhead_info),
    Case("sweep chunks, plain process pool of 2",
         _named(_plain(2), _reset("pool1", "pool2")), reference=_plain(1),
         reference_name="pool of 1 (no dask)", repeat=5,
         info=lambda: f"({_load()}) {_cpu_info('pool2', 'pool1')}"),
    Case("sweep chunks on dask (map, gather), 2 workers vs 1",
         _named(_dask_map(2), _reset("dask1", "dask2")), reference=_dask_map(1),
         reference_name="1 worker (LocalCluster)", repeat=5,
         info=lambda: f"({_load()}) {_cpu_info('dask2', 'dask1')}"),
    Case("whole sweep (files, netCDF), dask 2 workers", _named(_sweep(2), _reset("dask2")),
         reference=_plain(2), reference_name="process pool of 2, chunks only", repeat=5,
         info=lambda: f"({_load()})"),
]
