"""Running a sweep: the dask client, the chunks as tasks, interruption and resume."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError, ParameterError, SoftbondError, SolverError
from . import assembly
from .evaluate import compute_chunk, warm_up
from .spec import load_spec
from .store import PartsStore, _now
from .types import SweepSpec


@dataclass(frozen=True)
class ChunkDone:
    """Progress report of :meth:`SweepRun.iter_run`: one chunk finished and saved.

    Attributes
    ----------
    chunk : int
        Chunk number.
    n_points : int
        Grid points in it.
    done_chunks, total_chunks : int
        Chunks finished so far (including those reused from disk) and in all.
    """

    chunk: int
    n_points: int
    done_chunks: int
    total_chunks: int



def _scheduler_name(client) -> str:
    if client is None:
        return "in-process"
    try:
        return str(client.scheduler.address)
    except Exception:  # pragma: no cover - informational only
        return "dask"



class SweepRun:
    """A sweep bound to its output file, resumable through ``OUT.parts/``.

    Parameters
    ----------
    spec : SweepSpec
        What to compute.
    out : path
        The netCDF file to assemble; finished chunks live in
        ``<out>.parts/`` (``chunk-NNNNNN.npz``, ``manifest.json`` with the
        spec hash, ``log.jsonl`` with one line per computed chunk) until
        :meth:`assemble` succeeds: its :class:`~softbond.sweep.store.PartsStore`,
        :attr:`store`.
    fresh : bool
        Discard the chunks left by an earlier run (of any spec), once this
        run holds the parts directory's lock.
    worker_wait : float
        Seconds a dask run waits while the cluster has no worker (or the
        scheduler cannot be reached) before it stops with a SolverError,
        keeping the finished chunks, s.

    Raises
    ------
    ConfigError
        If ``<out>.parts`` is a symbolic link or not a directory, or the spec
        file lies in it; when running, if it belongs to a different spec (and
        not *fresh*), or another process is running a sweep into it.

    Notes
    -----
    The lock is taken when :meth:`iter_run` starts and held until
    :meth:`assemble` has put the netCDF file in place and removed the parts
    (or until an interruption or failure), so that no other run meets a
    half-removed parts directory.
    """

    def __init__(self, spec: SweepSpec, out: str | os.PathLike[str], *, fresh: bool = False,
                 worker_wait: float = 60.0) -> None:
        if not (isinstance(worker_wait, (int, float)) and 0 < worker_wait < 1e6):
            raise ParameterError(f"worker_wait must be a number of seconds in (0, 1e6); got "
                                 f"{worker_wait!r}")
        self.store = PartsStore(spec, out, fresh=fresh)
        self.spec = spec
        self.out = self.store.out
        self.parts = self.store.parts
        self.fresh = fresh
        self.worker_wait = float(worker_wait)
        self.computed: list[int] = []  # chunks computed by this run
        self.reused = 0  # chunks found on disk
        self.run_id = ""
        self.messages: list[tuple[int, str]] = []
        # arrays of the chunks this run computed, so that assembly need not read them back
        self._results: dict[int, dict[str, np.ndarray]] = {}

    # -- what is on disk ----------------------------------------------------------
    def manifest(self) -> dict[str, Any] | None:
        """See :meth:`PartsStore.manifest`."""
        return self.store.manifest()

    def log(self) -> list[dict[str, Any]]:
        """See :meth:`PartsStore.log`."""
        return self.store.log()

    def done_chunks(self) -> set[int]:
        """See :meth:`PartsStore.done_chunks`."""
        return self.store.done_chunks()

    def is_up_to_date(self) -> bool:
        """True if *out* already holds this spec's complete result (it is written
        whole or not at all, so its spec hash says so)."""
        return assembly.is_result_of(self.out, self.spec)

    def tidy(self, *, keep_parts: bool = False) -> None:
        """For an up-to-date *out*: finish removing the parts a run killed after its
        final write left (only the files it made, under the lock); a parts directory
        of another spec, or one in use, is left alone."""
        if keep_parts or not self.parts.is_dir():
            return
        try:
            self.store.open()
        except ConfigError:
            return
        self.store.remove()

    # -- running ----------------------------------------------------------------
    def _save(self, result: dict[str, Any]) -> None:
        k = int(result["chunk"])
        self._results[k] = self.store.save(result, self.run_id)
        self.computed.append(k)
        self.messages.extend(result["messages"])

    def _record_run(self, **entry: Any) -> None:
        self.store.record_run(self.run_id, **entry)

    def iter_run(self, client=None) -> Iterator[ChunkDone]:
        """Compute the missing chunks, yielding after each one is saved.

        Parameters
        ----------
        client : distributed.Client, optional
            Where to run the chunks; None computes them in this process,
            one after another.

        Yields
        ------
        ChunkDone
            After each chunk's file is on disk.

        Notes
        -----
        On an exception or interruption (KeyboardInterrupt) the chunks
        that have already finished are saved first, the chunks still
        running are recorded in the manifest as ``in_flight`` and
        cancelled, the lock is given up and the exception propagates.
        Running again with the same spec and *out* computes only the chunks
        not on disk. On completion the lock is kept for :meth:`assemble`.
        """
        self.store.open()
        try:
            done = self.done_chunks()
            self.reused = len(done)
            self.run_id = _now()
            todo = [k for k in range(self.spec.n_chunks) if k not in done]
            self._record_run(started=self.run_id, status="running",
                             scheduler=_scheduler_name(client), reused=len(done),
                             to_compute=len(todo))
            n_done = len(done)
            total = self.spec.n_chunks
            if client is None:
                for k in todo:
                    self._save(compute_chunk(self.spec, k))
                    n_done += 1
                    yield ChunkDone(k, self._size(k), n_done, total)
            else:
                for k in self._run_dask(client, todo):
                    n_done += 1
                    yield ChunkDone(k, self._size(k), n_done, total)
            self._record_run(status="complete", finished=_now(), computed=len(self.computed))
        except BaseException as exc:
            with contextlib.suppress(Exception):
                self._record_run(status="interrupted"
                                 if isinstance(exc, (KeyboardInterrupt, GeneratorExit))
                                 else "failed", finished=_now(), computed=len(self.computed),
                                 in_flight=sorted(getattr(self, "_in_flight", [])),
                                 error=f"{type(exc).__name__}: {exc}")
            self.store.release()
            raise

    # -- the result ---------------------------------------------------------------
    def dataset(self):
        """The result as an :class:`xarray.Dataset` (see
        :func:`~softbond.sweep.assembly.build_dataset`) from the chunks this
        run computed and the chunk files.

        Raises
        ------
        SolverError
            If a chunk is missing or its file does not belong to this spec.
        """
        spec = self.spec
        held = set(self._results)
        on_disk = self.done_chunks() if held != set(range(spec.n_chunks)) else set()
        missing = sorted(set(range(spec.n_chunks)) - held - on_disk)
        if missing:
            raise SolverError(f"{len(missing)} chunk(s) not computed yet (first: {missing[0]})")
        flat = assembly.flat_arrays(
            spec, lambda k: self._results[k] if k in held else self.store.load_chunk(k))
        return assembly.build_dataset(spec, flat, self.store.messages())

    def assemble(self, *, keep_parts: bool = False):
        """Write the netCDF file atomically from the chunks; return the Dataset.

        Masked values are written as ``_FillValue`` (``FILL_VALUE``), so the
        file holds no NaN; :func:`open_result` (or ``xarray.open_dataset``)
        reads them back as NaN. Then the parts directory's files are removed
        (:meth:`PartsStore.remove`: only those the sweep made) unless
        *keep_parts*, and only then is the lock given up. Without a
        preceding :meth:`iter_run` the lock is taken here.
        """
        if not self.store.locked:
            self.store.open()
        try:
            ds = self.dataset()
            assembly.write_netcdf(ds, self.out)
            self._results.clear()  # the dataset holds them now
            if not keep_parts:
                self.store.remove()
        finally:
            self.store.release()
        return ds

    def _size(self, k: int) -> int:
        a, b = self.spec.chunk_bounds(k)
        return b - a

    def _key(self, k: int) -> str:
        # unique per run, so that a resumed run never meets keys of an earlier one
        return f"softbond-sweep-{self.spec.hash[:12]}-{self._token}-{k:06d}"

    def _run_dask(self, client, todo: list[int]) -> Iterator[int]:
        import queue
        import uuid

        self._token = uuid.uuid4().hex[:8]
        self._in_flight: list[int] = []
        # one map: the chunks reach the scheduler as one graph update (a submit per chunk
        # costs the scheduler a message and a graph update each); in submission order,
        # which is the order the workers take them in
        futures = dict(zip(client.map(compute_chunk, [self.spec] * len(todo), todo,
                                      key=[self._key(k) for k in todo], pure=False),
                           todo, strict=True)) if todo else {}
        # each future reports itself when it is done (a callback, once), so that waiting
        # costs nothing per pending chunk: a wait() on all the pending ones after each
        # chunk is quadratic in the chunks (little at 16 chunks, much at 10 000)
        arrived: queue.SimpleQueue = queue.SimpleQueue()
        for fut in futures:
            fut.add_done_callback(arrived.put)
        # futures that reported without being done (a callback also fires when a worker
        # dies holding the result: status "lost") or whose result could not be fetched:
        # looked at again at each poll until they are done (recomputed elsewhere)
        watch: set = set()
        saved: set[int] = set()
        try:
            pending = set(futures)
            lost_since: float | None = None
            while pending:
                done = set(_drain(arrived, _POLL))
                done |= {f for f in watch if f.status in _DONE}
                progress = False
                for fut in sorted(done & pending, key=futures.__getitem__):
                    k = futures[fut]
                    if fut.status not in _DONE:
                        watch.add(fut)
                        continue
                    watch.discard(fut)
                    try:
                        result = self._result(fut, k)
                    except TimeoutError:  # its worker died holding it: rescheduled
                        watch.add(fut)
                        continue
                    self._save(result)
                    saved.add(k)
                    pending.discard(fut)
                    fut.release()
                    progress = True
                    yield k
                if progress or _has_workers(client):
                    lost_since = None
                    continue
                now = time.monotonic()
                lost_since = now if lost_since is None else lost_since
                if now - lost_since > self.worker_wait:
                    raise SolverError(
                        f"the dask cluster at {_scheduler_name(client)} has had no worker for "
                        f"{self.worker_wait:g} s; {len(saved) + self.reused} of "
                        f"{self.spec.n_chunks} chunks are kept in {self.parts}: run the same "
                        "command again when workers are back")
        except BaseException:
            # keep what has finished; note what was still running
            for fut, k in futures.items():
                if k not in saved and fut.status == "finished":
                    with contextlib.suppress(Exception):
                        self._save(fut.result(timeout=5))
                        saved.add(k)
            with contextlib.suppress(Exception):
                self._in_flight = self._running(client, futures.values(), saved)
            with contextlib.suppress(Exception):
                client.cancel([f for f, k in futures.items() if k not in saved])
            raise

    def _running(self, client, chunks, saved: set[int]) -> list[int]:
        """Chunks of this run that workers are executing now (not yet saved)."""
        keys = {self._key(k): k for k in chunks if k not in saved}
        try:
            per_worker = client.run(_executing_keys)
            running = {key for ks in per_worker.values() for key in ks}
        except Exception:  # fall back to what the scheduler has assigned
            running = {str(key) for ks in client.processing().values() for key in ks}
        return sorted(keys[r] for r in running if r in keys)

    def _result(self, fut, k: int) -> dict[str, Any]:
        """A finished chunk's result; TimeoutError if it must be computed again."""
        try:
            return fut.result(timeout=_GATHER_TIMEOUT)
        except (SoftbondError, TimeoutError):
            raise
        except Exception as exc:
            name = type(exc).__name__
            if name == "KilledWorker":
                raise SolverError(
                    f"chunk {k}: the workers running it died repeatedly ({exc}); finished "
                    "chunks are kept: run the same command again to resume") from None
            raise SolverError(f"chunk {k} failed on a worker: {name}: {exc}") from None

    def run(self, client=None, progress: Callable[[ChunkDone], None] | None = None):
        """Compute the missing chunks and assemble the result.

        Returns
        -------
        xarray.Dataset
            See :meth:`assemble`.
        """
        if not self.fresh and self.is_up_to_date():
            self.tidy()
            return assembly.open_result(self.out)
        for ev in self.iter_run(client):
            if progress is not None:
                progress(ev)
        return self.assemble()

