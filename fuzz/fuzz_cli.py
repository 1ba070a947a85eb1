"""Fuzz whole ``softbond`` commands: hypothesis-generated argument lists and files.

One contract from the command line to the last computation (issue 13):

> every input either **runs** (exit status 0, or 3 for a relaxation that
> ends early and says so) or is **refused** with exit status 2 and a line
> ``softbond: error: ...`` (``softbond CMD: error: ...`` from the argument
> parser) on stderr. Anything else is a bug: a traceback (any exception out
> of the CLI's ``main``), another exit status, a refusal without the error
> line, a Python warning other than softbond's own (``RuntimeWarning`` from
> numpy: a NaN or overflow on the way), an output file left behind by a
> refused command, or an input that takes longer than the deadline.

Commands are run in-process through :func:`softbond.cli.main` -- the function
the console script ``softbond`` calls after installing its Ctrl-C handler, so
the same code path -- in a fresh temporary directory holding the input files;
one input in ``--script-every`` (default 500) is also run through the real
console script in a subprocess, and its exit status and error line must match.

The inputs: a subcommand (steady, relax, fit, simulate, presets, figures;
``sweep`` belongs to the sweep harness), options drawn from the command's
own flags plus misspelled and foreign ones, values from good ranges, nasty
numbers (NaN, inf, 400-digit integers, 1e-320, ...), units and junk; files
(parameter files, protocol files, data files) from the reader fuzzer's
strategies (``fuzz_readers.py``); outputs that are an input, another output,
a symbolic or hard link to one, a directory or a missing directory.

Long work is bounded by the program's own guards, not by the harness:
``simulate`` runs with ``--max-hours 2e-4`` (0.72 s, estimated and then enforced), so the
cost estimate of issue 13 item 4 is what stops long protocols, and the
deadline checks that it does; relaxation grids and fits are kept small by
the strategies (``--n`` up to 300, ``--starts`` 1-2, MCMC rare and short).

Usage::

    python fuzz/fuzz_cli.py --examples 100000 --seed 1

See ``fuzz/README.md``.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as dt
import functools
import io
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import seed as hypothesis_seed
from hypothesis import strategies as st

import fuzz_readers as fr

__all__ = ["CliCase", "CliStats", "check_cli_case", "main", "run_cli"]

#: seconds one input may take before it counts as a hang (hypothesis deadline)
DEADLINE = 30.0
#: seconds after which a running input is interrupted
HARD_LIMIT = 60.0
#: statuses of a command that ran (3: a relaxation that ended early, said why)
RAN = (0, 3)
_FOREIGN_WARNING = re.compile(r"^.*:\d+: \w*Warning: .*$", re.MULTILINE)
_ERROR_LINE = re.compile(r"^softbond(?: [a-z-]+)?: error: \s*\S", re.MULTILINE)
#: files a command may remove: a sweep's own files in its parts directory (chunks,
#: manifest, log, lock; the directory itself) and the temporary file of a killed write
_MAY_GO = re.compile(r"^(?:out\.nc\.parts(?:/(?:chunk-\d{6}\.npz|manifest\.json|log\.jsonl|lock))?"
                     r"|\.out\.nc\.[0-9a-f]{8}\.tmp\.nc)$")
#: the words of a refusal by the run-time limit (simulate --max-hours), which
#: depends on the machine's speed: the console script's run may stop where the
#: in-process run finished, or at another time
_TIMED = "past the limit of"


@dataclass(frozen=True)
class CliCase:
    """One input: the argument list and the files written before the run."""

    argv: tuple[str, ...]
    files: tuple[tuple[str, bytes], ...] = ()
    links: tuple[tuple[str, str, str], ...] = ()  # (kind 'sym'|'hard', name, target)
    #: "" (both streams captured), or which standard stream is broken: "stdout-pipe"
    #: (a reader that went away: BrokenPipeError), "stdout-closed" (``>&-``: EBADF),
    #: "stderr-pipe"
    streams: str = ""

    def __repr__(self) -> str:
        tail = f", streams={self.streams!r}" if self.streams else ""
        return (f"CliCase(argv={self.argv!r}, files={self.files!r}, links={self.links!r}"
                f"{tail})")


@dataclass
class CliStats:
    """Outcome counts of a run."""

    total: int = 0
    statuses: Counter = field(default_factory=Counter)
    commands: Counter = field(default_factory=Counter)
    script_runs: int = 0
    #: console-script runs sent SIGINT at a random moment, and how many it ended (130)
    interrupted: int = 0
    ended_by_sigint: int = 0
    slowest: float = 0.0
    slowest_argv: tuple[str, ...] = ()
    seconds: float = 0.0
    #: (what broke, the input) of each failure, with --keep-going
    failures: list[tuple[str, str]] = field(default_factory=list)

    def line(self) -> str:
        st_ = ", ".join(f"exit {k}: {v}" for k, v in sorted(self.statuses.items()))
        cm = ", ".join(f"{k} {v}" for k, v in sorted(self.commands.items()))
        failed = f"; {len(self.failures)} FAILED" if self.failures else ""
        return (f"{self.total} inputs in {self.seconds:.0f} s ({st_}); by command: {cm}; "
                f"{self.script_runs} also through the console script, {self.interrupted} "
                f"sent SIGINT ({self.ended_by_sigint} ended by it); slowest "
                f"{self.slowest:.2f} s{failed}")


class CliFailure(Exception):
    """A command broke the contract."""


# ============================================================================ running
def _use_one_parser() -> None:
    """Build the argument parser once (about 20 ms a command otherwise).

    ``argparse`` keeps no state between ``parse_args`` calls, so reusing the
    parser runs the same code; the console-script sample (fresh processes)
    checks that the outcomes agree.
    """
    import softbond.cli as cli

    if not hasattr(cli.build_parser, "cache_info"):
        cli.build_parser = functools.cache(cli.build_parser)


class _BrokenStream(io.StringIO):
    """A standard stream whose reader has gone (a pipe) or that was closed (``>&-``,
    as the console script stands it in: :class:`_softbond_cli.ClosedStream`)."""

    def __init__(self, kind: str) -> None:
        super().__init__()
        self.kind = kind

    def write(self, text: str) -> int:
        if self.kind == "pipe":
            raise BrokenPipeError(32, "Broken pipe")
        import errno

        raise OSError(errno.EBADF, "standard output is closed: nowhere to write the result")


def _use_stopped_explorer() -> None:
    """``explore`` starts its server and stops it at once (it serves until Ctrl-C
    otherwise): everything up to the event loop runs, the port is bound and freed."""
    import softbond.explore._server as server_module

    if getattr(server_module.run, "fuzz_stub", False):
        return

    def run(server, *, show: bool) -> None:
        server.start()
        server.stop()

    run.fuzz_stub = True  # type: ignore[attr-defined]
    server_module.run = run


def _run_in_process(argv: list[str], hard_limit: float,
                    streams: str = "") -> tuple[int, str, str, list[str]]:
    from softbond.cli import main as cli_main

    _use_one_parser()
    if argv[:1] == ["explore"]:
        _use_stopped_explorer()

    out, err = io.StringIO(), io.StringIO()
    if streams == "stdout-pipe":
        out = _BrokenStream("pipe")
    elif streams == "stdout-closed":
        out = _BrokenStream("closed")
    elif streams == "stderr-pipe":
        err = _BrokenStream("pipe")
    caught: list[str] = []
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                with fr._time_limit(hard_limit):
                    status = cli_main(argv)
            except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
                status = exc.code if isinstance(exc.code, int) else 2
            except fr._Hang:
                raise CliFailure(f"no answer after {hard_limit} s (hang)") from None
            except BaseException as exc:  # the bug class: a traceback
                tb = "".join(traceback.format_exception(exc))
                raise CliFailure(f"traceback {type(exc).__name__}: {exc}\n{tb}") from exc
    from softbond.errors import SoftbondWarning

    for w in rec:  # the CLI shows softbond's warnings itself; others are foreign
        if not issubclass(w.category, SoftbondWarning):
            caught.append(f"{w.category.__name__}: {w.message} ({w.filename}:{w.lineno})")
    # the CLI's main shows warnings itself (softbond's as 'softbond: warning: ...',
    # others in Python's format, 'FILE:LINE: CATEGORY: message'), so look there too
    caught += _FOREIGN_WARNING.findall(err.getvalue())
    return status, out.getvalue(), err.getvalue(), caught


def _error_line(stderr: str) -> str | None:
    m = _ERROR_LINE.search(stderr)
    return stderr[m.start():].split("\n", 1)[0] if m else None


def _files_in(d: Path) -> set[str]:
    return {str(p.relative_to(d)) for p in d.rglob("*")}


def check_interrupted(case: CliCase, after: float, hard_limit: float = HARD_LIMIT) -> int:
    """Run *case* through the console script and send SIGINT *after* seconds.

    The command must end with its own outcome (it finished first: 0, 2 or 3) or
    with ``softbond: interrupted`` as its last line and status 130, no
    traceback (softbond's or a library's), and leave no temporary file. A
    signal during the interpreter's own start, before the console script's
    first line, ends it as SIGINT's default does (killed by the signal, which
    a shell reports as 130), with nothing on stderr: that is accepted too.

    Raises
    ------
    CliFailure
        Otherwise.
    """
    import signal

    exe = shutil.which("softbond") or str(Path(sys.executable).with_name("softbond"))
    e = Path(tempfile.mkdtemp(prefix="softbond-fuzz-sigint-"))
    try:
        _write_files(case, e)
        before = _files_in(e)
        env = dict(os.environ, MPLBACKEND="Agg")
        proc = subprocess.Popen([exe, *case.argv], cwd=e, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, errors="replace", env=env,
                                start_new_session=True)
        try:
            out, err = proc.communicate(timeout=after)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGINT)  # a terminal's Ctrl-C: the whole group
            try:
                out, err = proc.communicate(timeout=hard_limit)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.communicate()
                raise CliFailure(f"no end {hard_limit} s after SIGINT") from None
        temporaries = [f for f in _files_in(e) - before if ".tmp" in f]
    finally:
        shutil.rmtree(e, ignore_errors=True)
    text = out + err
    if _before_the_program(text):
        return 130  # the interpreter's own start, before the console script's first line
    if "Traceback (most recent call last)" in text or "emcee: Exception" in text:
        raise CliFailure(f"a traceback after SIGINT at {after:.2f} s:\n{text[-4000:]}")
    if proc.returncode == -signal.SIGINT and not err:
        return 130  # before the program's first line ran: the interpreter's own start
    if proc.returncode == 130:
        if err.rstrip("\n").rsplit("\n", 1)[-1] != "softbond: interrupted":
            raise CliFailure(f"exit 130 without 'softbond: interrupted' last: {err[-2000:]!r}")
    elif proc.returncode not in (*RAN, 2):
        raise CliFailure(f"SIGINT at {after:.2f} s: exit status {proc.returncode}\n"
                         f"stderr: {err[-2000:]}")
    if temporaries:
        raise CliFailure(f"SIGINT at {after:.2f} s left {temporaries}")
    return proc.returncode


def _before_the_program(text: str) -> bool:
    """True for the report of a SIGINT during the interpreter's start-up (its site
    import, or the launcher importing ``_softbond_cli``), before any line of the
    program ran and could install its handler: no frame of softbond's is in it."""
    if "_softbond_cli.py" in text or "/softbond/" in text:
        return False
    launcher = re.search(r'File "[^"]*/bin/softbond", line \d+, in <module>', text)
    return "init_import_site" in text or (
        launcher is not None and text.rstrip().endswith("KeyboardInterrupt"))


