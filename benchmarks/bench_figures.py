"""``softbond figures``, warm: this tree against a reference commit, in one run.

``python benchmarks/run.py figures`` times the whole command (a fresh
process, the paper's Figs 1-8 with their CSV files and report.md, default
options) for this tree and for the reference commit (``SOFTBOND_BENCH_REF``,
default 573118f, the tree before issue 28's speed-up), in interleaved pairs
A B A B after one warm-up run of each (so numba's caches of both are warm:
the warm time a user sees from the second run on). The reference tree is
``git archive``'d into a temporary folder; each run's ``PYTHONPATH`` is its
tree's ``src``. The info column gives each run's CPU time (user + system of
the process and its children) beside its wall time: the speed-up comes from
drawing each figure once and from running the full model's κ = 1e-4 stop
in a second process while the first draws Figs 1-7.

Measured 24 Dec 2026 on the shared 2-core machine at load 9-15 (so the
wall times are 4-8x an idle machine's): medians of 3 pairs 42.5 s against
57.3 s (ratio 1.36, 1.29-1.47), CPU 13.1 s against 18.5 s. One run at load 8:
4.7 s of CPU in the first process and 4.2 s in the second (where 573118f
spent 18.5 s in one), so an idle machine's warm run takes about 5-5.5 s
(573118f: about 15 s).
"""

from __future__ import annotations

import atexit
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from run import Case

ROOT = Path(__file__).resolve().parents[1]
REF = os.environ.get("SOFTBOND_BENCH_REF", "573118f")
_WORK = Path(tempfile.mkdtemp(prefix="bench-figures-"))
atexit.register(shutil.rmtree, _WORK, ignore_errors=True)
_cpu: dict[str, list[float]] = {"this tree": [], REF: []}


def _ref_tree() -> Path:
    tree = _WORK / "ref"
    if not tree.exists():
        tree.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", REF],
                                 capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    return tree


def _runner(tree_src: Path, label: str):
    def run() -> None:
        out = _WORK / f"out-{label.replace(' ', '-')}"
        shutil.rmtree(out, ignore_errors=True)
        env = dict(os.environ, PYTHONPATH=str(tree_src), MPLBACKEND="Agg")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        proc = subprocess.run([sys.executable, "-m", "softbond", "figures", "--out", str(out)],
                              capture_output=True, text=True, env=env, cwd=_WORK)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            raise RuntimeError(f"softbond figures ({label}) failed:\n{proc.stderr[-2000:]}")
        _cpu[label].append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    return run


def _info() -> str:
    import statistics

    return "CPU s (median): " + ", ".join(f"{k} {statistics.median(v):.1f}"
                                          for k, v in _cpu.items() if v)


def _reference():
    return _runner(_ref_tree() / "src", REF)()


CASES = [
    Case(f"softbond figures, warm (reference: {REF})", _runner(ROOT / "src", "this tree"),
         reference=_reference, reference_name=REF, repeat=3, info=_info,
         note="whole command in a fresh process, default options"),
]


if __name__ == "__main__":  # one pair, for a quick look
    for fn, name in ((CASES[0].fn, "this tree"), (_reference, REF)):
        fn()
        t0 = time.perf_counter()
        fn()
        print(f"{name}: {time.perf_counter() - t0:.2f} s")