#: the longest connection timeout accepted, s (an hour: beyond that a typo, not a wait)
MAX_CONNECT_TIMEOUT = 3600.0

#: seconds between checks for lost workers while no chunk finishes
_POLL = 1.0

#: seconds to fetch a finished chunk before treating it as lost with its worker
_GATHER_TIMEOUT = 2.0

#: statuses of a dask future that has an outcome (a result or an exception)
_DONE = ("finished", "error", "cancelled")


#: dask settings for the LocalCluster of :func:`open_client` (scheduler, nannies and
#: workers): on 2 cores its scheduler and workers share the cores with the chunks, so
#: what they do besides running chunks is taken from them. Off: the workers'
#: statistical profiler (it samples the running chunk's stack every 10 ms) and the disk
#: counters; less often: the event-loop health tick (20 ms) and the system and memory
#: monitors (0.5 s, 0.1 s). Measured on a LocalCluster of 2 left idle: the CPU of each
#: worker fell from about 19 to 2-3 ms per second of wall time, that of the client's
#: process (scheduler and client) from 21 to 6.
_LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.disk": False,
    "distributed.admin.tick.interval": "500ms",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "500ms",
}


def _drain(arrived, timeout: float) -> list:
    """What is in the queue *arrived*, waiting up to *timeout* s for the first item."""
    import queue

    try:
        items = [arrived.get(timeout=timeout)]
    except queue.Empty:
        return []
    while True:
        try:
            items.append(arrived.get_nowait())
        except queue.Empty:
            return items