def check_cli_case(case: CliCase, stats: CliStats | None = None, *,
                   hard_limit: float = HARD_LIMIT, script: bool = False) -> int:
    """Run one input in a fresh directory; returns the exit status.

    Raises
    ------
    CliFailure
        On a traceback, a foreign warning, an exit status other than 0, 2, 3,
        an exit status 2 without a ``softbond: error:`` line, a refused
        command that left a file behind, or (with *script*) a console-script
        run that disagrees.
    """
    d = Path(tempfile.mkdtemp(prefix="softbond-fuzz-cli-"))
    old = os.getcwd()
    t0 = time.perf_counter()
    try:
        _write_files(case, d)
        before = _files_in(d)
        os.chdir(d)
        try:
            status, _out, err, foreign = _run_in_process(list(case.argv), hard_limit,
                                                         case.streams)
        finally:
            os.chdir(old)
        elapsed = time.perf_counter() - t0
        if foreign:
            raise CliFailure(f"foreign warning(s): {foreign[:3]}\nstderr: {err[-2000:]}")
        if "Traceback (most recent call last)" in err:
            raise CliFailure(f"a traceback on stderr:\n{err[-4000:]}")
        if status not in (*RAN, 2):
            raise CliFailure(f"exit status {status!r}\nstderr: {err[-2000:]}")
        line = _error_line(err)
        if status == 2 and line is None and case.streams != "stderr-pipe":
            raise CliFailure(f"exit status 2 without a 'softbond: error:' line: {err[-2000:]!r}")
        after = _files_in(d)
        if status == 2:
            left = after - before
            if left:
                raise CliFailure(f"a refused command left {sorted(left)} behind ({line})")
        gone = {f for f in before - after if not _MAY_GO.match(f)}
        if gone:
            raise CliFailure(f"the command deleted {sorted(gone)}, which it did not make "
                             f"(exit {status}; {line})")
        if script and not case.streams:
            _compare_with_script(case, d, status, line, hard_limit)
            if stats is not None:
                stats.script_runs += 1
    except CliFailure as exc:
        exc.case = case
        raise
    finally:
        os.chdir(old)
        shutil.rmtree(d, ignore_errors=True)
    if stats is not None:
        stats.total += 1
        stats.statuses[status] += 1
        stats.commands[case.argv[0] if case.argv else "(none)"] += 1
        if elapsed > stats.slowest:
            stats.slowest, stats.slowest_argv = elapsed, case.argv
    return status


