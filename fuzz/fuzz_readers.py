"""Fuzz softbond's file readers with hypothesis-generated files.

Four targets, each a public file-reading API called on a file written to a
temporary directory:

``data``
    :func:`softbond.inputs.data.read_data` / ``read_relaxation`` / ``read_steady``
    (CSV or whitespace data files) with fuzzed options (``x_unit``,
    ``stress_unit``, ``V0``, ``delimiter``).
``config``
    :func:`softbond.inputs.config.load_config` (TOML parameter files, read and
    combined with their preset).
``protocol``
    :func:`softbond.inputs.protocol.load_protocol` (TOML protocol files).
``sweep``
    :func:`softbond.sweep.load_spec` (TOML sweep specs; parsing and
    validation only, plus the spec's hash, nothing is run).

The inputs are structured but broken: mutated copies of the valid files in
``examples/`` and the tests, files generated from a model of the format
with wrong values spliced in (NaN, inf, huge and negative numbers, wrong or
malicious unit strings, wrong TOML types, dates, unknown and unicode keys),
then byte-level damage (invalid UTF-8, NUL, BOMs, CRLF, truncation), and
plain random bytes.

The contract checked for every input: the reader either returns, and the
result satisfies what the reader promises (finite values, positive times,
increasing time, ...), or it raises a :class:`softbond.errors.SoftbondError`
whose message is non-empty and starts with the file's name. Anything else
-- another exception type, a ``RuntimeWarning`` (turned into an error), an
input taking longer than the deadline -- is a failure: hypothesis shrinks
it and the command prints the reproducer and exits with status 1.

Usage::

    python fuzz/fuzz_readers.py --target all --examples 25000 --seed 1

See ``fuzz/README.md``.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import copy
import datetime as dt
import json
import math
import re
import shutil
import signal
import sys
import tempfile
import threading
import time
import tomllib
import traceback
import warnings
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import seed as hypothesis_seed
from hypothesis import strategies as st

from softbond.errors import SoftbondError, SoftbondWarning
from softbond.inputs.config import load_config
from softbond.inputs.data import read_data, read_relaxation, read_steady
from softbond.inputs.protocol import load_protocol
from softbond.sweep import load_spec

__all__ = [
    "TARGETS",
    "Case",
    "ForeignFailure",
    "Stats",
    "Target",
    "check_case",
    "main",
    "run_target",
]

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

#: Seconds one input may take before it counts as a hang (hypothesis deadline).
DEADLINE = 2.0
#: Seconds after which a running input is interrupted (a real hang).
HARD_LIMIT = 20.0


# ============================================================================ cases
@dataclass(frozen=True)
class Case:
    """One fuzz input: the file's bytes, its suffix and the reader's options."""

    blob: bytes
    suffix: str = ".txt"
    options: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:  # a reproducer to paste into Python
        return f"Case(blob={self.blob!r}, suffix={self.suffix!r}, options={self.options!r})"


class ForeignFailure(Exception):
    """A reader broke the contract (foreign exception, bad result, hang)."""


class _Hang(BaseException):
    """Raised by the alarm inside a reader (a BaseException, so that a
    reader's ``except Exception`` cannot swallow it)."""


@contextlib.contextmanager
def _time_limit(seconds: float) -> Iterator[None]:
    """Interrupt the block after *seconds* (only in the main thread, Unix)."""
    if (seconds <= 0 or not hasattr(signal, "setitimer")
            or threading.current_thread() is not threading.main_thread()):
        yield
        return

    def _alarm(signum, frame):
        raise _Hang

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


# ========================================================================== targets
def _finite(x: Any) -> bool:
    return x is not None and math.isfinite(float(x))


def _require(cond: bool, what: str) -> None:
    if not cond:
        raise ForeignFailure(f"parsed result breaks the reader's promise: {what}")


def _call_data(path: Path, options: dict[str, Any]):
    opts = dict(options)
    how = opts.pop("call", "read_data")
    kind = opts.pop("kind", "relaxation")
    if how == "read_relaxation":
        return read_relaxation(path, time_unit=opts.get("x_unit"),
                               stress_unit=opts.get("stress_unit"), V0=opts.get("V0"),
                               delimiter=opts.get("delimiter"))
    if how == "read_steady":
        return read_steady(path, velocity_unit=opts.get("x_unit"),
                           stress_unit=opts.get("stress_unit"),
                           delimiter=opts.get("delimiter"))
    return read_data(path, kind, **opts)


def _check_data(d: Any, options: dict[str, Any]) -> None:
    x, s, e = np.asarray(d.x), np.asarray(d.sigma), d.sigma_err
    _require(x.ndim == 1 and x.size >= 1 and s.shape == x.shape, "1-D arrays of one length")
    _require(bool(np.all(np.isfinite(x)) and np.all(np.isfinite(s))), "finite x and sigma")
    _require(not x.flags.writeable and not s.flags.writeable, "frozen arrays")
    if e is not None:
        e = np.asarray(e)
        _require(e.shape == x.shape and bool(np.all(np.isfinite(e) & (e > 0))),
                 "finite uncertainties > 0")
    if d.kind == "relaxation":
        _require(x[0] >= 0 and bool(np.all(np.diff(x) > 0)), "t >= 0 and increasing")
        _require(d.V0 is None or (_finite(d.V0) and d.V0 > 0), "V0 finite and > 0")
    else:
        _require(bool(np.all(x > 0)), "velocities > 0")


def _check_config(e: Any, options: dict[str, Any]) -> None:
    p = e.params.to_dict()
    _require(all(not math.isnan(v) for v in p.values()), "no NaN parameter")
    _require(all(math.isfinite(v) for k, v in p.items() if k != "t_wsw"), "finite parameters")
    if e.system is not None:
        sysm = e.system
        _require(_finite(sysm.sigma_star) and sysm.sigma_star > 0, "sigma_star finite > 0")
        _require(_finite(sysm.V_star) and sysm.V_star > 0, "V_star finite > 0")
        _require(sysm.K_b is None or (_finite(sysm.K_b) and sysm.K_b > 0), "K_b finite > 0")
        if sysm.molecular is not None:
            _require(all(v is None or math.isfinite(v)
                         for v in sysm.molecular.to_dict().values()), "finite molecular values")
    _require(e.V0_hat is None or (_finite(e.V0_hat) and e.V0_hat > 0), "V0_hat finite > 0")
    _require(e.V0 is None or (_finite(e.V0) and e.V0 > 0), "V0 finite > 0")


def _check_protocol(spec: Any, options: dict[str, Any]) -> None:
    _require(_finite(spec.kappa) and spec.kappa > 0, "kappa finite > 0")
    _require(spec.initial in ("rest", "empty", "steady"), "initial state")
    _require(spec.initial_V_hat is None or (_finite(spec.initial_V_hat)
                                           and spec.initial_V_hat > 0), "initial V_hat")
    for seg in spec.segments:
        _require(_finite(seg.duration) and seg.duration > 0, "segment duration finite > 0")
        _require(_finite(seg.V_hat) and seg.V_hat >= 0, "segment V_hat finite >= 0")
    shs = spec.slide_hold_slide
    _require((shs is None) != (not spec.segments), "segments or slide-hold-slide")
    if shs is not None:
        _require(_finite(shs.V_hat) and shs.V_hat > 0, "slide-hold-slide V_hat finite > 0")
        _require(len(shs.hold_times) > 0 and all(_finite(h) and h > 0 for h in shs.hold_times),
                 "hold times finite > 0")
        _require(shs.reslide_duration is None or (_finite(shs.reslide_duration)
                                                  and shs.reslide_duration > 0),
                 "reslide duration finite > 0")
    for k, v in spec.solver.items():
        if k in ("max_steps", "max_cohorts"):
            _require(isinstance(v, int) and v >= 1, f"solver.{k} an integer >= 1")
        else:
            _require(_finite(v) and v > 0, f"solver.{k} finite > 0")
    _require(_finite(spec.total_time), "total time finite")


def _check_sweep(spec: Any, options: dict[str, Any]) -> None:
    _require(len(spec.axes) >= 1 and spec.n_points >= 1, "at least one grid point")
    for a in spec.axes:
        _require(len(a.values) >= 1 and all(_finite(v) for v in a.values),
                 f"finite values on axis {a.name}")
        _require(len(set(a.values)) == len(a.values), f"distinct values on axis {a.name}")
    _require(isinstance(spec.chunk_size, int) and spec.chunk_size >= 1, "chunk_size >= 1")
    for k, v in spec.fixed.items():
        if k != "preset":
            _require(not math.isnan(v) and (math.isfinite(v) or k == "t_wsw"),
                     f"fixed.{k} finite")
    if spec.steady is not None:
        _require(all(_finite(v) and v > 0 for v in spec.steady.V_hat), "steady V_hat > 0")
    r = spec.relaxation
    if r is not None:
        _require(all(_finite(t) and t >= 0 for t in r.times), "relaxation times >= 0")
        _require(all(0 < f < 1 for f in r.fractions), "fractions in (0, 1)")
        _require(r.t_end is None or (_finite(r.t_end) and r.t_end > 0), "t_end > 0")
    q = spec.reslide
    if q is not None:
        _require(_finite(q.V_hat) and q.V_hat > 0, "reslide V_hat > 0")
        _require(all(_finite(h) and h > 0 for h in q.hold_times), "hold times > 0")
        _require(_finite(q.dt) and q.dt > 0, "dt > 0")
        _require(q.reslide_duration is None or (_finite(q.reslide_duration)
                                                and q.reslide_duration > 0), "reslide duration")
    _require(len(spec.hash) == 64, "spec hash")  # the normalised spec serialises


@dataclass(frozen=True)
class Target:
    """A reader under test: how to call it on a file and what a result promises."""

    name: str
    call: Callable[[Path, dict[str, Any]], Any]
    check: Callable[[Any, dict[str, Any]], None]
    strategy: Callable[[], st.SearchStrategy[Case]]


@dataclass
class Stats:
    """Outcome counts of one target's run."""

    target: str
    parsed: int = 0
    rejected: Counter = field(default_factory=Counter)
    seconds: float = 0.0
    slowest: float = 0.0

    @property
    def total(self) -> int:
        return self.parsed + sum(self.rejected.values())

    def line(self) -> str:
        rej = sum(self.rejected.values())
        kinds = ", ".join(f"{k} {n}" for k, n in self.rejected.most_common())
        return (f"{self.target:9s} {self.total:7d} inputs: {self.parsed:6d} parsed, "
                f"{rej:6d} rejected ({kinds or 'none'}); {self.seconds:.1f} s, "
                f"slowest input {self.slowest:.3f} s")


_WORKDIR: Path | None = None


def _workdir() -> Path:
    """The temporary directory the inputs are written to (removed at exit)."""
    global _WORKDIR
    if _WORKDIR is None or not _WORKDIR.exists():
        _WORKDIR = Path(tempfile.mkdtemp(prefix="softbond-fuzz-"))
        atexit.register(shutil.rmtree, _WORKDIR, ignore_errors=True)
    return _WORKDIR


def check_case(target: Target, case: Case, stats: Stats | None = None, *,
               hard_limit: float = HARD_LIMIT) -> str:
    """Run *target* on *case*; return ``"parsed"`` or the error class name.

    Raises
    ------
    ForeignFailure
        If the reader raised anything but a SoftbondError with a message that
        starts with the file name, warned a RuntimeWarning, returned a result
        that breaks its promises, or ran longer than *hard_limit* seconds.
    """
    path = _workdir() / f"input{case.suffix}"
    path.write_bytes(case.blob)
    t0 = time.perf_counter()
    try:
        outcome = _run_case(target, case, path, hard_limit)
    except ForeignFailure as exc:
        exc.case = case  # the reproducer, for main()
        raise
    finally:
        elapsed = time.perf_counter() - t0
    if stats is not None:
        if outcome == "parsed":
            stats.parsed += 1
        else:
            stats.rejected[outcome] += 1
        stats.slowest = max(stats.slowest, elapsed)
    return outcome


def _run_case(target: Target, case: Case, path: Path, hard_limit: float) -> str:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            # the old spelling of sweep specs (fixed.u_w) is read with a warning: expected
            warnings.filterwarnings("ignore", message=".* is deprecated; write ",
                                    category=SoftbondWarning)
            with _time_limit(hard_limit):
                result = target.call(path, case.options)
                target.check(result, case.options)
        outcome = "parsed"
    except _Hang:
        raise ForeignFailure(f"{target.name}: no answer after {hard_limit} s (hang)") from None
    except ForeignFailure:
        raise
    except SoftbondError as exc:
        msg = str(exc)
        if not msg.strip():
            raise ForeignFailure(f"{type(exc).__name__} with an empty message") from exc
        if not msg.startswith(str(path)):
            raise ForeignFailure(f"{type(exc).__name__} does not name the file: {msg!r}") \
                from exc
        outcome = type(exc).__name__
    except Exception as exc:  # the bug class we are looking for
        raise ForeignFailure(f"foreign exception {type(exc).__name__}: {exc}") from exc
    return outcome


# ======================================================================= strategies
# -- shared pieces -------------------------------------------------------------
NASTY_NUMBER_TEXT = [
    "nan", "NaN", "-nan", "inf", "-inf", "+inf", "Infinity", "-Infinity", "infinity",
    "1e999", "-1e999", "1e308", "1.7976931348623157e308", "-1.7976931348623157e308",
    "5e-324", "1e-400", "2.2250738585072014e-308", "0", "-0", "+0", "0.0", "-0.0", "00",
    "1_000", "1__0", "_1", "0x10", "0b1", "0o7", "1e", "e5", ".", "-", "+", "--1", "+-1",
    "1.2.3", "1,5", "1 5", "", " ", "\t", "١٢٣", "１２", "1\u00a0", "\u2212" + "1", "½",
    "1" + "0" * 400, "0." + "0" * 400 + "1", "9" * 30, "1e-9999999999", "1e9999999999",
    "True", "None", "1j", "0x1p-1074", "4e-320", "-1", "-5", "1e300", "-1e300",
]
GOOD_UNITS = {
    "time": ["s", "ms", "us", "µs", "ns", "min", "h", "hour", "d", "second", "seconds",
             "ks", "ps"],
    "velocity": ["m/s", "mm/s", "um/s", "µm/s", "nm/s", "mm/min", "km/h", "m s^-1",
                 "m*s**-1", "cm/s", "inch/s", "ft/min"],
    "stress": ["Pa", "kPa", "MPa", "GPa", "hPa", "N/m^2", "N m^-2", "N/mm**2", "mbar",
               "psi", "bar", "kg/(m*s^2)", "J/m^3"],
}
BAD_UNITS = [
    "", " ", "kPascal", "m", "Pa/m", "s*0", "0*s", "-s", "-kPa", "0 Pa", "nan s", "inf Pa",
    "s**nan", "s**inf", "s**1e9", "s^999999999", "10**10**10 s", "2**99999999999 s",
    "(2 s)**99999999999", "((9**64)**64)**64 s", "(s", "s)", "[s]", "s]", "(", ")", "((",
    "1/0", "Pa/0", "kPa % 0", "kPa // 0", "+/- 1", "s +/- 1", "dimensionless", "1", "1e400 Pa",
    "1e-400 Pa", "Pa**-1", "degC", "delta_degC", "K", "degF", "__class__", "lambda",
    "s.real", "s[0]", "s()", "s,", "\x00", "\ufeffs", "Pa;Pa", "kPa kPa", "°C", "percent",
    "%", "ms/ms", "1j", "s if 1 else 2", "import os", "s" * 300, "s*" * 700 + "s",
    "(" * 250 + "s" + ")" * 250, "(" * 2000 + "s" + ")" * 2000, "1e9999999999 s", "~s",
    "s**-1**2", "Pa**(1/2)", "Pa**0.5**2", "2**-1074 Pa", "0**-1 Pa", "(-1)**0.5 Pa",
    "1/(1/0) Pa", "hbar", "c", "planck_constant", "mol", "s**(10**10)", "m/s/0",
    "9" * 300 + " s", "0.0001 s**0", "\u200bs", "Ｐａ", "pa", "KPA", "S",
]
PRESETS = ["base", "gelatin-5pct", "weak", "nope", "", "BASE", "gelatin"]


def _units(dimension: str | None = None) -> st.SearchStrategy[str]:
    good = [u for d, us in GOOD_UNITS.items() if dimension in (None, d) for u in us]
    others = [u for d, us in GOOD_UNITS.items() if d != dimension for u in us]
    combo = st.builds(lambda a, op, b: f"{a}{op}{b}", st.sampled_from(good + BAD_UNITS),
                      st.sampled_from(["*", "/", "**", "^", " ", "**-", "/(", ")", "", "e"]),
                      st.sampled_from([*good, "2", "-1", "0", "1e9", "nan", "(", "9" * 20]))
    return st.one_of(st.sampled_from(good), st.sampled_from(good), st.sampled_from(good),
                     st.sampled_from(BAD_UNITS), st.sampled_from(others), combo,
                     _line_text(10))


def _line_text(max_size: int) -> st.SearchStrategy[str]:
    """Text of one line mostly (any text, line breaks included, sometimes)."""
    one_line = st.text(st.characters(blacklist_categories=("Cs", "Zl", "Zp", "Cc")),
                       max_size=max_size)
    return st.one_of(*[one_line] * 9, st.text(max_size=max_size))


def _number_text() -> st.SearchStrategy[str]:
    floats = st.floats(allow_nan=True, allow_infinity=True)
    return st.one_of(
        floats.map(repr), floats.map(lambda v: f"{v:g}"), floats.map(lambda v: f"{v:.17e}"),
        st.integers().map(str), st.integers(-10**400, 10**400).map(str),
        st.sampled_from(NASTY_NUMBER_TEXT),
        st.floats(0, 1e6).map(lambda v: f"{v:.6g}"),
    )


def _quantity(dimension: str | None = None) -> st.SearchStrategy[str]:
    return st.one_of(
        st.builds(lambda n, sep, u: f"{n}{sep}{u}",
                  st.one_of(st.floats(1e-6, 1e6).map(lambda v: f"{v:.6g}"), _number_text()),
                  st.sampled_from([" ", "", "  ", "*", "\t"]), _units(dimension)),
        st.sampled_from(BAD_UNITS), st.text(max_size=12),
    )


def _line_endings(text: str, draw, cr: bool = True) -> str:
    """*text* with CRLF, CR-only (if *cr*) or mixed line endings, sometimes."""
    nl = draw(st.sampled_from(["\n"] * 6 + ["\r\n", "\r\n", "mixed"] + (["\r"] if cr else [])))
    lines = text.split("\n")
    if nl == "mixed":
        ends = [draw(st.sampled_from(["\n", "\r\n", "\r"] if cr else ["\n", "\r\n"]))
                for _ in lines[1:]]
        return lines[0] + "".join(end + line for end, line in zip(ends, lines[1:], strict=True))
    return nl.join(lines)


def _encode(text: str, draw) -> bytes:
    """UTF-8 mostly; sometimes with a BOM, or in an encoding the readers refuse."""
    enc = "utf-8"
    if draw(st.integers(0, 9)) == 0:
        enc = draw(st.sampled_from(["utf-8-sig", "utf-16", "latin-1", "cp1252"]))
    return text.encode(enc, errors="replace")


@st.composite
def _damage(draw, blob: bytes, rate: int = 10) -> bytes:
    """Byte-level damage: with probability 1/rate, 1-4 random edits."""
    if draw(st.integers(0, rate - 1)) != 0:
        return blob
    b = bytearray(blob)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["insert", "delete", "flip", "truncate", "bom", "nul",
                                   "invalid", "dup", "crlf"]))
        i = draw(st.integers(0, len(b))) if b else 0
        if op == "insert":
            b[i:i] = draw(st.binary(min_size=1, max_size=8))
        elif op == "delete" and b:
            j = draw(st.integers(i, min(len(b), i + 8)))
            del b[i:j]
        elif op == "flip" and b and i < len(b):
            b[i] = draw(st.integers(0, 255))
        elif op == "truncate":
            del b[i:]
        elif op == "bom":
            b[0:0] = draw(st.sampled_from([b"\xef\xbb\xbf", b"\xff\xfe", b"\xfe\xff",
                                           b"\xef\xbb\xbf\xef\xbb\xbf"]))
        elif op == "nul":
            b[i:i] = b"\x00"
        elif op == "invalid":
            b[i:i] = draw(st.sampled_from([b"\xff", b"\xc3", b"\xed\xa0\x80", b"\x80\x80",
                                           b"\xf4\x90\x80\x80", b"\xc0\xaf"]))
        elif op == "dup" and b:
            j = draw(st.integers(i, min(len(b), i + 40)))
            b[i:i] = b[i:j]
        elif op == "crlf":
            b = bytearray(bytes(b).replace(b"\n", b"\r\n"))
    return bytes(b)


