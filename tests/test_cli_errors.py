"""Bad input and Ctrl-C through the installed ``softbond`` console script.

Every subcommand, given missing, malformed or out-of-range arguments or
files, exits 2 with one ``error:`` line naming the problem, no traceback,
and leaves its working directory exactly as it was (no output file, no
temporary file). A failing run never touches an existing output file, and
Ctrl-C (SIGINT) exits 130 with one line and no traceback, leaving every
output either complete or as it was before.

The cases here are the ones the per-command test files (test_cli_*.py) do
not already run.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from clitools import cpu_seconds, run_cli, start_cli, wait_for

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
PROTOCOL = "kappa = 1\n[[segment]]\nkind = 'hold'\nduration = 1\n"
SPEC = "[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n"
DATA = EXAMPLES / "relaxation_synthetic.csv"

IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
unreadable = pytest.mark.skipif(IS_ROOT, reason="root reads a chmod 000 file")
#: a directory in which nobody, not even root, can create a file
NO_WRITE = "/proc"
no_write = pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc")
LINUX_PROC = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


def _workspace(root: Path) -> None:
    """The files the cases name, relative to the working directory *root*."""
    (root / "p.toml").write_text(PROTOCOL)
    (root / "sw.toml").write_text(SPEC)
    shutil.copy(DATA, root / "data.csv")
    shutil.copy(EXAMPLES / "gelatin.toml", root / "gelatin.toml")
    (root / "bad.toml").write_text("kappa = [1.0,\n")  # not valid TOML
    (root / "bad.csv").write_text("t [s], sigma [kPa]\n0, 1.0\n1, 0.9 0.8\n")
    (root / "adir").mkdir()
    for name in ("locked.toml", "locked.csv"):
        shutil.copy(root / ("p.toml" if name.endswith("toml") else "data.csv"), root / name)
        os.chmod(root / name, 0)


def _snapshot(root: Path) -> dict[str, tuple[int, int, int]]:
    """Every file and directory under *root* with its mode, size and mtime."""
    out = {}
    for p in sorted(root.rglob("*")):
        st = p.lstat()
        out[str(p.relative_to(root))] = (st.st_mode, st.st_size, st.st_mtime_ns)
    return out


def _error_line(stderr: str) -> str:
    """The one 'softbond[ CMD]: error: ...' line of *stderr*."""
    lines = [ln for ln in stderr.splitlines() if re.match(r"softbond( \w+)?: error: ", ln)]
    assert len(lines) == 1, stderr
    return lines[0]


def _no_traceback(r) -> None:
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout, r.stderr


# -- the matrix -----------------------------------------------------------------
def P(*args, needle, marks=()):
    return pytest.param(list(args), needle, marks=marks, id=" ".join(args) or "(none)")


GELATIN = ("data.csv", "--preset", "gelatin-5pct", "--starts", "1")

CASES = [
    # the top level
    P(needle="a COMMAND is required"),
    P("nope", needle="invalid choice: 'nope'"),
    P("--bogus", needle="unrecognized arguments: --bogus"),
    # steady
    P("steady", "--v", needle="argument --v: expected at least one argument"),
    P("steady", "--v", "nan", needle="NaN is not allowed"),
    P("steady", "--v", "inf", needle="V_hat"),
    P("steady", "--v", "1", "--v-range", "1", "10", "5", needle="not allowed with argument"),
    P("steady", "--v-range", "1", "10", needle="--v-range: expected 3 arguments"),
    P("steady", "--v-range", "1", "10", "0", needle="N >= 2"),
    P("steady", "--v-range", "0", "10", "5", needle="0 < MIN < MAX"),
    P("steady", "--v-range", "1", "inf", "5", needle="0 < MIN < MAX"),
    P("steady", "--v-range", "nan", "10", "5", needle="0 < MIN < MAX"),
    P("steady", "--v-range", "1", "10", "2.5", needle="N must be an integer"),
    P("steady", "--v-range", "a", "10", "5", needle="MIN MAX N as numbers"),
    P("steady", "--v", "1", "--method", "exact", needle="argument --method: invalid choice"),
    P("steady", "--v", "1", "--u-w", "inf", needle="u_w"),
    P("steady", "--v", "1", "--lambda-ws", "0", needle="lambda_ws"),
    P("steady", "--v", "1", "--gamma-hat", "abc", needle="--gamma-hat: not a number"),
    P("steady", "--v", "1", "--bogus", needle="unrecognized arguments: --bogus"),
    P("steady", "--v", "1", "--params", "", needle="--params: empty file name"),
    P("steady", "--v", "1", "--params", "adir", needle="adir"),
    P("steady", "--v", "1", "--params", "bad.toml", needle="bad.toml: not valid TOML"),
    P("steady", "--v", "1", "--params", "locked.toml", needle="locked.toml", marks=unreadable),
    P("steady", "--v", "1", "--preset", "gelatin-5pct", "--sigma-star", "1 furlong",
      needle="--sigma-star: '1 furlong' is a length, not a stress"),
    P("steady", "--v", "1", "--sigma-star", "nan", "--v-star", "1", needle="--sigma-star"),
    P("steady", "--v", "1", "--sigma-star", "1 Pa", needle="V_star: missing"),
    P("steady", "--v", "1", "--out", "adir", needle="--out: 'adir' is a directory"),
    P("steady", "--v", "1", "--out", "", needle="--out: '' is a directory"),
    P("steady", "--v", "1", "--plot", "nodir/s.png", needle="--plot: directory 'nodir'"),
    P("steady", "--v", "1", "--out", f"{NO_WRITE}/s.csv",
      needle=f"{NO_WRITE}/s.csv: cannot write", marks=no_write),
    # relax
    P("relax", "--v0", "abc", needle="--v0 'abc'"),
    P("relax", "--v0", "nan", needle="V0_hat"),
    P("relax", "--v0", "0", needle="V0_hat"),
    P("relax", "--v0", "1 mm/s", needle="needs physical scales"),
    P("relax", "--v0", "1 kPa", "--preset", "gelatin-5pct",
      needle="--v0: '1 kPa' is a stress, not a velocity"),
    P("relax", "--v0", "5", "--t-end", "inf", needle="t_end"),
    P("relax", "--v0", "5", "--n", "-1", needle="--n: must be >= 1"),
    P("relax", "--v0", "5", "--n", "100000000000000", needle="<= 10000000"),
    P("relax", "--v0", "5", "--out", "nodir/r.csv", needle="--out: directory 'nodir'"),
    P("relax", "--v0", "5", "--plot", "adir", needle="--plot: 'adir' is a directory"),
    # simulate
    P("simulate", needle="required: PROTOCOL.toml"),
    P("simulate", "adir", needle="adir: cannot read protocol file"),
    P("simulate", "bad.toml", needle="bad.toml: not valid TOML"),
    P("simulate", "gelatin.toml", needle="gelatin.toml: description: unknown key"),
    P("simulate", "locked.toml", needle="locked.toml", marks=unreadable),
    P("simulate", "p.toml", "--dt", "nan", needle="--dt: NaN is not allowed"),
    P("simulate", "p.toml", "--dt", "inf", needle="dt (resolution, tau_w) must be finite"),
    P("simulate", "p.toml", "--dt", "1e-15", "--quiet", needle="age cells"),
    P("simulate", "p.toml", "--time", "t", needle="argument --time: invalid choice"),
    P("simulate", "p.toml", "extra", needle="unrecognized arguments: extra"),
    P("simulate", "p.toml", "--out", "adir", needle="--out: 'adir' is a directory"),
    P("simulate", "p.toml", "--plot", "nodir/s.png", needle="--plot: directory 'nodir'"),
    # fit
    P("fit", needle="required: DATA, --free"),
    P("fit", "data.csv", needle="required: --free"),
    P("fit", "missing.csv", "--free", "u_ws", needle="missing.csv: cannot read data file"),
    P("fit", "adir", "--free", "u_ws", needle="adir: cannot read data file: Is a directory"),
    P("fit", "locked.csv", "--free", "u_ws", needle="locked.csv", marks=unreadable),
    P("fit", "bad.csv", "--free", "u_ws", needle="bad.csv:3: "),
    P("fit", *GELATIN, "--free", "", needle="name at least one parameter"),
    P("fit", *GELATIN, "--free", "u_ws", "--seed", "-1", needle="--seed: must be >= 0"),
    P("fit", *GELATIN, "--free", "u_ws", "--corner", "c.png", needle="--corner needs --mcmc"),
    P("fit", *GELATIN, "--free", "u_ws", "--mcmc", "--corner", "c.gif",
      needle="--corner: 'c.gif' must end in"),
    P("fit", *GELATIN, "--free", "u_ws", "--bounds", "u_ws=5:1",
      needle="lower 5.0 must be < upper 1.0"),
    P("fit", *GELATIN, "--free", "u_ws", "--init", "u_ws=100", "--bounds", "u_ws=1:10",
      needle="initial u_ws = 100.0 is outside its bounds"),
    P("fit", *GELATIN, "--free", "u_ws", "--fix", "K_b=-3 kPa/m",
      needle="fixed K_b (block stiffness"),
    P("fit", *GELATIN, "--free", "u_ws", "--fix", "u_w=-1", needle="fixed value: u_w"),
    P("fit", *GELATIN, "--free", "u_ws", "--V0", "1 kPa", needle="V0: '1 kPa' is a stress"),
    P("fit", *GELATIN, "--free", "u_ws", "--V0", "1", "--V0", "2",
      needle="--V0: give one value for all relaxation files or one per file"),
    P("fit", *GELATIN, "--free", "u_ws", "--x-unit", "kPa", needle="not a time"),
    P("fit", *GELATIN, "--free", "u_ws", "--out", "adir", needle="--out: 'adir' is a directory"),
    P("fit", *GELATIN, "--free", "u_ws", "--params", "bad.toml", needle="bad.toml: not valid"),
    P("fit", "data.csv", "--free", "u_ws", "--preset", "gelatine", needle="unknown preset"),
    # figures
    P("figures", "--out", "p.toml", needle="'p.toml' exists and is not a directory"),
    P("figures", "--out", "nodir/figs", needle="parent directory 'nodir' does not exist"),
    P("figures", "--out", "", needle="--out: empty directory name"),
    P("figures", "--out", f"{NO_WRITE}/figs", needle="cannot create directory", marks=no_write),
    P("figures", "--n", "0", needle="--n: must be >= 1"),
    P("figures", "--gamma-hat", "inf", needle="gamma_hat"),
    P("figures", "extra", needle="unrecognized arguments: extra"),
    # presets
    P("presets", "--format", "xml", needle="argument --format: invalid choice"),
    P("presets", "base", "extra", needle="unrecognized arguments: extra"),
    P("presets", "--out", "adir", needle="--out: 'adir' is a directory"),
    P("presets", "--out", "nodir/p.txt", needle="--out: directory 'nodir'"),
    P("presets", "--out", f"{NO_WRITE}/p.txt", needle="cannot write", marks=no_write),
    # sweep
    P("sweep", needle="required: SPEC.toml, --out"),
    P("sweep", "sw.toml", needle="required: --out"),
    P("sweep", "adir", "--out", "o.nc", needle="adir: cannot read spec file"),
    P("sweep", "bad.toml", "--out", "o.nc", needle="bad.toml: not valid TOML"),
    P("sweep", "p.toml", "--out", "o.nc", needle="p.toml: kappa: unknown key"),
    P("sweep", "locked.toml", "--out", "o.nc", needle="locked.toml", marks=unreadable),
    P("sweep", "sw.toml", "--out", "adir", needle="--out: 'adir' is a directory"),
    P("sweep", "sw.toml", "--out", "nodir/o.nc", needle="--out: directory 'nodir'"),
    P("sweep", "sw.toml", "--out", "o.nc", "--timeout", "inf", "--scheduler",
      "tcp://127.0.0.1:9", needle="--timeout: must be finite and > 0"),
    P("sweep", "sw.toml", "--out", "o.nc", "--plot-at", "u_w", needle="expected DIM=VALUE"),
    P("sweep", "sw.toml", "--out", "o.nc", "--plot", "m.png", "--plot-x", "nope",
      needle="plot.x: 'nope' is not a dimension"),
]


@pytest.mark.parametrize("args, needle", CASES)
@pytest.mark.slow
def test_bad_invocation_exits_2_and_writes_nothing(tmp_path, args, needle):
    _workspace(tmp_path)
    before = _snapshot(tmp_path)
    r = run_cli(*args, cwd=tmp_path, timeout=120)
    assert r.returncode == 2, r.stderr
    _no_traceback(r)
    assert r.stdout == ""
    assert needle in _error_line(r.stderr), r.stderr
    assert _snapshot(tmp_path) == before  # no output, no temporary file, nothing touched


@pytest.mark.parametrize("command", ["steady", "relax", "fit", "simulate", "figures",
                                     "presets", "sweep"])
def test_help_exits_0(command):
    r = run_cli(command, "--help")
    assert r.returncode == 0 and r.stderr == ""
    assert r.stdout.startswith(f"usage: softbond {command} ")


# -- an existing output is never damaged -------------------------------------------
SENTINEL = b"earlier results, not to be damaged\n"


@pytest.mark.parametrize("args, outputs", [
    # failures during the computation, after the output paths were accepted
    (["simulate", "slow.toml", "--out", "o.csv", "--plot", "o.png"], ["o.csv", "o.png"]),
    # (sigma0 beyond the largest double)
    (["relax", "--v0", "1.7e308", "--gamma-hat", "5", "--out", "o.csv", "--plot", "o.png"],
     ["o.csv", "o.png"]),
    (["fit", *GELATIN, "--free", "u_ws", "--init", "u_ws=inf", "--out", "o.json", "--plot",
      "o.png"], ["o.json", "o.png"]),
    # bad input given after the output path
    (["steady", "--out", "o.csv", "--plot", "o.png", "--v", "1", "--u-ws", "-1"],
     ["o.csv", "o.png"]),
    (["presets", "--out", "o.toml", "--format", "toml", "nope"], ["o.toml"]),
    (["sweep", "bad.toml", "--out", "o.nc"], ["o.nc"]),
    (["figures", "--out", "figs", "--gamma-hat", "-1"], ["figs/fig1.png", "figs/report.md"]),
], ids=["simulate", "relax", "fit", "steady", "presets", "sweep", "figures"])
def test_failing_run_leaves_existing_output_untouched(tmp_path, args, outputs):
    _workspace(tmp_path)
    (tmp_path / "slow.toml").write_text(PROTOCOL + "[solver]\nmax_steps = 3\n")
    for name in outputs:
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_bytes(SENTINEL)
        os.chmod(tmp_path / name, 0o640)
    before = _snapshot(tmp_path)
    r = run_cli(*args, cwd=tmp_path, timeout=120)
    assert r.returncode == 2, r.stderr
    _no_traceback(r)
    _error_line(r.stderr)
    for name in outputs:
        assert (tmp_path / name).read_bytes() == SENTINEL
    assert _snapshot(tmp_path) == before


# -- Ctrl-C ------------------------------------------------------------------------


def _interrupt(proc: subprocess.Popen) -> tuple[str, str]:
    proc.send_signal(signal.SIGINT)
    try:
        return proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _assert_interrupted(proc, out: str, err: str) -> None:
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "Traceback" not in out, err
    assert err.splitlines()[-1] == "softbond: interrupted"


# steady over 2e6 velocities: ~1 s in the compiled kernel, then ~12 s formatting the
# CSV (about 15 s in all on two cores), so it is mid-computation for a long while
BIG_STEADY = ["steady", "--v-range", "1e-3", "1e3", "2000000", "--out", "o.csv"]


@LINUX_PROC
@pytest.mark.slow
def test_ctrl_c_mid_computation_keeps_the_old_output(tmp_path):
    old = tmp_path / "o.csv"
    old.write_bytes(SENTINEL)
    before = _snapshot(tmp_path)
    proc = start_cli(BIG_STEADY, tmp_path)
    # imports take ~0.5 s of CPU time: 2 s of it means the work is under way
    wait_for(proc, lambda: cpu_seconds(proc.pid) >= 2.0, "2 s of CPU time")
    out, err = _interrupt(proc)
    _assert_interrupted(proc, out, err)
    assert err == "softbond: interrupted\n"
    assert old.read_bytes() == SENTINEL
    assert _snapshot(tmp_path) == before  # no temporary file left beside it


@LINUX_PROC
def test_ctrl_c_during_import(tmp_path):
    """SIGINT while the package is still being imported (before main() runs)."""
    proc = start_cli(BIG_STEADY, tmp_path)

    def importing() -> bool:  # numpy's extension is mapped: the handler is installed
        return "_multiarray_umath" in Path(f"/proc/{proc.pid}/maps").read_text()

    wait_for(proc, importing, "numpy imported")
    out, err = _interrupt(proc)
    _assert_interrupted(proc, out, err)
    assert err == "softbond: interrupted\n" and out == ""
    assert list(tmp_path.iterdir()) == []


KERNEL_LOOP = """
import os, signal, sys, threading
import _softbond_cli
if sys.argv[1] == "guarded":
    _softbond_cli.install()