def _write_files(case: CliCase, d: Path) -> None:
    """The case's files (in subdirectories as named) and links, in *d*."""
    for name, blob in case.files:
        (d / name).parent.mkdir(parents=True, exist_ok=True)
        (d / name).write_bytes(blob)
    for kind, name, target in case.links:
        with contextlib.suppress(OSError):
            (os.symlink if kind == "sym" else os.link)(d / target, d / name)


def _compare_with_script(case: CliCase, d: Path, status: int, line: str | None,
                         hard_limit: float) -> None:
    """Run the same input through the console script in a copy of the files."""
    if any("\x00" in a for a in case.argv):
        return  # no command line can carry a NUL byte (execve ends the string there)
    if case.argv[:1] == ("explore",) and status != 2:
        return  # the console script would serve until interrupted
    exe = shutil.which("softbond") or str(Path(sys.executable).with_name("softbond"))
    e = Path(tempfile.mkdtemp(prefix="softbond-fuzz-script-"))
    try:
        _write_files(case, e)
        r = subprocess.run([exe, *case.argv], cwd=e, capture_output=True, text=True,
                           timeout=hard_limit + 30, errors="replace")
    finally:
        shutil.rmtree(e, ignore_errors=True)
    if "Traceback (most recent call last)" in r.stderr:
        raise CliFailure(f"the console script printed a traceback:\n{r.stderr[-4000:]}")
    script_line = _error_line(r.stderr)
    if _TIMED in (script_line or "") or _TIMED in (line or ""):
        return  # a run held to --max-hours: where it stops depends on the machine's speed
    if r.returncode != status:
        raise CliFailure(f"the console script exited {r.returncode}, in-process {status}\n"
                         f"stderr: {r.stderr[-2000:]}")
    if status == 2 and _error_line(r.stderr) != line:
        raise CliFailure(f"error lines differ: script {_error_line(r.stderr)!r}, "
                         f"in-process {line!r}")