# -- data files ------------------------------------------------------------------
_DATA_SEEDS_TEXT = [
    "# a comment\n\n# V0 = 0.37 mm/s\nt [ms], sigma [kPa], sigma_err [kPa]\n0, 1.5, 0.01\n"
    "# mid comment\n250, 1.25, 0.02\n",
    "t_s   sigma_Pa\n0   100\n1.5 90\n",
    "V [mm/s]  sigma [kPa]\n0.1 1\n0.01 0.5\n",
    "t,sigma\n0,2\n60,1\n",
    "t [s], sigma [Pa]\n0, 1\n1, 0.5\n",
    "V [m/s], sigma [Pa]\n1e-3, 1\n2e-3, 0.9\n",
    "t (s)\tsigma (kPa)\tsigma_err (kPa)\n0\t1\t0.1\n1\t0.9\t0.1\n",
]


def _data_seeds() -> list[str]:
    seeds = list(_DATA_SEEDS_TEXT)
    for name in ("relaxation_synthetic.csv", "steady_synthetic.txt"):
        p = EXAMPLES / name
        if p.exists():
            seeds.append(p.read_text(encoding="utf-8"))
    return seeds


_COLUMN_NAMES = ["t", "time", "sigma", "stress", "sigma_err", "err", "V", "velocity", "tau",
                 "", "_", "t_", "sigma__err", "σ", "t s", "#t", "1", "nan", "0"]


