"""Benchmarks: ``python benchmarks/run.py [NAME ...]``.

Each ``benchmarks/bench_*.py`` defines ``CASES``, a list of
``Case(name, fn, reference=None, repeat=..., note=...)``; ``fn`` and
``reference`` are zero-argument callables doing the same work, and the
runner prints the median wall time of each, over ``repeat`` runs after one
warm-up, with the ratio reference/softbond measured in the same run.
An optional ``info`` callable returns a string printed beside the case
(number of model evaluations, say). Timings are medians because the machines
are shared and noisy; nothing here is asserted.
"""

from __future__ import annotations

import importlib.util
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path


@dataclass
class Case:
    name: str
    fn: Callable[[], object]
    reference: Callable[[], object] | None = None
    reference_name: str = ""
    repeat: int = 7
    reference_repeat: int = 0  # 0: same as repeat
    note: str = ""
    info: Callable[[], str] | None = None


def _median_time(fn: Callable[[], object], repeat: int) -> float:
    fn()  # warm-up (imports, JIT, caches)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(mod)
    return mod


def main(argv: list[str]) -> int:
    import argparse

    here = Path(__file__).parent
    files = sorted(here.glob("bench_*.py"))
    names = [f.stem.removeprefix("bench_") for f in files]
    parser = argparse.ArgumentParser(
        prog="python benchmarks/run.py",
        description="Median wall times of softbond's benchmark cases, each with the ratio "
                    "against its reference measured in the same run (nothing is asserted).")
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help=f"benchmark files to run, without bench_ ({', '.join(names)}); "
                             "default all")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.names) - set(names))
    if unknown:
        parser.error(f"unknown benchmark(s): {', '.join(unknown)}; choose from "
                     f"{', '.join(names)}")
    wanted = set(args.names)
    print(f"{'case':44s} {'softbond':>11s} {'reference':>11s} {'ratio':>8s}  reference / note")
    for f in files:
        if wanted and f.stem.removeprefix("bench_") not in wanted:
            continue
        for case in _load(f).CASES:
            t = _median_time(case.fn, case.repeat)
            ref = ""
            ratio = ""
            if case.reference is not None:
                tr = _median_time(case.reference, case.reference_repeat or case.repeat)
                ref = f"{tr * 1e3:9.3f}ms"
                ratio = f"{tr / t:7.2f}x"
            extra = case.info() if case.info else ""
            print(f"{case.name:44s} {t * 1e3:9.3f}ms {ref:>11s} {ratio:>8s}  "
                  f"{case.reference_name} {case.note} {extra}".rstrip(), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