# ======================================================================= strategies
def _nasty() -> st.SearchStrategy[str]:
    return st.sampled_from([*fr.NASTY_NUMBER_TEXT, "1e-320", "-1e-320", "1e-300", "9" * 400,
                            "0.1", "1", "2", "5", "10", "-0.5"])


def _num(lo: float, hi: float, nasty_share: int = 3) -> st.SearchStrategy[str]:
    good = st.floats(lo, hi).map(lambda v: f"{v:.6g}")
    return st.one_of(*[good] * nasty_share, _nasty(), fr._line_text(8))


def _int(lo: int, hi: int) -> st.SearchStrategy[str]:
    return st.one_of(st.integers(lo, hi).map(str), st.integers(lo, hi).map(str),
                     st.sampled_from(["0", "-1", "1", "2", "2.5", "1e3", "9" * 400, "9" * 20,
                                      "", "x", "0x10", "1_0", "١٢"]))


def _param_flags() -> st.SearchStrategy[list[str]]:
    flag = st.sampled_from(["--u-w", "--u-ws", "--t-wsw", "--tau-ws", "--lambda-ws",
                            "--gamma-hat"])
    one = st.tuples(flag, _num(0.05, 10)).map(list)
    scale = st.tuples(st.sampled_from(["--sigma-star", "--v-star", "--k-b"]),
                      st.one_of(fr._quantity(), _num(1e-3, 1e6))).map(list)
    preset = st.tuples(st.just("--preset"), st.sampled_from(fr.PRESETS)).map(list)
    params = st.just(["--params", "params.toml"])
    pieces = st.lists(st.one_of(one, one, scale, preset, params), max_size=3)
    return pieces.map(lambda ps: [t for p in ps for t in p])


_OUT_NAMES = ["out.csv", "out.json", "plot.png", "plot.pdf", "x.svg", "params.toml",
              "protocol.toml", "data.csv", "link.csv", "hard.csv", "sub/out.csv",
              "missing/out.csv", "dir", ".", "", "out.txt", "plot.jpg", "data2.csv"]


def _out_flags(names: list[str], plot_share: int = 6) -> st.SearchStrategy[list[str]]:
    """--out / --plot style options, pointing anywhere (inputs, links, dirs ...)."""
    def build(draw_list):
        return [t for p in draw_list for t in p]
    opt = st.tuples(st.sampled_from(names), st.sampled_from(_OUT_NAMES)).map(list)
    return st.lists(opt, max_size=2).map(build)


def _garbage_tokens() -> st.SearchStrategy[list[str]]:
    tok = st.one_of(st.sampled_from(["--v", "--n", "--t-end", "--v0", "--out", "--plot",
                                     "--free", "--fix", "--dt", "--help", "-h", "--version",
                                     "--params", "--preset", "--quiet", "--", "-", "--v-rang",
                                     "--u_w", "--u-w=1", "--n=5", "steady", "relax"]),
                    _nasty(), fr._line_text(6))
    return st.lists(tok, max_size=6)


@functools.cache
def _toml_blob(target: str) -> st.SearchStrategy[bytes]:
    # built once: a strategy is validated when first drawn from
    return fr.TARGETS[target].strategy().map(lambda c: c.blob)


@st.composite
def _data_blob(draw, kind: str) -> bytes:
    """A data file: model-built or a mutated seed (the reader fuzzer's long
    files and random bytes are left to it: a fit of 20 000 rows is slow)."""
    _kind, text = draw(st.one_of(fr._data_model(), fr._mutated_data_seed()))
    return draw(fr._damage(fr._encode(text, draw), rate=20))


@st.composite
def _steady(draw) -> tuple[list[str], list[tuple[str, bytes]]]:
    argv = ["steady"]
    if draw(st.integers(0, 1)):
        argv += ["--v", *draw(st.lists(_num(0, 1e3), min_size=1, max_size=4))]
    else:
        argv += ["--v-range", draw(_num(1e-4, 1)), draw(_num(1, 1e4)), draw(_int(2, 200))]
    if draw(st.integers(0, 5)) == 0:
        argv += ["--method", draw(st.sampled_from(["closed", "quadrature", "exact", ""]))]
    argv += draw(_param_flags()) + draw(_out_flags(["--out", "--out", "--plot"]))
    return argv, []


@st.composite
def _relax(draw) -> tuple[list[str], list[tuple[str, bytes]]]:
    argv = ["relax"]
    if draw(st.integers(0, 4)):
        argv += ["--v0", draw(st.one_of(_num(0.01, 50), fr._quantity("velocity")))]
    if draw(st.integers(0, 2)):
        argv += ["--t-end", draw(_num(0.01, 200))]
    if draw(st.integers(0, 2)):
        argv += ["--n", draw(_int(2, 300))]
    else:
        argv += ["--n", "60"]
    argv += draw(_param_flags()) + draw(_out_flags(["--out", "--out", "--plot"]))
    return argv, []