@st.composite
def _column(draw, dimension: str) -> str:
    """A header token: mostly a clean ``name [unit]``, else anything near it."""
    if draw(st.integers(0, 3)):
        name = draw(st.sampled_from(_COLUMN_NAMES[:8]))
        unit = draw(st.sampled_from(GOOD_UNITS[dimension]))
        style = draw(st.sampled_from(["[]", "()", "_"] if " " not in unit else ["[]", "()"]))
        return f"{name} [{unit}]" if style == "[]" else f"{name} ({unit})" if style == "()" \
            else f"{name}_{unit}"
    name = draw(st.sampled_from(_COLUMN_NAMES[:8])) if draw(st.integers(0, 3)) else \
        draw(st.one_of(st.sampled_from(_COLUMN_NAMES), _line_text(6)))
    unit = draw(_units(dimension))
    style = draw(st.sampled_from(["[]", "[]", "()", "_", "_", "none", "[[]]", "[", "]", " []"]))
    if style == "[]":
        return f"{name} [{unit}]"
    if style == " []":
        return f"{name}  [ {unit} ]"
    if style == "()":
        return f"{name} ({unit})"
    if style == "_":
        return f"{name}_{unit}"
    if style == "[[]]":
        return f"{name} [[{unit}]]"
    if style == "[":
        return f"{name} [{unit}"
    if style == "]":
        return f"{name} {unit}]"
    return name


