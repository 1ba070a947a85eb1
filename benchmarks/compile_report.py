"""What numba compiles on first use, and what the second run's CPU is made of.

``python benchmarks/compile_report.py [softbond arguments]`` (default
``relax --v0 5``, output to /dev/null) runs the command in this process on an
empty numba cache (a fresh ``NUMBA_CACHE_DIR``) and prints, for every
function numba compiled, its *exclusive* CPU time (its own typing, lowering,
LLVM optimisation and machine code, with the functions it called subtracted)
and the LLVM part of it, then the same command again in a fresh process on
the cache the first run wrote (``--warm``): CPU of the imports, of numba's
first dispatch (target initialisation and cache loading) and of the rest.
CPU time (``time.process_time``), not wall time: the machines are shared.
``python benchmarks/compile_report.py --depth K`` instead compiles the
closed-form steady law alone, then the law reached through K trivial
wrapper kernels (what a deep call graph costs). See benchmarks/README.md,
"First use".
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

DEFAULT = ["relax", "--v0", "5", "--out", os.devnull]


def _name(data) -> str:
    disp = (data or {}).get("dispatcher")
    fn = getattr(disp, "py_func", None)
    if fn is None:
        return str(disp)
    return f"{fn.__module__.removeprefix('softbond.')}.{fn.__qualname__.split('.<locals>')[0]}"


def _listeners():
    """(rows, register): rows gets (name, exclusive CPU, LLVM CPU, signature) per compile."""
    from numba.core import event

    stack: list[list] = []  # [name, start, CPU of nested compiles, LLVM CPU, signature]
    rows: list[tuple[str, float, float, str]] = []

    class Compile(event.Listener):
        def on_start(self, ev):
            stack.append([_name(ev.data), time.process_time(), 0.0, 0.0,
                          str((ev.data or {}).get("args"))])

        def on_end(self, ev):
            name, t0, nested, llvm, sig = stack.pop()
            total = time.process_time() - t0
            if stack:
                stack[-1][2] += total
            rows.append((name, total - nested, llvm, sig))

    class Llvm(event.Listener):
        depth, t0 = 0, 0.0

        def on_start(self, ev):
            if self.depth == 0:
                self.t0 = time.process_time()
            self.depth += 1

        def on_end(self, ev):
            self.depth -= 1
            if self.depth == 0 and stack:
                stack[-1][3] += time.process_time() - self.t0

    event.register("numba:compile", Compile())
    event.register("numba:llvm_lock", Llvm())
    return rows


def _run_cli(args: list[str]) -> tuple[float, float]:
    """(CPU of importing the CLI, CPU of running it)."""
    t0 = time.process_time()
    from softbond.cli import main

    t1 = time.process_time()
    main(args)
    return t1 - t0, time.process_time() - t1


def cold(args: list[str]) -> None:
    os.environ["NUMBA_CACHE_DIR"] = cache = tempfile.mkdtemp(prefix="softbond-numba-report-")
    t0 = time.process_time()
    rows = _listeners()  # imports numba
    t_numba = time.process_time() - t0
    t_imp, t_run = _run_cli(args)
    total = time.process_time()
    print(f"cold: softbond {' '.join(args)} (empty numba cache {cache})")
    print(f"{'exclusive':>9} {'LLVM':>6}  function")
    for name, excl, llvm, sig in sorted(rows, key=lambda r: -r[1]):
        print(f"{excl:9.3f} {llvm:6.3f}  {name} {sig[:70]}")
    ex = sum(r[1] for r in rows)
    print(f"{len(rows)} compiles ({len({r[0] for r in rows})} functions): {ex:.2f} s CPU, of which "
          f"LLVM {sum(r[2] for r in rows):.2f} s; process {total:.2f} s (numba import "
          f"{t_numba:.2f}, other imports {t_imp:.2f}, run {t_run:.2f})")
    sys.stdout.flush()
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    subprocess.run([sys.executable, __file__, "--warm", *args], env=env, check=True)


def warm(args: list[str]) -> None:
    from numba.core import event

    spent = [0.0, 0]

    class Lock(event.Listener):
        def on_start(self, ev):
            if spent[1] == 0:
                spent.append(time.process_time())
            spent[1] += 1

        def on_end(self, ev):
            spent[1] -= 1
            if spent[1] == 0:
                spent[0] += time.process_time() - spent.pop()

    t_numba = time.process_time()
    event.register("numba:compiler_lock", Lock())
    t_imp, t_run = _run_cli(args)
    total = time.process_time()
    print(f"warm: process {total:.2f} s CPU: imports {t_numba + t_imp:.2f} (numba "
          f"{t_numba:.2f}), numba's compiler lock (target set-up, loading the cache) "
          f"{spent[0]:.2f}, the rest of the run {t_run - spent[0]:.2f}")


def depth(k: int) -> None:
    """CPU to compile the steady law, and then the law under k wrapper levels."""
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="softbond-numba-report-")
    import numba

    numba.njit(lambda x: x + 1.0)(1.0)  # numba's target set-up, not counted below
    from softbond.steady._closed import _closed_scalar

    args = (2.0, -1.0, 3.0, 2.0, 0.69, 1.0, True, 0.5)
    t0 = time.process_time()
    _closed_scalar(*args)
    t1 = time.process_time()
    f = _closed_scalar
    for _ in range(k):
        def wrap(g):
            def w(v, a, b, c, d, e, fin, gg):
                return g(v, a, b, c, d, e, fin, gg)
            return numba.njit(nogil=True)(w)
        f = wrap(f)
    f(*args)
    print(f"steady law (_closed_scalar and what it calls): {t1 - t0:.3f} s CPU; "
          f"{k} wrapper levels above it: {time.process_time() - t1:.3f} s more")


if __name__ == "__main__":
    argv = sys.argv[1:]
    if argv[:1] == ["--depth"]:
        depth(int(argv[1]))
    elif argv[:1] == ["--warm"]:
        warm(argv[1:] or DEFAULT)
    else:
        cold(argv or DEFAULT)
