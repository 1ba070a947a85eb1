"""Compare this tree's speed with another commit's, in the same run.

    python benchmarks/compare.py 9a714d9            # the commit before issue 14
    python benchmarks/compare.py HEAD~5 --pairs 7 -k relax

A worktree of REV is made in a temporary folder; one worker process per
version (``PYTHONPATH`` at its ``src``) runs the workloads below, which use
only the public API both versions share. The two are timed in interleaved
pairs (old, new, old, new, ...; each workload warmed up first) so that the
machine's load falls on both alike; the table gives the median wall time of
each, the median of the per-pair ratios new/old, their spread, and flags a
ratio above 1.10 (more than 10% slower).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: name -> (setup code, timed statement). Version differences are bridged in
#: the setup (e.g. a default that changed), so both versions do the same work.
WORKLOADS = {
    "special: e1_g1 on 1e6 points": (
        "import numpy as np, softbond as sb; x = np.geomspace(1e-3, 1e3, 10**6)",
        "sb.e1_g1(x)"),
    "steady_stress: 1e5 velocities": (
        "import numpy as np, softbond as sb; v = np.geomspace(1e-6, 1e4, 10**5); "
        "p = sb.StrongBondParams()",
        "sb.steady_stress(v, p)"),
    "steady_state: 200 velocities": (
        "import numpy as np, softbond as sb; v = np.geomspace(1e-3, 30, 200); "
        "p = sb.StrongBondParams()",
        "sb.steady_state(v, p)"),
    "relax: base set, 1000 points": (
        "import softbond as sb; p = sb.StrongBondParams()",
        "sb.relax(5.0, p)"),
    "relax: gelatin set, 1000 points": (
        "import softbond as sb; p = sb.preset('gelatin-5pct')",
        "sb.relax(5.0, p)"),
    "fit: 3 free, 300 points, 2 starts": (
        "import inspect, numpy as np, softbond as sb\n"
        "from softbond import RelaxationData\n"
        "from softbond.fitting import fit, model_stress\n"
        "P = sb.preset('gelatin-5pct')\n"
        "T = {**P.to_dict(), 'sigma_star': 1770.0, 'V_star': 2.43e-4, 'K_b': 230e3}\n"
        "t = np.concatenate([[0.0], np.geomspace(0.01, 300.0, 299)])\n"
        "c = model_stress('relaxation', t, T, 0.37e-3)\n"
        "rng = np.random.default_rng(0)\n"
        "D = [RelaxationData(t, c * (1 + 0.01 * rng.standard_normal(t.size)), 0.01 * c, "
        "V0=0.37e-3)]\n"
        "kw = {'profile': False} if 'profile' in inspect.signature(fit).parameters else {}\n"
        "F = ('sigma_star', 'V_star', 't_wsw')\n"
        "I = {'K_b': 230e3, 'sigma_star': 1500.0, 'V_star': 3e-4, 't_wsw': 2.5}",
        "fit(D, F, params=P, values=I, n_starts=2, **kw)"),
    "simulate: stop from V = 5, kappa = 1e-2, to kappa t = 10": (
        "import softbond as sb; p = sb.StrongBondParams()",
        "sb.simulate([sb.hold(1000.0)], p, kappa=1e-2, initial='steady', initial_V_hat=5.0)"),
    "slide_hold_slide: 3 holds, kappa = 1e-2": (
        "import softbond as sb; p = sb.StrongBondParams()",
        "sb.slide_hold_slide(1.0, [10.0, 100.0, 1000.0], p, kappa=1e-2)"),
}

_WORKER = r"""
import json, sys, time, warnings
warnings.simplefilter("ignore")
env = {}
for line in sys.stdin:
    msg = json.loads(line)
    if msg["op"] == "setup":
        env = {}
        exec(msg["setup"], env)
        exec(msg["stmt"], env)  # warm-up (numba compilation, caches)
        print(json.dumps({"ok": True}), flush=True)
    else:
        t0 = time.perf_counter()
        exec(msg["stmt"], env)
        print(json.dumps({"t": time.perf_counter() - t0}), flush=True)
"""


class Worker:
    def __init__(self, src: Path):
        env = dict(os.environ, PYTHONPATH=str(src), MPLBACKEND="Agg")
        self.p = subprocess.Popen([sys.executable, "-c", _WORKER], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, text=True, env=env)

    def ask(self, **msg) -> dict:
        self.p.stdin.write(json.dumps(msg) + "\n")
        self.p.stdin.flush()
        line = self.p.stdout.readline()
        if not line:
            raise RuntimeError("a benchmark worker died (see its traceback above)")
        return json.loads(line)

    def close(self) -> None:
        self.p.stdin.close()
        self.p.wait(timeout=30)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="benchmarks/compare.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("rev", help="the commit to compare with (e.g. 9a714d9)")
    ap.add_argument("--pairs", type=int, default=5, help="interleaved pairs per workload")
    ap.add_argument("-k", default="", metavar="TEXT", help="only workloads containing TEXT")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        old_tree = Path(tmp) / "old"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach",
                        str(old_tree), args.rev], check=True)
        try:
            old, new = Worker(old_tree / "src"), Worker(ROOT / "src")
            print(f"load average: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
                  f"old = {args.rev}, new = this tree")
            print(f"{'workload':58s} {'old':>9s} {'new':>9s} {'new/old':>8s} {'spread':>11s}")
            worst = 0.0
            for name, (setup, stmt) in WORKLOADS.items():
                if args.k not in name:
                    continue
                old.ask(op="setup", setup=setup, stmt=stmt)
                new.ask(op="setup", setup=setup, stmt=stmt)
                to, tn = [], []
                for _ in range(args.pairs):
                    to.append(old.ask(op="run", stmt=stmt)["t"])
                    tn.append(new.ask(op="run", stmt=stmt)["t"])
                ratios = sorted(b / a for a, b in zip(to, tn, strict=True))
                r = statistics.median(ratios)
                worst = max(worst, r)
                flag = "  SLOWER" if r > 1.10 else ""
                print(f"{name:58s} {statistics.median(to) * 1e3:7.1f}ms "
                      f"{statistics.median(tn) * 1e3:7.1f}ms {r:7.2f}x "
                      f"{ratios[0]:.2f}-{ratios[-1]:.2f}{flag}", flush=True)
            old.close()
            new.close()
            print(f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
                  f"worst ratio {worst:.2f}")
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(old_tree)], check=False)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