@st.composite
def _data_model(draw) -> tuple[str, str]:
    """A data file built from the format's model, mostly valid, with broken parts."""
    kind = draw(st.sampled_from(["relaxation", "steady"]))
    xdim = "time" if kind == "relaxation" else "velocity"
    ncol = draw(st.sampled_from([2, 3] * 4 + [1, 4]))
    csv = draw(st.booleans())
    sep = draw(st.sampled_from([",", ", ", " , ", ",\t"])) if csv else \
        draw(st.sampled_from([" ", "  ", "\t", " \t "]))
    dims = [xdim, "stress", "stress", "stress"][:ncol]
    header = sep.join(draw(_column(d)) for d in dims)
    n = draw(st.integers(0, 30))
    broken_rows = draw(st.integers(0, 5)) == 0
    x = 0.0 if kind == "relaxation" and draw(st.booleans()) else draw(st.floats(1e-6, 1e3))
    rows = []
    for _ in range(n):
        if kind == "relaxation":
            x += draw(st.floats(1e-6, 1e3))
        else:
            x = draw(st.floats(1e-9, 1e3))
        vals = [f"{x:.6g}"] + [f"{draw(st.floats(1e-6, 1e6)):.6g}" for _ in range(ncol - 1)]
        if broken_rows and draw(st.integers(0, 3)) == 0:
            k = draw(st.integers(0, len(vals)))
            if k < len(vals) and draw(st.booleans()):
                vals[k] = draw(_number_text())
            elif draw(st.booleans()):
                vals.insert(k, draw(_number_text()))
            elif vals:
                vals.pop(min(k, len(vals) - 1))
        rows.append(sep.join(vals))
    lines: list[str] = []
    for _ in range(draw(st.integers(0, 3))):
        lines.append(draw(st.sampled_from(["", "#", "# comment", "  # indented", "#" * 3]))
                     if draw(st.booleans()) else "# " + draw(_line_text(20)))
    if kind == "relaxation" and draw(st.booleans()):
        key = draw(st.sampled_from(["V0", "V_0", "v0", "V0 ", "V00", "v_0"]))
        eq = draw(st.sampled_from([" = ", "=", ": ", " : ", " ", " == "]))
        lines.append(f"#{draw(st.sampled_from([' ', '', '  ']))}{key}{eq}"
                     f"{draw(_quantity('velocity'))}")
    if draw(st.integers(0, 9)) != 0:
        lines.append(header)
    for r in rows:
        lines.append(r)
        if draw(st.integers(0, 15)) == 0:
            lines.append(draw(st.sampled_from(["", "# mid", "   ", "\t", "#", "# V0 = 1 m/s"])))
    if draw(st.integers(0, 9)) == 0:
        lines.insert(draw(st.integers(0, len(lines))), header)  # a header among the rows
    text = "\n".join(lines) + draw(st.sampled_from(["\n", "", "\n\n"]))
    return kind, text