@st.composite
def _simulate(draw) -> tuple[list[str], list[tuple[str, bytes]]]:
    argv = ["simulate", "protocol.toml", "--quiet"]
    if draw(st.integers(0, 9)):
        argv += ["--max-hours", "2e-4"]
    else:
        argv += ["--max-hours", draw(st.sampled_from(["0", "-1", "nan", "x", "1e-9", "2e-4"]))]
    if draw(st.integers(0, 3)) == 0:
        argv += ["--dt", draw(_num(0.005, 0.5))]
    if draw(st.integers(0, 4)) == 0:
        argv.append("--validity")
    if draw(st.integers(0, 5)) == 0:
        argv += ["--snapshot-times", *draw(st.lists(_num(0, 50), min_size=1, max_size=3))]
        if draw(st.booleans()):
            argv += ["--snapshots", draw(st.sampled_from(_OUT_NAMES))]
    argv += draw(_out_flags(["--out", "--out", "--plot", "--snapshot-plot"]))
    return argv, [("protocol.toml", draw(_toml_blob("protocol")))]


@st.composite
def _fit(draw) -> tuple[list[str], list[tuple[str, bytes]]]:
    argv = ["fit", draw(st.sampled_from(["data.csv", "data.csv", "steady:data.csv",
                                         "relaxation:data.csv", "missing.csv"]))]
    files = [("data.csv", draw(_data_blob("relaxation")))]
    if draw(st.integers(0, 3)) == 0:
        argv.append("data2.csv")
        files.append(("data2.csv", draw(_data_blob("steady"))))
    if draw(st.integers(0, 3)) == 0:
        argv += ["--kind", draw(st.sampled_from(["steady", "relaxation", "x"]))]
    free = draw(st.lists(st.sampled_from(["u_ws", "t_wsw", "sigma_star", "V_star", "t_star",
                                          "K_b", "u_w", "gamma_hat", "bogus", ""]),
                         min_size=1, max_size=2))
    argv += ["--free", ",".join(free)]
    for flag in ("--fix", "--init", "--bounds"):
        if draw(st.integers(0, 4)) == 0:
            name = draw(st.sampled_from(["u_ws", "t_wsw", "sigma_star", "K_b", "V_star", "x"]))
            val = draw(st.one_of(_num(0.1, 1e4), fr._quantity())) if flag != "--bounds" else \
                f"{draw(_num(0.1, 2))}:{draw(_num(2, 100))}"
            argv += [flag, f"{name}={val}"]
    if draw(st.integers(0, 2)) == 0:
        argv += ["--V0", draw(fr._quantity("velocity"))]
    argv += ["--starts", draw(st.sampled_from(["1", "1", "2", "0", "x"]))]
    if draw(st.integers(0, 30)) == 0:
        argv += ["--mcmc", "--steps", "20", "--walkers", "8", "--no-progress"]
    if draw(st.integers(0, 3)) == 0:
        argv += ["--preset", draw(st.sampled_from(["gelatin-5pct", "base", "nope"]))]
    argv += draw(_out_flags(["--out", "--out", "--plot", "--corner"]))
    return argv, files


@st.composite
def _presets(draw) -> tuple[list[str], list[tuple[str, bytes]]]:
    argv = ["presets"]
    if draw(st.booleans()):
        argv.append(draw(st.sampled_from(fr.PRESETS)))
    if draw(st.booleans()):
        argv += ["--format", draw(st.sampled_from(["text", "json", "toml", "yaml"]))]
    return argv + draw(_out_flags(["--out"])), []


@st.composite
def _figures(draw) -> tuple[list[str], list[tuple[str, bytes]]]:
    # refused variants only (a full run takes minutes): a bad --n, --gamma-hat or --out
    bad = draw(st.sampled_from(["n", "gamma", "out"]))
    if bad == "n":
        return ["figures", "--n", draw(st.sampled_from(["0", "-1", "x", "9" * 400, "2.5"]))], []
    if bad == "gamma":
        return ["figures", "--gamma-hat", draw(st.sampled_from(["nan", "-1", "x", "inf",
                                                                "-inf", "1e999"]))], []
    return ["figures", "--out", draw(st.sampled_from(["data.csv", "missing/x", "", " "]))], \
        [("data.csv", b"t,sigma\n0,1\n")]