def _has_workers(client) -> bool:
    """True if the client is connected and its scheduler has at least one worker."""
    try:
        if client.status != "running":
            return False
        return bool(client.scheduler_info().get("workers"))
    except Exception:  # a scheduler that does not answer has no usable workers
        return False


def _executing_keys(dask_worker) -> list[str]:
    """On a worker: keys of the tasks it is executing (for the interruption record)."""
    return [str(ts.key) for ts in dask_worker.state.executing]


@contextlib.contextmanager
def _sigint_ignored():
    """Ignore SIGINT, SIGTERM and SIGHUP while child processes are started.

    A terminal's Ctrl-C goes to the whole process group, and so may a batch
    scheduler's SIGTERM; worker processes that inherit the ignored signals
    leave them to the client, which saves the finished chunks and shuts the
    cluster down in order (main thread only: elsewhere nothing is changed).
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    names = ("SIGINT", "SIGTERM", "SIGHUP")
    sigs = [getattr(signal, n) for n in names if hasattr(signal, n)]
    old = {s: signal.signal(s, signal.SIG_IGN) for s in sigs}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def scheduler_address(scheduler: str) -> str:
    """A dask scheduler's address checked and normalised to ``PROTO://HOST:PORT``.

    Raises
    ------
    ConfigError
        If it is not ``tcp://HOST:PORT`` (or ``tls://``, or ``HOST:PORT``) with a
        port from 1 to 65535.
    """
    if "://" not in scheduler:
        scheduler = f"tcp://{scheduler}"
    proto, _, rest = scheduler.partition("://")
    host, _, port = rest.rpartition(":")
    if proto not in ("tcp", "tls") or not host or not port.isdigit():
        raise ConfigError(f"--scheduler: {scheduler!r} is not an address like "
                          "tcp://HOST:PORT")
    if len(port) > 5 or not 1 <= int(port) <= 65535:
        raise ConfigError(f"--scheduler: port {port} of {scheduler!r} is not a TCP port "
                          "(1 to 65535)")
    return scheduler


@contextlib.contextmanager
def open_client(scheduler: str | None = None, n_workers: int | None = None,
                *, timeout: float = 20.0):
    """A dask.distributed client: an existing cluster or a new LocalCluster.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler, ``tcp://HOST:PORT``. None starts a
        :class:`distributed.LocalCluster` on 127.0.0.1 with *n_workers*
        worker processes of one thread each (no dashboard), closed on exit.
        Processes, not threads: a relaxation point is mostly Python (panel
        fits, root finding, checks) that holds the GIL, so threads of one
        process would share one core. Its workers run :func:`warm_up`
        together before the client is handed out, and its scheduler and
        workers keep less bookkeeping (``_LOCAL_CLUSTER_CONFIG``).
    n_workers : int, optional
        Workers of the LocalCluster; default one per available core.
    timeout : float
        Seconds to wait when connecting, s.

    Raises
    ------
    ConfigError
        If the address is malformed or nothing answers there.
    """
    import logging

    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        scheduler = scheduler_address(scheduler)
        if not (isinstance(timeout, (int, float)) and 0 < timeout <= MAX_CONNECT_TIMEOUT):
            raise ParameterError(f"timeout must be in (0, {MAX_CONNECT_TIMEOUT:g}] seconds; "
                                 f"got {timeout!r}")
        try:
            client = Client(scheduler, timeout=f"{timeout}s")
        except Exception as exc:  # OSError, TimeoutError, or distributed's own on a bad host
            raise ConfigError(f"--scheduler: cannot connect to {scheduler}: {exc}") from None
        try:
            yield client
        finally:
            client.close()
        return
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
        else (os.cpu_count() or 1)
    if n_workers is None:
        n_workers = cores
    if not 1 <= n_workers <= 4 * cores:
        # each worker is a process of ~200 MB; beyond a few per core they only compete
        raise ParameterError(f"n_workers must be between 1 and {4 * cores} (4 per core on this "
                             f"machine) for a local cluster; got {n_workers!r} (use "
                             "--scheduler for a larger cluster)")
    # the worker processes inherit the ignored signals (Ctrl-C is for the client) and,
    # through their nannies, the lighter bookkeeping of _LOCAL_CLUSTER_CONFIG
    with _sigint_ignored(), dask.config.set(_LOCAL_CLUSTER_CONFIG):
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None,
                               silence_logs=logging.CRITICAL,
                               # its HTTP server (metrics) on a free port: the default
                               # 8787 warns whenever another cluster runs
                               scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    try:
        client = Client(cluster)
        try:
            with contextlib.suppress(Exception):  # an optimisation only
                client.run(warm_up)  # every worker at once, before the first chunk
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def run_sweep(spec: SweepSpec | str | os.PathLike[str], out: str | os.PathLike[str], *,
              client=None, fresh: bool = False, keep_parts: bool = False,
              progress: Callable[[ChunkDone], None] | None = None):
    """Run a sweep (resuming from ``<out>.parts/``) and write *out*.

    Parameters
    ----------
    spec : SweepSpec or path
        The spec, or a TOML file to load it from.
    out : path
        netCDF file to write.
    client : distributed.Client, optional
        None computes in this process (see :func:`open_client` for a cluster).
    fresh, keep_parts : bool
        See :class:`SweepRun` and :meth:`SweepRun.assemble`.
    progress : callable, optional
        Called with each :class:`ChunkDone`.

    Returns
    -------
    xarray.Dataset

    Examples
    --------
    The steady stress at V̂ = 0.5 on a 2 x 2 grid of u_s and t_wsw, computed
    in this process:

    >>> import pathlib, tempfile
    >>> from softbond.sweep import parse_spec, run_sweep
    >>> spec = parse_spec('preset = "base"\\n'
    ...                   '[grid]\\n'
    ...                   'u_s = { linear = [0.3, 0.6, 2] }\\n'
    ...                   't_wsw = { linear = [1.0, 2.0, 2] }\\n'
    ...                   '[quantities.steady]\\n'
    ...                   'V_hat = [0.5]\\n'
    ...                   'outputs = ["sigma_hat"]\\n')
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     ds = run_sweep(spec, pathlib.Path(tmp) / "steady.nc")
    ...     sigma = ds["steady_sigma_hat"].sel(V_hat=0.5).values.round(4)
    ...     ds.close()
    >>> sigma   # rows: u_s = 0.3, 0.6; columns: t_wsw = 1, 2
    array([[0.7727, 0.2763],
           [0.4452, 0.1996]])
    """
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    run = SweepRun(spec, out, fresh=fresh)
    if not fresh and run.is_up_to_date():
        run.tidy(keep_parts=keep_parts)
        return assembly.open_result(out)
    for ev in run.iter_run(client):
        if progress is not None:
            progress(ev)
    return run.assemble(keep_parts=keep_parts)