@st.composite
def _mutated_data_seed(draw) -> tuple[str, str]:
    text = draw(st.sampled_from(_data_seeds()))
    kind = "steady" if text.lstrip("# \n").startswith("V") or "V [" in text else "relaxation"
    if draw(st.integers(0, 5)) == 0:
        kind = "steady" if kind == "relaxation" else "relaxation"
    lines = text.split("\n")
    for _ in range(draw(st.integers(0, 4))):
        if not lines:
            break
        i = draw(st.integers(0, len(lines) - 1))
        op = draw(st.sampled_from(["cell", "cell", "unit", "del", "dup", "swap", "ins",
                                   "header"]))
        if op == "cell":
            cells = re.split(r"(,\s*|\s+)", lines[i])
            j = draw(st.integers(0, max(0, len(cells) - 1)))
            cells[j] = draw(_number_text())
            lines[i] = "".join(cells)
        elif op == "unit":
            lines[i] = re.sub(r"\[[^\]]*\]", lambda m: f"[{draw(_units())}]", lines[i], count=1)
        elif op == "header":
            hdr = next((k for k, s in enumerate(lines)
                        if s.strip() and not s.lstrip().startswith("#")), None)
            if hdr is not None:
                lines[hdr] = re.sub(r"\[[^\]]*\]", lambda m: f"[{draw(_units())}]",
                                    lines[hdr])
        elif op == "del":
            del lines[i]
        elif op == "dup":
            lines.insert(i, lines[i])
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "ins":
            lines.insert(i, draw(st.one_of(st.text(max_size=30), _number_text())))
    return kind, "\n".join(lines)


@st.composite
def _long_data(draw) -> tuple[str, str]:
    """Many lines (up to 20 000) or long lines, to catch quadratic behaviour."""
    kind = draw(st.sampled_from(["relaxation", "steady"]))
    if draw(st.integers(0, 2)) == 0:  # one long line: header, comment or row
        n = draw(st.integers(1000, 30000))
        piece = draw(st.sampled_from([" ", "a (", "(", "[", "_", "a", " x", "\t", ",", "1 "]))
        long = piece * (n // len(piece))
        head, row = "t [s], sigma [Pa]", "0, 1"
        which = draw(st.sampled_from(["header", "v0", "row", "ws-header"]))
        if which == "header":
            head = f"t{long}x [s], sigma [Pa]"
        elif which == "ws-header":
            head = f"t [s] {long} sigma [Pa]"
        elif which == "v0":
            head = f"# V0 = 1{long}mm/s\n{head}"
        else:
            row = f"0, 1{long}"
        return kind, f"{head}\n{row}\n1, 0.5\n"
    n = draw(st.integers(1000, 20000))
    head = "t [ms], sigma [kPa]\n" if kind == "relaxation" else "V [um/s] sigma [Pa]\n"
    sep = ", " if kind == "relaxation" else " "
    body = "".join(f"{i + 1}{sep}{1.0 + 1.0 / (i + 1):.6g}\n" for i in range(n))
    if draw(st.booleans()):  # one bad line somewhere
        k = draw(st.integers(0, n))
        lines = body.split("\n")
        lines.insert(k, draw(_number_text()))
        body = "\n".join(lines)
    return kind, head + body


@st.composite
def data_cases(draw) -> Case:
    """Data files (mutated seeds, model-built, long, random bytes) and reader options."""
    source = draw(st.sampled_from(["model"] * 10 + ["seed"] * 6 + ["long"] * 2 + ["bytes"]))
    if source == "bytes":
        kind = draw(st.sampled_from(["relaxation", "steady"]))
        blob = draw(st.binary(max_size=600))
    else:
        if source == "model":
            kind, text = draw(_data_model())
        elif source == "seed":
            kind, text = draw(_mutated_data_seed())
        else:
            kind, text = draw(_long_data())
        if draw(st.integers(0, 9)) == 0:
            text = "\ufeff" + text
        text = _line_endings(text, draw)
        blob = draw(_damage(_encode(text, draw)))
    xdim = "time" if kind == "relaxation" else "velocity"
    opts: dict[str, Any] = {}
    call = draw(st.sampled_from(["read_data", "read_data", f"read_{kind}"]))
    if call != "read_data":
        opts["call"] = call
    opts["kind"] = kind
    if draw(st.integers(0, 4)) == 0:
        opts["x_unit"] = draw(_units(xdim))
    if draw(st.integers(0, 4)) == 0:
        opts["stress_unit"] = draw(_units("stress"))
    if kind == "relaxation" and draw(st.integers(0, 4)) == 0:
        opts["V0"] = draw(st.one_of(_quantity("velocity"),
                                    st.floats(allow_nan=True, allow_infinity=True),
                                    st.integers(-10**30, 10**30)))
    if draw(st.integers(0, 7)) == 0:  # often contradicts the file
        opts["delimiter"] = draw(st.sampled_from([",", " "]))
    suffix = draw(st.sampled_from([".csv", ".txt", ".dat"]))
    return Case(blob, suffix, opts)


# -- TOML ------------------------------------------------------------------------
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _toml_str(s: str) -> str:
    out = []
    for ch in s:
        o = ord(ch)
        if ch == "\\":
            out.append("\\\\")
        elif ch == '"':
            out.append('\\"')
        elif o < 0x20 or o == 0x7F:
            out.append(f"\\u{o:04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_key(k: str) -> str:
    return k if _BARE_KEY.fullmatch(k) else _toml_str(k)


@dataclass(frozen=True)
class RawToml:
    """A value written verbatim (for literals Python cannot produce, such as an
    integer of 5000 digits)."""

    text: str


RAW_LITERALS = [RawToml("1" + "0" * 5000), RawToml("-" + "9" * 4400), RawToml("0x" + "f" * 2000),
                RawToml("1e99999"), RawToml("0b" + "1" * 300), RawToml("0o777"),
                RawToml("1_000"), RawToml("1979-05-27T07:32:00Z"), RawToml("07:32:00"),
                RawToml("+nan"), RawToml("-0"), RawToml("'literal'"), RawToml('"""multi"""'),
                RawToml("[" * 3000 + "]" * 3000), RawToml("{a = " * 1500 + "1" + "}" * 1500),
                RawToml("[" * 100 + "1" + "]" * 100)]


def _toml_value(v: Any) -> str:
    if isinstance(v, RawToml):
        return v.text
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, (dt.datetime, dt.date, dt.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(doc: dict[str, Any], sections: bool = True) -> str:
    """Write *doc* as TOML: top-level tables as ``[table]`` sections (or all
    inline when *sections* is false), lists of tables as ``[[table]]``."""
    head, tail = [], []
    for k, v in doc.items():
        key = _toml_key(k)
        if sections and isinstance(v, dict):
            tail.append(f"[{key}]")
            inline = {kk: vv for kk, vv in v.items() if not isinstance(vv, dict)}
            tail += [f"{_toml_key(kk)} = {_toml_value(vv)}" for kk, vv in inline.items()]
            for kk, vv in v.items():
                if isinstance(vv, dict):
                    tail.append(f"[{key}.{_toml_key(kk)}]")
                    tail += [f"{_toml_key(a)} = {_toml_value(b)}" for a, b in vv.items()]
        elif sections and isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for item in v:
                tail.append(f"[[{key}]]")
                tail += [f"{_toml_key(a)} = {_toml_value(b)}" for a, b in item.items()]
        else:
            head.append(f"{key} = {_toml_value(v)}")
    return "\n".join(head + tail) + "\n"


_CONFIG_GOOD = """
[system]
sigma_star = "1.77 kPa"
V_star = "2.43e-4 m/s"
K_b = "230 kPa/m"
[bonds]
u_w = 1.0
u_ws = 1.5
t_wsw = 2.85
tau_ws = 1.0
lambda_ws = 2.5
gamma_hat = 0.1895
[experiment]
V0 = "0.37 mm/s"
"""
_CONFIG_SEEDS = [
    _CONFIG_GOOD,
    'preset = "base"\n[bonds]\nu_s = 0.5\n[experiment]\nV0_hat = 2.0\n',
    'preset = "gelatin-5pct"\n',
    'preset = "base"\n[molecular]\ntau_w = "1 us"\nlambda_w = "1 nm"\nM = "0.1 mN/m"\n'
    'N0 = "1e16 m^-2"\nkT = "4.1e-21 J"\ngamma = "1e-12 N*s/m"\n[system]\nK_b = "1 kPa/m"\n'
    '[experiment]\nV0 = "1 mm/s"\n',
]
_PROTOCOL_SEEDS = [
    """
kappa = 1e-3
preset = "gelatin-5pct"
[bonds]
gamma_hat = 0.0
[initial]
state = "steady"
V_hat = 5.0
[solver]
dt = 0.02
max_steps = 1000
[[segment]]
kind = "slide"
V_hat = 2.0
duration = 10.0
[[segment]]
kind = "hold"
duration_relax = 0.5
""",
    "kappa = 0.01\n[slide_hold_slide]\nV_hat = 1.0\nhold_times_relax = [0.01, 0.1]\n"
    "reslide_duration = 30\n",
    "kappa = 0.1\n[initial]\nstate = 'empty'\n[solver]\nmax_cohorts = 5000\nprune_tol = 1e-9\n"
    "[[segment]]\nkind = 'slide'\nV_hat = 1.0\nduration_relax = 2.0\n",
]
_SWEEP_SEEDS = [
    """
[sweep]
title = "events"
chunk_size = 5
[bonds]
gamma_hat = 0.0
[grid]
V0 = [0.5, 2.0, 4.0, 9.0, 14.0]
u_s = [0.3, 0.66, 1.0]
[quantities.steady]
V_hat = [0.5, 5.0]
[quantities.relaxation]
outputs = ["decay_constant", "sigma0_hat", "sigma_c", "time_to_fraction", "event",
           "event_t_hat", "tail_amplitude"]
times = [0.0, 1.0, 5.0]
fractions = [0.5, 0.1]
""",
    """
preset = "base"
[sweep]
title = "re-slide peaks"
[grid]
kappa = [0.1, 1.0]
u_s = [0.5, 0.66]
[quantities.reslide]
V_hat = 1.0
hold_times = [1.0, 10.0]
reslide_duration = 10.0
dt = 0.1
outputs = ["peak_sigma_hat", "peak_minus_steady", "interior_peak", "peak_delay_t_hat",
           "hold_end_sigma_hat", "hold_end_strong_bonds"]
""",
    # the old spelling (fixed.u_s, deprecated but read), fuzzed too
    "[fixed]\nu_s = 0.5\n[grid]\nu_w = { linear = [1.0, 3.0, 5] }\n"
    "t_wsw = { log = [0.1, 10.0, 4] }\n[quantities.steady]\nV_hat = [1.0]\n"
    "outputs = ['sigma_hat']\n[plot]\nvariable = 'steady_sigma_hat'\nx = 't_wsw'\ny = 'u_w'\n"
    "select = { V_hat = 1.0 }\n",
]


def _toml_seeds(texts: list[str], example_glob: list[str]) -> list[dict[str, Any]]:
    docs = [tomllib.loads(t) for t in texts]
    for pattern in example_glob:
        for p in sorted(EXAMPLES.glob(pattern)):
            docs.append(tomllib.loads(p.read_text(encoding="utf-8")))
    return docs


_VOCAB_COMMON = ["preset", "description", "kappa", "bonds", "initial", "solver", "segment",
                 "slide_hold_slide", "system", "molecular", "experiment", "sweep", "fixed",
                 "grid", "quantities", "plot", "u_w", "u_ws", "u_s", "t_wsw", "tau_ws",
                 "lambda_ws", "gamma_hat", "V0", "V0_hat", "V_hat", "kind", "duration",
                 "duration_relax", "state", "dt", "max_step", "min_step", "prune_tol",
                 "max_stretch_step", "max_steps", "max_cohorts", "hold_times",
                 "hold_times_relax", "reslide_duration", "reslide_duration_relax",
                 "sigma_star", "V_star", "K_b", "tau_w", "lambda_w", "M", "N0", "kT",
                 "temperature", "gamma", "tau_s", "lambda_s", "t_ws", "title", "chunk_size",
                 "linear", "log", "steady", "relaxation", "reslide", "outputs", "times",
                 "fractions", "t_end", "variable", "x", "y", "select", "sigma_hat", "bonds",
                 "decay_constant", "sigma_c", "event", "peak_sigma_hat", "reslide_event",
                 "steady_sigma_hat", "fraction", "hold_time", "t_hat",
                 # near misses, python-ish and unicode names
                 "kapa", "Kappa", "u_W", "sigma_str", "V_0", "_source", "self", "__class__",
                 "__init__", "changes", "", " ", "κ", "σ*", "ü", "\u200b", "a.b", "1",
                 "True", "null"]


def _nasty_scalars() -> st.SearchStrategy[Any]:
    return st.one_of(
        st.sampled_from([math.nan, math.inf, -math.inf, 0, -0.0, 0.0, -1, -1.0, 1e308,
                         -1e308, 5e-324, 1e-300, 1e300, 10**30, 2**63 - 1, -(2**63), 10**400,
                         -(10**400), 10**4000, True, False, 1, 2, 1000, 0.5]),
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers(),
        st.sampled_from(RAW_LITERALS),
    )


def _toml_scalars() -> st.SearchStrategy[Any]:
    return st.one_of(
        _nasty_scalars(),
        st.sampled_from(["slide", "hold", "rest", "empty", "steady", *PRESETS,
                         "decay_constant", "u_w", "V_hat", "kappa"]),
        _quantity(), st.text(max_size=10),
        st.dates(), st.datetimes(), st.datetimes(timezones=st.just(dt.UTC)), st.times(),
    )


def _toml_values() -> st.SearchStrategy[Any]:
    keys = st.one_of(st.sampled_from(_VOCAB_COMMON), st.text(max_size=6))
    return st.recursive(
        _toml_scalars(),
        lambda inner: st.one_of(st.lists(inner, max_size=5),
                                st.dictionaries(keys, inner, max_size=4)),
        max_leaves=8,
    )


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _get(doc: Any, path: tuple) -> Any:
    for p in path:
        doc = doc[p]
    return doc


@st.composite
def _mutate_doc(draw, doc: dict[str, Any]) -> dict[str, Any]:
    doc = copy.deepcopy(doc)
    for _ in range(draw(st.sampled_from([0, 0, 1, 1, 1, 2, 3, 4]))):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            doc[draw(st.sampled_from(_VOCAB_COMMON))] = draw(_toml_values())
            continue
        path = draw(st.sampled_from(paths))
        parent, last = _get(doc, path[:-1]), path[-1]
        value = parent[last]
        op = draw(st.sampled_from(["value", "nasty", "nasty", "quantity", "delete", "add",
                                   "wrap_list", "wrap_table", "rename", "empty", "dup"]))
        if op == "value":
            parent[last] = draw(_toml_values())
        elif op == "nasty":
            parent[last] = draw(_nasty_scalars())
        elif op == "quantity":
            parent[last] = draw(_quantity())
        elif op == "delete":
            del parent[last]
        elif op == "add":
            target = value if isinstance(value, dict) else parent
            if isinstance(target, dict):
                target[draw(st.sampled_from(_VOCAB_COMMON))] = draw(_toml_values())
            else:
                target.append(draw(_toml_values()))
        elif op == "wrap_list":
            parent[last] = [value] if draw(st.booleans()) else [value, value]
        elif op == "wrap_table":
            parent[last] = {draw(st.sampled_from(_VOCAB_COMMON)): value}
        elif op == "rename" and isinstance(parent, dict):
            new = draw(st.sampled_from(_VOCAB_COMMON))
            parent[new] = parent.pop(last)
        elif op == "empty":
            parent[last] = draw(st.sampled_from([[], {}, ""]))
        elif op == "dup" and isinstance(value, list) and value:
            value.append(copy.deepcopy(value[draw(st.integers(0, len(value) - 1))]))
    return doc


@st.composite
def _toml_text(draw, seeds: list[dict[str, Any]], raw_texts: list[str]) -> bytes:
    source = draw(st.sampled_from(["mutated"] * 12 + ["raw_seed"] * 2 + ["random"] * 2
                                  + ["bytes"]))
    if source == "bytes":
        return draw(st.binary(max_size=400))
    if source == "raw_seed":  # the original text (comments, layout), damaged below
        text = draw(st.sampled_from(raw_texts))
    elif source == "random":
        text = to_toml(draw(st.dictionaries(st.sampled_from(_VOCAB_COMMON), _toml_values(),
                                            max_size=6)), draw(st.booleans()))
    else:
        doc = draw(_mutate_doc(draw(st.sampled_from(seeds))))
        text = to_toml(doc, sections=draw(st.integers(0, 3)) != 0)
    if draw(st.integers(0, 9)) == 0:
        text = "\ufeff" + text
    text = _line_endings(text, draw, cr=False)  # TOML knows no CR-only line ends
    return draw(_damage(_encode(text, draw)))


def _toml_strategy(texts: list[str], example_glob: list[str]) -> Callable[[], Any]:
    def make() -> st.SearchStrategy[Case]:
        seeds = _toml_seeds(texts, example_glob)
        raw = list(texts) + [p.read_text(encoding="utf-8") for g in example_glob
                             for p in sorted(EXAMPLES.glob(g))]
        return st.builds(Case, _toml_text(seeds, raw), st.just(".toml"), st.just({}))
    return make


def _load_sweep(path: Path, options: dict[str, Any]):
    return load_spec(path)


TARGETS: dict[str, Target] = {
    "data": Target("data", _call_data, _check_data, data_cases),
    "config": Target("config", lambda p, o: load_config(p), _check_config,
                     _toml_strategy(_CONFIG_SEEDS, ["gelatin.toml", "molecular.toml"])),
    "protocol": Target("protocol", lambda p, o: load_protocol(p), _check_protocol,
                       _toml_strategy(_PROTOCOL_SEEDS, ["load-from-rest.toml",
                                                        "slide-hold-slide.toml",
                                                        "stop-and-relax.toml"])),
    "sweep": Target("sweep", _load_sweep, _check_sweep,
                    _toml_strategy(_SWEEP_SEEDS, ["sweep_*.toml"])),
}


# ========================================================================== running
def _warm_up(target: Target) -> None:
    """Load pint's registry and compile numba kernels outside the deadline."""
    with contextlib.suppress(ForeignFailure):
        if target.name == "data":
            for text in _DATA_SEEDS_TEXT[:2]:
                check_case(target, Case(text.encode(), ".csv", {"kind": "relaxation"}))
        else:
            texts = {"config": _CONFIG_SEEDS, "protocol": _PROTOCOL_SEEDS,
                     "sweep": _SWEEP_SEEDS}[target.name]
            for text in texts:
                check_case(target, Case(text.encode(), ".toml", {}))


def run_target(name: str, examples: int, *, seed: int | None = None,
               deadline: float | None = DEADLINE, hard_limit: float = HARD_LIMIT,
               target: Target | None = None) -> Stats:
    """Fuzz one target with *examples* hypothesis examples.

    Returns the outcome counts (counted at each call of the reader).

    Raises
    ------
    ForeignFailure
        On the first input that breaks the contract (after hypothesis has
        shrunk it; the reproducer is in the exception's notes and printed by
        hypothesis as the "Falsifying example").
    """
    target = target or TARGETS[name]
    _warm_up(target)
    stats = Stats(name)
    strategy = target.strategy()

    @settings(max_examples=examples, database=None, report_multiple_bugs=False,
              deadline=None if deadline is None else dt.timedelta(seconds=deadline),
              suppress_health_check=list(HealthCheck), derandomize=False,
              phases=[Phase.explicit, Phase.generate, Phase.shrink], print_blob=True)
    @given(case=strategy)
    def fuzz(case: Case) -> None:
        check_case(target, case, stats, hard_limit=hard_limit)

    if seed is not None:
        fuzz = hypothesis_seed(seed)(fuzz)
    t0 = time.perf_counter()
    try:
        fuzz()
    finally:
        stats.seconds = time.perf_counter() - t0
    return stats


def _replay(args: argparse.Namespace) -> int:
    if args.target == "all":
        print("--replay needs one --target", file=sys.stderr)
        return 2
    path = Path(args.replay)
    case = Case(path.read_bytes(), path.suffix, json.loads(args.options))
    try:
        outcome = check_case(TARGETS[args.target], case)
    except ForeignFailure as exc:
        traceback.print_exception(exc, file=sys.stderr)
        return 1
    print(f"{args.target}: {outcome}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Command line: ``fuzz_readers.py --target T --examples N [--seed S]``."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--target", choices=[*TARGETS, "all"], default="all")
    ap.add_argument("--examples", type=int, default=1000, metavar="N",
                    help="hypothesis examples per target (default 1000)")
    ap.add_argument("--seed", type=int, default=None, metavar="S",
                    help="random seed (default: random)")
    ap.add_argument("--deadline", type=float, default=DEADLINE, metavar="SECONDS",
                    help=f"time one input may take (default {DEADLINE})")
    ap.add_argument("--replay", metavar="FILE", default=None,
                    help="run the target once on FILE (a saved reproducer) and report")
    ap.add_argument("--options", metavar="JSON", default="{}",
                    help="reader options for --replay, e.g. '{\"kind\": \"steady\"}'")
    args = ap.parse_args(argv)
    if args.replay is not None:
        return _replay(args)
    names = list(TARGETS) if args.target == "all" else [args.target]
    print(f"softbond reader fuzzing: {', '.join(names)}; {args.examples} examples each, "
          f"seed {args.seed}", flush=True)
    total = 0
    t0 = time.perf_counter()
    for name in names:
        try:
            stats = run_target(name, args.examples, seed=args.seed, deadline=args.deadline)
        except Exception as exc:  # ForeignFailure, or hypothesis' DeadlineExceeded/Flaky
            print(f"\nFAILED: target {name!r}: {type(exc).__name__}: {exc}", file=sys.stderr)
            traceback.print_exception(exc, file=sys.stderr)
            case = getattr(exc, "case", None)
            if case is not None:
                crash = Path(f"fuzz-crash-{name}{case.suffix}")
                crash.write_bytes(case.blob)
                print(f"\nReproducer written to {crash}; replay it with\n  python "
                      f"fuzz/fuzz_readers.py --target {name} --replay {crash} --options "
                      f"'{json.dumps(case.options)}'", file=sys.stderr)
            else:
                print("\nThe reproducer is the 'Failing test case' above (Case.blob, "
                      "Case.suffix, Case.options).", file=sys.stderr)
            return 1
        total += stats.total
        print(stats.line(), flush=True)
    print(f"total     {total:7d} inputs in {time.perf_counter() - t0:.1f} s; no foreign "
          "exception, no hang", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