@st.composite
def _design(draw) -> tuple[list[str], list[tuple[str, bytes]]]:
    free = draw(st.lists(st.sampled_from(["sigma_star", "u_ws", "t_wsw", "V_star", "tau_ws",
                                          "K_b", "u_w", "gamma_hat", "bogus", ""]),
                         min_size=1, max_size=3))
    argv = ["design", "--free", ",".join(free)]
    if draw(st.integers(0, 5)):
        argv += ["--preset", draw(st.sampled_from(["gelatin-5pct"] * 4 + ["base", "nope"]))]
    for _ in range(draw(st.integers(0, 2))):
        argv += ["--relaxation", draw(st.one_of(fr._quantity("velocity"),
                                                st.sampled_from(["0.37 mm/s", "1e300 m/s",
                                                                 "1e-300 m/s", "0 m/s"])))]
    if draw(st.integers(0, 3)) == 0:
        argv += ["--steady", f"{draw(_num(1e-6, 1e-3))}:{draw(_num(1e-3, 1))}"]
    if draw(st.integers(0, 2)) == 0:
        argv += ["--points", draw(_int(2, 200))]
    else:
        argv += ["--points", "40"]
    for flag, strategy in (("--t-end", fr._quantity("time")),
                           ("--noise", fr._quantity("stress")),
                           ("--rel-noise", _num(0, 1))):
        if draw(st.integers(0, 4)) == 0:
            argv += [flag, draw(strategy)]
    if draw(st.integers(0, 4)) == 0:
        name = draw(st.sampled_from(["sigma_star", "u_ws", "V_star", "t_wsw", "x"]))
        argv += ["--set", f"{name}={draw(st.one_of(_num(0.1, 1e4), fr._quantity()))}"]
    files = []
    if draw(st.integers(0, 5)) == 0:
        argv += ["--data", draw(st.sampled_from(["data.csv", "steady:data.csv", "missing"]))]
        files.append(("data.csv", draw(_data_blob("relaxation"))))
    if draw(st.integers(0, 15)):
        argv.append("--no-profile")  # (profiles fit the noise-free data: seconds)
    argv += draw(_param_flags()) + draw(_out_flags(["--out"]))
    return argv, files


@st.composite
def _stability(draw) -> tuple[list[str], list[tuple[str, bytes]]]:
    argv = ["stability"]
    if draw(st.integers(0, 1)):
        argv += ["--v", *draw(st.lists(_num(0, 1e3), min_size=1, max_size=4))]
    else:
        argv += ["--v-range", draw(_num(1e-4, 1)), draw(_num(1, 1e4)), draw(_int(2, 60))]
    if draw(st.integers(0, 2)) == 0:
        argv += ["--kappa", draw(_num(1e-4, 1))]
    argv += draw(_param_flags()) + draw(_out_flags(["--out", "--out", "--plot"]))
    return argv, []


@st.composite
def _rate_state(draw) -> tuple[list[str], list[tuple[str, bytes]]]:
    # velocity steps (or slide-hold-slide healing) of the full model, fitted by the
    # rate-and-state laws: kept to a few short steps and no profiles, mostly
    argv = ["rate-state", "--quiet"]
    healing = draw(st.integers(0, 5)) == 0
    if healing:
        argv += ["--healing", *draw(st.lists(_num(1e-3, 1), min_size=1, max_size=2)),
                 "--holds", *draw(st.lists(_num(1, 100), min_size=1, max_size=2)),
                 "--no-threshold"]
    elif draw(st.integers(0, 7)):
        argv += ["--kappa", draw(_num(1e-3, 1))]
    if draw(st.integers(0, 2)):
        argv += ["--steps", *draw(st.lists(_num(0.1, 10), min_size=1, max_size=2))]
    argv += ["--duration", draw(st.one_of(_num(1, 20), _num(1, 20), _nasty()))]
    if draw(st.integers(0, 3)) == 0:
        argv += ["--V-hat", draw(_num(0.05, 20))]
    if draw(st.integers(0, 3)) == 0:
        argv += ["--laws", draw(st.sampled_from(["aging", "slip", "both", ""]))]
    if draw(st.integers(0, 5)) == 0:
        argv += ["--kappa-c", draw(_num(1e-3, 1))]
    if draw(st.integers(0, 8)) == 0:
        argv.append("--joint")
    if draw(st.integers(0, 15)):
        argv.append("--no-profiles")
    argv += draw(_param_flags()) + draw(_out_flags(["--out", "--out", "--plot"]))
    return argv, []


@st.composite
def _explore(draw) -> tuple[list[str], list[tuple[str, bytes]]]:
    # the server is built, started on a free port and stopped (_use_stopped_explorer)
    argv = ["explore", "--no-browser"]
    if draw(st.integers(0, 3)):
        argv += ["--host", draw(st.sampled_from(["127.0.0.1", "localhost", "::1", "0.0.0.0",
                                                 "10.1.2.3", "", " ", "local host",
                                                 "127.0.0.2", "[::1]", "x" * 300]))]
    argv += ["--port", draw(st.sampled_from(["0"] * 6 + ["-1", "65536", "x", "1e3", "", "9" * 30]))]
    if draw(st.integers(0, 4)) == 0:
        argv.append("--allow-remote")
    if draw(st.integers(0, 2)) == 0:
        argv += ["--preset", draw(st.sampled_from(fr.PRESETS))]
    return argv, []


#: tiny sweeps that compute in a fraction of a second (``--workers 0``: in-process)
_TINY_SPECS = [
    b"""preset = "base"
[grid]
lambda_ws = [1.0, 2.0]
tau_ws = { log = [0.1, 1.0, 3] }
[quantities.steady]
V_hat = [0.5, 5.0]
outputs = ["sigma_hat", "bonds"]
""",
    b"""preset = "base"
[sweep]
chunk_size = 2
[grid]
V0 = { log = [0.5, 8.0, 3] }
[quantities.relaxation]
times = [1.0]
fractions = [0.5]
""",
]


@st.composite
def _sweep(draw) -> tuple[list[str], list[tuple[str, bytes]]]:
    """A sweep: a tiny spec computed in this process, or any spec from the reader
    harness with an unreachable scheduler (all the checks before the run: the spec,
    the cost guard, the files, the plot options)."""
    tiny = draw(st.integers(0, 2)) == 0
    blob = draw(st.sampled_from(_TINY_SPECS)) if tiny else draw(_toml_blob("sweep"))
    where = draw(st.sampled_from(["spec.toml"] * 6 + ["out.nc.parts/spec.toml",
                                                      "sub/spec.toml"]))
    out = draw(st.sampled_from(["out.nc"] * 6 + ["spec.toml", "sub/out.nc", "missing/out.nc",
                                                 "out.nc.parts/x.nc", "dir", "", "sub"]))
    argv = ["sweep", where, "--out", out, "--quiet"]
    argv += ["--workers", "0"] if tiny else ["--scheduler", "tcp://127.0.0.1:1", "--timeout",
                                             "0.01"]
    files = [(where, blob)]
    if draw(st.integers(0, 3)) == 0:
        argv.append(draw(st.sampled_from(["--fresh", "--keep-parts", "--allow-long"])))
    if draw(st.integers(0, 3)) == 0:
        argv += ["--plot", draw(st.sampled_from(["plot.png", "spec.toml", "out.nc", "x.jpg"]))]
        for flag in ("--plot-var", "--plot-x", "--plot-y"):
            if draw(st.integers(0, 2)) == 0:
                argv += [flag, draw(st.sampled_from(["sigma_hat", "tau_ws", "lambda_ws", "V0",
                                                     "V_hat", "c", "x", ""]))]
        if draw(st.integers(0, 3)) == 0:
            argv += ["--plot-at", draw(st.sampled_from(["V_hat=5", "V_hat", "x=1", "=",
                                                        "tau_ws=nan"]))]
    if draw(st.integers(0, 6)) == 0:  # leftovers of an earlier run
        files.append(("out.nc.parts/chunk-000000.npz", draw(st.binary(max_size=64))))
        files.append(("out.nc.parts/manifest.json", draw(st.sampled_from(
            [b"{}", b"", b'{"spec_hash": "x", "chunks": {}, "runs": []}', b"\xff"]))))
    if draw(st.integers(0, 8)) == 0:
        files.append(("out.nc", b"CDF\x02 not a netCDF file"))
    if draw(st.integers(0, 8)) == 0:
        files.append((".out.nc.1234abcd.tmp.nc", b"a temporary file of a killed run"))
    if draw(st.integers(0, 8)) == 0:
        files.append(("dir/keep", b"x"))
    return argv, files


@st.composite
def cli_cases(draw) -> CliCase:
    """A whole command: subcommand, options, files and links among them."""
    which = draw(st.sampled_from(["steady"] * 6 + ["relax"] * 5 + ["simulate"] * 4
                                 + ["fit"] * 2 + ["presets"] * 2 + ["design"] * 2
                                 + ["sweep"] * 2 + ["stability", "rate-state", "explore",
                                                    "figures", "garbage", "garbage"]))
    if which == "garbage":
        # (not figures: with no argument it computes the paper's figures, minutes of work)
        argv = [draw(st.sampled_from(["steady", "relax", "fit", "simulate", "presets",
                                      "design", "sweep", "explore", "rate-state", "stability",
                                      "nope", "", "--help"]))]
        if argv[0] == "explore":
            argv += ["--port", "0", "--no-browser"]
        argv += draw(_garbage_tokens())
        files: list[tuple[str, bytes]] = []
    else:
        argv, files = draw({"steady": _steady(), "relax": _relax(), "simulate": _simulate(),
                            "fit": _fit(), "presets": _presets(), "design": _design(),
                            "sweep": _sweep(), "explore": _explore(),
                            "rate-state": _rate_state(), "stability": _stability(),
                            "figures": _figures()}[which])
    if "params.toml" in argv:
        files.append(("params.toml", draw(_toml_blob("config"))))
    links = []
    if draw(st.integers(0, 3)) == 0:
        target = draw(st.sampled_from([n for n, _ in files] or ["data.csv"]))
        links.append((draw(st.sampled_from(["sym", "hard"])),
                      draw(st.sampled_from(["link.csv", "hard.csv"])), target))
    if draw(st.integers(0, 5)) == 0:
        files.append(("out.csv", b"old output\n"))  # an existing output to replace
    streams = draw(st.sampled_from([""] * 24 + ["stdout-pipe", "stdout-closed",
                                                "stderr-pipe"]))
    return CliCase(tuple(argv), tuple(files), tuple(links), streams)


# ========================================================================== the run
def _warm_up() -> None:
    """Import the CLI and compile the kernels outside the deadline."""
    for argv in (["steady", "--v", "1"], ["relax", "--v0", "5", "--n", "20"],
                 ["presets"], ["steady", "--v", "1", "--plot", "plot.png"],
                 ["relax", "--v0", "5", "--n", "20", "--plot", "plot.pdf"],
                 ["steady", "--v", "1", "--plot", "x.svg"]):
        with contextlib.suppress(CliFailure):
            check_cli_case(CliCase(tuple(argv)))
    proto = (fr.EXAMPLES / "slide-hold-slide.toml").read_bytes()
    with contextlib.suppress(CliFailure):
        check_cli_case(CliCase(("simulate", "protocol.toml", "--quiet"),
                               (("protocol.toml", proto),)))


def run_cli(examples: int, *, seed: int | None = None, deadline: float | None = DEADLINE,
            hard_limit: float = HARD_LIMIT, script_every: int = 500,
            interrupt_every: int = 0, stats: CliStats | None = None,
            keep_going: bool = False) -> CliStats:
    """Fuzz the command line with *examples* hypothesis examples.

    Raises
    ------
    CliFailure
        On the first input that breaks the contract (after shrinking), unless
        *keep_going*: then every failure is recorded in ``stats.failures``
        (not shrunk; the deadline checked by this harness, not hypothesis).
    """
    _warm_up()
    stats = stats or CliStats()
    # counted over the whole run (stats), not per batch: a batch smaller than
    # script_every would otherwise never reach it
    counter = [stats.total]

    @settings(max_examples=examples, database=None, report_multiple_bugs=False,
              deadline=None if deadline is None or keep_going
              else dt.timedelta(seconds=deadline),
              suppress_health_check=list(HealthCheck), derandomize=False,
              phases=[Phase.explicit, Phase.generate, Phase.shrink], print_blob=True)
    @given(case=cli_cases(), after=st.floats(0.0, 4.0))
    def fuzz(case: CliCase, after: float) -> None:
        counter[0] += 1
        script = script_every > 0 and counter[0] % script_every == 0
        sigint = interrupt_every > 0 and counter[0] % interrupt_every == interrupt_every // 2
        if not keep_going:
            check_cli_case(case, stats, hard_limit=hard_limit, script=script)
            if sigint and not case.streams:
                _count_sigint(stats, check_interrupted(case, after, hard_limit))
            return
        def record(what: str) -> None:  # unshrunk, said at once; the run goes on
            stats.failures.append((what, repr(case)))
            print(f"FAILED: {what}\n  {case!r}", file=sys.stderr, flush=True)

        t0 = time.perf_counter()
        try:
            check_cli_case(case, stats, hard_limit=hard_limit, script=script)
        except CliFailure as exc:
            stats.total += 1
            record(str(exc).split("\n", 1)[0][:300])
            return
        if sigint and not case.streams:
            try:
                _count_sigint(stats, check_interrupted(case, after, hard_limit))
            except CliFailure as exc:
                record(f"SIGINT: {str(exc)[:300]}")
        if deadline is not None and time.perf_counter() - t0 > deadline:
            record(f"past the {deadline:g} s deadline")

    if seed is not None:
        fuzz = hypothesis_seed(seed)(fuzz)
    t0 = time.perf_counter()
    try:
        fuzz()
    finally:
        stats.seconds = time.perf_counter() - t0
    return stats


def _count_sigint(stats: CliStats, status: int) -> None:
    stats.interrupted += 1
    stats.ended_by_sigint += status == 130


def main(argv: list[str] | None = None) -> int:
    """Command line: ``fuzz_cli.py --examples N [--seed S]``."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--examples", type=int, default=1000, metavar="N")
    ap.add_argument("--seed", type=int, default=None, metavar="S")
    ap.add_argument("--deadline", type=float, default=DEADLINE, metavar="SECONDS")
    ap.add_argument("--script-every", type=int, default=500, metavar="K",
                    help="run every K-th input through the console script too (0: never)")
    ap.add_argument("--interrupt-every", type=int, default=500, metavar="K",
                    help="run every K-th input through the console script again, sent "
                         "SIGINT at a random moment in its first 4 s (0: never)")
    ap.add_argument("--batch", type=int, default=5000, metavar="B",
                    help="hypothesis examples per batch (a progress line after each)")
    ap.add_argument("--keep-going", action="store_true",
                    help="record every failure (unshrunk) and go on; list them at the end")
    args = ap.parse_args(argv)
    print(f"softbond command fuzzing: {args.examples} examples, seed {args.seed}", flush=True)
    stats = CliStats()
    t0 = time.perf_counter()
    done, batch_no = 0, 0
    while done < args.examples:
        n = min(args.batch, args.examples - done)
        seed = None if args.seed is None else args.seed * 100_003 + batch_no
        try:
            run_cli(n, seed=seed, deadline=args.deadline, script_every=args.script_every,
                    interrupt_every=args.interrupt_every, stats=stats,
                    keep_going=args.keep_going)
        except Exception as exc:  # CliFailure, or hypothesis' DeadlineExceeded / Flaky
            print(f"\nFAILED after {stats.total} inputs: {type(exc).__name__}: {exc}",
                  file=sys.stderr)
            traceback.print_exception(exc, file=sys.stderr)
            case = getattr(exc, "case", None)
            if case is not None:
                print(f"\nReproducer: {case!r}", file=sys.stderr)
            return 1
        done += n
        batch_no += 1
        stats.seconds = time.perf_counter() - t0
        print(f"[{time.strftime('%H:%M:%S')}] {stats.line()}", flush=True)
    if stats.failures:
        print(f"\ntotal {stats.total} inputs in {time.perf_counter() - t0:.0f} s; "
              f"{len(stats.failures)} FAILED:", file=sys.stderr)
        for what, case in stats.failures:
            print(f"- {what}\n  {case}", file=sys.stderr)
        return 1
    print(f"total {stats.total} inputs in {time.perf_counter() - t0:.0f} s; no traceback, "
          "no foreign warning, no run past the deadline", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
