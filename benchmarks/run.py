"""Benchmarks: ``python benchmarks/run.py [FILE ...] [-k TEXT]`` (``--help``).

Each ``benchmarks/bench_*.py`` defines ``CASES``, a list of
``Case(name, fn, reference=None, repeat=..., note=...)``; ``fn`` and
``reference`` are zero-argument callables doing comparable work. After one
warm-up of each, the runner times them *interleaved* in one process
(A B A B …), so that a change in the machine's load hits both alike, and
prints the median wall time of each, the median of the per-pair ratios
reference/softbond and their spread (lowest–highest pair). An optional
``info`` callable returns a string printed beside the case (an accuracy
figure, a count of evaluations). Timings are medians because the machines
are shared and noisy; nothing here is asserted. The load average is printed
first and last.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path


def timed(store: list[float], fn: Callable[[], object]) -> Callable[[], None]:
    """*fn*, wrapped to append its wall time to *store* (for a case's ``info``)."""
    def run() -> None:
        t0 = time.perf_counter()
        fn()
        store.append(time.perf_counter() - t0)
    return run


@dataclass
class Case:
    name: str
    fn: Callable[[], object]
    reference: Callable[[], object] | None = None
    reference_name: str = ""
    repeat: int = 7
    reference_repeat: int = 0  # 0: same as repeat (the number of A B pairs)
    note: str = ""
    info: Callable[[], str] | None = None
    warmup: bool = True  # False for slow cases whose JIT earlier cases warmed


def _timed(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _median_time(fn: Callable[[], object], repeat: int) -> float:
    """Median wall time of *repeat* calls after one warm-up (for info strings)."""
    fn()
    return statistics.median(_timed(fn) for _ in range(repeat))


def measure(case: Case) -> dict:
    """Time a case: pairs A B A B … (A = softbond, B = reference)."""
    if case.warmup:
        case.fn()  # warm-up (imports, JIT, caches)
    if case.reference is None:
        ts = [_timed(case.fn) for _ in range(case.repeat)]
        return {"t": statistics.median(ts)}
    if case.warmup:
        case.reference()
    pairs = case.reference_repeat or case.repeat
    ta, tb = [], []
    for _ in range(pairs):
        ta.append(_timed(case.fn))
        tb.append(_timed(case.reference))
    ratios = [b / a for a, b in zip(ta, tb, strict=True)]
    ta += [_timed(case.fn) for _ in range(case.repeat - pairs)]
    return {"t": statistics.median(ta), "tr": statistics.median(tb),
            "ratio": statistics.median(ratios), "lo": min(ratios), "hi": max(ratios),
            "pairs": pairs}


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(mod)
    return mod


def _load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def main(argv: list[str]) -> int:
    here = Path(__file__).parent
    files = sorted(here.glob("bench_*.py"))
    names = [f.stem.removeprefix("bench_") for f in files]
    ap = argparse.ArgumentParser(
        prog="benchmarks/run.py",
        description="Run softbond's benchmarks: each case against its reference, "
                    "interleaved in one process; prints medians and the ratio "
                    "reference/softbond with its spread over the pairs.")
    ap.add_argument("files", nargs="*", metavar="FILE",
                    help=f"benchmark files to run (default all): {', '.join(names)}")
    ap.add_argument("-k", metavar="TEXT", default="",
                    help="only cases whose name contains TEXT")
    ap.add_argument("--list", action="store_true", help="list the cases and exit")
    args = ap.parse_args(argv)
    unknown = sorted(set(args.files) - set(names))
    if unknown:
        ap.error(f"unknown benchmark file(s) {', '.join(unknown)}; choose from {', '.join(names)}")
    print(f"load average (1, 5, 15 min): {_load_average()}; {os.cpu_count()} CPUs")
    print(f"{'case':50s} {'softbond':>11s} {'reference':>11s} {'ratio':>7s} "
          f"{'spread':>13s}  reference / note")
    for f, name in zip(files, names, strict=True):
        if args.files and name not in args.files:
            continue
        for case in _load(f).CASES:
            if args.k and args.k not in case.name:
                continue
            if args.list:
                print(f"{name}: {case.name}")
                continue
            m = measure(case)
            ref = ratio = spread = ""
            if "tr" in m:
                ref = f"{m['tr'] * 1e3:9.1f}ms"
                ratio = f"{m['ratio']:6.2f}x"
                spread = f"{m['lo']:.2f}-{m['hi']:.2f}/{m['pairs']}"
            extra = case.info() if case.info else ""
            print(f"{case.name:50s} {m['t'] * 1e3:9.1f}ms {ref:>11s} {ratio:>7s} "
                  f"{spread:>13s}  {case.reference_name} {case.note} {extra}".rstrip(),
                  flush=True)
    print(f"load average at the end: {_load_average()}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