import numpy as np
import softbond as sb
v = np.logspace(-3, 3, 200_000)
sb.steady_state(v)  # compiled or loaded from numba's cache before the clock starts
threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT)).start()
try:
    for _ in range(300):  # ~0.1 s per call, nearly all of it in compiled code
        sb.steady_state(v)
except KeyboardInterrupt:
    print("KeyboardInterrupt")
"""


@pytest.mark.slow
def test_ctrl_c_inside_compiled_code_is_delivered_after_it():
    """A SIGINT during a numba kernel that returns arrays: without the CLI's
    handler the KeyboardInterrupt is raised inside numba's boxing callback
    and the process crashes or gets a SystemError; with it, a plain
    KeyboardInterrupt arrives once the kernel has returned."""
    r = subprocess.run([sys.executable, "-c", KERNEL_LOOP, "guarded"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "KeyboardInterrupt\n" and r.stderr == ""


def _complete(path: Path) -> bool:
    data = path.read_bytes()
    if path.suffix == ".png":
        return data.startswith(b"\x89PNG\r\n\x1a\n") and data.endswith(b"IEND\xaeB`\x82")
    text = data.decode()
    if path.suffix == ".csv":
        lines = text.splitlines()
        width = lines[0].count(",")
        return text.endswith("\n") and len(lines) > 10 and all(
            ln.count(",") == width for ln in lines)
    return text.endswith("\n") and "Fig 7" in text  # report.md


@LINUX_PROC
@pytest.mark.slow
def test_ctrl_c_while_figures_are_written(tmp_path):
    """Each output is either complete or as it was, and no temporary file is left."""
    out = tmp_path / "figs"
    out.mkdir()
    names = [f"fig{k}.{ext}" for k in range(1, 8) for ext in ("png", "csv")] + ["report.md"]
    for name in names:
        (out / name).write_bytes(SENTINEL)
    proc = start_cli(["figures", "--out", out, "--n", "100"], tmp_path)
    # the figures are computed in well under a second; writing them takes a few
    wait_for(proc, lambda: (out / "fig1.png").read_bytes() != SENTINEL, "fig1.png written")
    stdout, err = _interrupt(proc)
    _assert_interrupted(proc, stdout, err)
    assert sorted(p.name for p in out.iterdir()) == sorted(names)  # no temporary files
    new = [n for n in names if (out / n).read_bytes() != SENTINEL]
    assert all(_complete(out / n) for n in new), new
    assert "fig1.png" in new and "report.md" not in new  # interrupted between the two


@LINUX_PROC
def test_ctrl_c_before_figures_are_written_leaves_no_directory(tmp_path):
    out = tmp_path / "figs"
    proc = start_cli(["figures", "--out", out], tmp_path)
    wait_for(proc, out.exists, "the output directory made")
    stdout, err = _interrupt(proc)
    _assert_interrupted(proc, stdout, err)
    assert list(tmp_path.iterdir()) == []  # made at the start, removed while still empty


@pytest.mark.parametrize("cmd", [["relax", "--n", "60"], ["steady", "--v", "1", "2"]])
def test_a_stdout_gone_leaves_no_plot(tmp_path, cmd):
    """Found by fuzz/fuzz_cli.py (seed 41): with its stdout's reader gone, ``relax
    --plot plot.png`` was refused (broken pipe, exit 2) but had already saved the
    plot. The figures are now put in place only after the table is written."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "softbond", *cmd, "--plot", "plot.png"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # the reader goes before the table is written
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=300) == 2, err
    assert "broken pipe" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []
