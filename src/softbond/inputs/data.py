"""Measured data: relaxation curves σ(t) and steady friction curves σ(V).

A data file is CSV (commas) or whitespace-separated text with one header
line naming the columns, optional comment lines starting with ``#`` and
blank lines. The columns are, in order, the abscissa (time for relaxation
data, sliding velocity for steady friction data), the shear stress, and
optionally the stress's standard uncertainty (one standard deviation, same
kind of unit as the stress). Units come from the header, in brackets or
after an underscore (``t [s], sigma [kPa], sigma_err [kPa]`` or ``t_s sigma_Pa``),
or from the ``*_unit`` arguments, which override the header. A relaxation file
may give the pull velocity before the stop in a comment ``# V0 = 0.37 mm/s``
(a whole file: :func:`read_relaxation`'s Examples).

Every problem raises :class:`~softbond.errors.DataFileError` whose message
starts with ``FILE:LINE:`` and says what is wrong. Datasets are frozen and
hold SI values (s, m/s, Pa). Given arrays must be real numbers (else a
ParameterError naming the field); masked points are refused, neither unmasked
(they would be fitted) nor dropped unasked: ``m = np.ma.getmaskarray(sigma);
RelaxationData(t[~m], sigma[~m])`` drops them.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._checks import as_float_array
from .._progress import counted_lines
from .._results import ResultRepr
from ..errors import DataFileError, ParameterError, SoftbondWarning
from ._pint import (
    DIMENSIONS,
    MAX_QUANTITY_LENGTH,
    QuantitySyntaxError,
    describe,
    parse_quantity,
    registry,
    to_si,
)

__all__ = [
    "KINDS",
    "RelaxationData",
    "SteadyData",
    "read_data",
    "read_relaxation",
    "read_steady",
]

#: Data kinds and their abscissa: (column role, dimension, SI unit).
KINDS = {
    "relaxation": ("time", "time", "s"),
    "steady": ("velocity", "velocity", "m/s"),
}

# (linear-time patterns: no two adjacent quantifiers that can match the same
# characters, so a long run of spaces cannot make them backtrack quadratically)
_META = re.compile(r"^#\s*(V0|V_0|v0)\s*[=:]\s*(.+)$")
# name [unit] or name (unit); a unit in parentheses may hold parentheses itself
_BRACKET = re.compile(r"^(?P<name>[^\[\(]*)(?:\[(?P<square>[^\]]*)\]|\((?P<round>.*)\))\s*$")


def _frozen(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class _Dataset(ResultRepr):
    x: NDArray[np.float64]
    sigma: NDArray[np.float64]
    sigma_err: NDArray[np.float64] | None = None
    source: str = "<array>"
    name: str = ""

    def __post_init__(self) -> None:
        role, _, unit = KINDS[self.kind]
        # real numbers only (ParameterError naming the field); masked points refused
        x = as_float_array(self.x, f"{self.source}: x", f"{role}, {unit}")
        s = as_float_array(self.sigma, f"{self.source}: sigma", "stress, Pa")
        if x.ndim != 1 or s.shape != x.shape:
            raise DataFileError(f"{self.source}: {role} and stress must be 1-D arrays of one "
                                f"length; got shapes {x.shape} and {s.shape}")
        if x.size == 0:
            raise DataFileError(f"{self.source}: no data points")
        for label, a in ((role, x), ("stress", s)):
            if not np.all(np.isfinite(a)):
                i = int(np.flatnonzero(~np.isfinite(a))[0])
                raise DataFileError(f"{self.source}: point {i + 1}: {label} is {a[i]!r}")
        object.__setattr__(self, "x", _frozen(x))
        object.__setattr__(self, "sigma", _frozen(s))
        if self.sigma_err is not None:
            e = as_float_array(self.sigma_err, f"{self.source}: sigma_err",
                               "stress uncertainty, Pa")
            if e.shape != x.shape:
                raise DataFileError(f"{self.source}: uncertainty has shape {e.shape}, "
                                    f"expected {x.shape}")
            if not np.all(np.isfinite(e) & (e > 0)):
                i = int(np.flatnonzero(~(np.isfinite(e) & (e > 0)))[0])
                raise DataFileError(f"{self.source}: point {i + 1}: stress uncertainty must be "
                                    f"finite and > 0; got {e[i]!r} Pa")
            object.__setattr__(self, "sigma_err", _frozen(e))
        if not self.name:
            object.__setattr__(self, "name", Path(self.source).stem if self.source != "<array>"
                               else self.kind)

    kind = "relaxation"

    @property
    def n(self) -> int:
        """Number of data points."""
        return int(self.x.size)

    @property
    def has_uncertainty(self) -> bool:
        """True when per-point stress uncertainties were given."""
        return self.sigma_err is not None

    def check_enough(self, n_free: int) -> None:
        """Raise :class:`DataFileError` if there are not more points than *n_free*."""
        if self.n <= n_free:
            raise DataFileError(f"{self.source}: {self.n} data point(s) but {n_free} free "
                                f"parameter(s); a fit needs more points than free parameters")

    def columns(self) -> dict[str, NDArray[np.float64]]:
        name = "t_s" if self.kind == "relaxation" else "V_m_per_s"
        out = {name: self.x, "sigma_Pa": self.sigma}
        if self.sigma_err is not None:
            out["sigma_err_Pa"] = self.sigma_err
        return out

    def to_dataframe(self):
        """The points as a :class:`pandas.DataFrame` in SI units."""
        from .._results import require_pandas

        pd = require_pandas()

        df = pd.DataFrame({k: np.asarray(v) for k, v in self.columns().items()})
        df.attrs.update({"kind": self.kind, "source": self.source, "name": self.name})
        return df


@dataclass(frozen=True)
class RelaxationData(_Dataset):
    """A measured stress relaxation after the puller stops at t = 0.

    Attributes
    ----------
    x : ndarray
        Time since the stop, s, >= 0 and strictly increasing (also ``.t``).
    sigma : ndarray
        Shear stress, Pa.
    sigma_err : ndarray or None
        Standard uncertainty of the stress, Pa, > 0; None if not given.
    V0 : float, str or None
        Pull velocity before the stop, m/s, > 0 (a string with a unit such
        as ``"0.37 mm/s"`` or a pint Quantity is converted); None if not
        known (give it to the fit then).
    source : str
        File the data came from (used in messages).
    name : str
        Short label (file stem by default).
    """

    V0: float | None = None
    kind = "relaxation"

    def __post_init__(self) -> None:
        super().__post_init__()
        t = self.x
        _check_time_order(t, lambda i: f"{self.source}: point {i + 1}",
                          lambda i: f"{t[i]!r} s", "the previous {} s")
        if self.V0 is not None:
            # a string with a unit ("0.37 mm/s"), a pint Quantity or m/s
            v0 = to_si(self.V0, "velocity", f"{self.source}: V0")
            if not (math.isfinite(v0) and v0 > 0):
                raise DataFileError(f"{self.source}: V0 (pull velocity before the stop) must "
                                    f"be finite and > 0 m/s; got {self.V0!r}")
            object.__setattr__(self, "V0", v0)

    @property
    def t(self) -> NDArray[np.float64]:
        """Time since the stop, s."""
        return self.x


@dataclass(frozen=True)
class SteadyData(_Dataset):
    """A measured steady friction curve σ(V).

    Attributes
    ----------
    x : ndarray
        Steady sliding velocity, m/s, > 0 (also ``.V``); any order.
    sigma : ndarray
        Steady friction stress, Pa.
    sigma_err : ndarray or None
        Standard uncertainty of the stress, Pa, > 0; None if not given.
    source, name : str
        Origin and label.
    """

    kind = "steady"

    def __post_init__(self) -> None:
        super().__post_init__()
        if np.any(self.x <= 0):
            i = int(np.flatnonzero(self.x <= 0)[0])
            raise DataFileError(f"{self.source}: point {i + 1}: velocity {self.x[i]!r} m/s "
                                "must be > 0")

    @property
    def V(self) -> NDArray[np.float64]:
        """Steady sliding velocity, m/s."""
        return self.x


# -- reading -----------------------------------------------------------------

@dataclass
class _Column:
    name: str
    unit: str | None
    factor: float = field(default=1.0)


def _split_header(text: str, csv: bool) -> list[str]:
    if csv:
        return [c.strip() for c in text.split(",")]
    return _whitespace_tokens(text)


def _whitespace_tokens(text: str) -> list[str]:
    """Split a whitespace-separated header into column tokens.

    A token is a name followed by a unit in brackets (``sigma [kPa]``,
    ``sigma (kg/(m*s^2))``; spaces allowed before and inside the brackets),
    a bracketed unit alone, or any other run of non-space characters. A
    scanner rather than a regular expression, so that it stays linear in
    the line's length (a pattern backtracks quadratically over a long line
    of unclosed brackets).
    """
    n = len(text)
    close = [n] * (n + 1)  # close[i]: end of the bracket opened at i (n if it never closes)
    next_square = n
    for i in range(n - 1, -1, -1):
        if text[i] == "]":
            next_square = i
        elif text[i] == "[":
            close[i] = next_square
    depth_open: list[int] = []
    for i, ch in enumerate(text):
        if ch == "(":
            depth_open.append(i)
        elif ch == ")" and depth_open:
            close[depth_open.pop()] = i
    tokens, i = [], 0
    while i < n:
        if text[i].isspace():
            i += 1
            continue
        j = i
        while j < n and not text[j].isspace() and text[j] not in "[(":
            j += 1
        k = j
        while k < n and text[k].isspace():
            k += 1
        end = None
        if k < n and text[k] in "[(" and close[k] < n:
            end = close[k] + 1  # name, spaces, [unit]
        if end is None:
            end = i
            while end < n and not text[end].isspace():
                end += 1
        tokens.append(text[i:end].strip())
        i = end
    return tokens


def _parse_name(token: str) -> _Column:
    m = _BRACKET.match(token)
    if m:
        unit = m.group("square") if m.group("square") is not None else m.group("round")
        return _Column(m.group("name").strip() or token, unit.strip())
    if "_" in token:
        # sigma_err_kPa -> name sigma_err, unit kPa; t_s -> t, s; sigma_err -> no unit
        # (the candidates grow from the right; none longer than a unit can be)
        parts = token.split("_")
        cand = ""
        for k in range(len(parts) - 1, 0, -1):
            cand = parts[k] if k == len(parts) - 1 else f"{parts[k]}_{cand}"
            if len(cand) > MAX_QUANTITY_LENGTH:
                break
            if cand and _is_unit(cand):
                return _Column("_".join(parts[:k]), cand)
        return _Column(token, None)
    return _Column(token, None)


def _is_unit(text: str) -> bool:
    """True if *text* is a unit name or expression (``"kPa"``, ``"mm/s"``)."""
    import pint

    try:
        q = parse_quantity(text)
    except QuantitySyntaxError:
        return False
    return isinstance(q, pint.Quantity) and not q.unitless and q.magnitude == 1


def _check_stress_sign(sigma, src: str, lines, name: str) -> None:
    """Refuse a stress column with no positive value; warn about negative ones.

    The model's stress (friction, or relaxing toward zero) is >= 0: a file of
    negative stresses has the other sign convention and would "fit" to a
    curve that never meets it; a few negative values near zero are noise.
    """
    if sigma.size and not np.any(sigma > 0):
        raise DataFileError(f"{src}:{lines[0]}: no stress in column {name!r} is > 0; the "
                            "model's stress is positive (friction opposes the sliding): "
                            "check the sign convention")
    neg = np.flatnonzero(sigma < 0)
    if neg.size:
        warnings.warn(f"{src}: {neg.size} of {sigma.size} stresses are negative (first on line "
                      f"{lines[neg[0]]}); the model's stress is >= 0, so they can only be "
                      "noise around zero", SoftbondWarning, stacklevel=4)


def _unit_factor(unit: str, dimension: str, where: str, column: str) -> float:
    """SI value of one *unit*: a finite number > 0, or a DataFileError."""
    import pint

    dims, si = DIMENSIONS[dimension]
    text = f"1 {unit.strip()}"
    try:
        q = parse_quantity(text)
    except QuantitySyntaxError as exc:
        raise DataFileError(f"{where}: unknown unit {unit!r} in column {column!r} ({exc}; "
                            f"expected a {dimension} unit such as {si!r})") from None
    if not isinstance(q, pint.Quantity) or q.unitless:
        raise DataFileError(f"{where}: column {column!r} has unit {unit!r}, which is not a "
                            f"{dimension} but a plain number (expected units of {si})")
    if q.dimensionality != registry().get_dimensionality(dims):
        raise DataFileError(f"{where}: column {column!r} has unit {unit!r}, which is not a "
                            f"{dimension} but a {describe(q)} (expected units of {si})")
    try:
        factor = to_si(text, dimension, column)
    except ParameterError as exc:
        raise DataFileError(f"{where}: column {column!r}: unit {unit!r}: {exc}") from None
    if not factor > 0:
        raise DataFileError(f"{where}: column {column!r}: unit {unit!r} is not a positive "
                            f"multiple of {si} (1 {unit} = {factor!r} {si})")
    return factor


def _read_text(path: str | os.PathLike[str]) -> str:
    src = str(path)
    try:
        return Path(path).read_text(encoding="utf-8-sig")  # a byte-order mark is no text
    except UnicodeDecodeError as exc:
        raise DataFileError(f"{src}: not a UTF-8 text file ({exc.reason} at byte "
                            f"{exc.start})") from None
    except FileNotFoundError:
        raise DataFileError(f"{src}: cannot read data file (no such file)") from None
    except OSError as exc:  # a directory, no permission
        raise DataFileError(f"{src}: cannot read data file: {exc.strerror or exc}") from None


def _header(s: str, src: str, lineno: int, role: str, csv: bool) -> list[_Column]:
    tokens = _split_header(s, csv)
    if len(tokens) not in (2, 3) or any(not t for t in tokens):
        raise DataFileError(
            f"{src}:{lineno}: header must name 2 or 3 columns ({role}, stress, "
            f"optional stress uncertainty); found {len(tokens)}: {s!r}")
    try:
        [float(t) for t in tokens]
        numeric = True
    except ValueError:
        numeric = False
    if numeric:
        raise DataFileError(f"{src}:{lineno}: the first line is numbers, not a header; "
                            f"name the columns, e.g. 't [s], sigma [Pa]'")
    return [_parse_name(t) for t in tokens]


def _row(s: str, src: str, lineno: int, header: list[_Column], csv: bool) -> list[float]:
    fields = [f.strip() for f in (s.split(",") if csv else s.split())]
    if len(fields) != len(header):
        raise DataFileError(f"{src}:{lineno}: expected {len(header)} values "
                            f"({', '.join(c.name for c in header)}), found {len(fields)}")
    vals = []
    for f, col in zip(fields, header, strict=True):
        try:
            v = float(f)
        except ValueError:
            raise DataFileError(f"{src}:{lineno}: {f!r} in column {col.name!r} is not a "
                                "number") from None
        if not math.isfinite(v):
            raise DataFileError(f"{src}:{lineno}: {f!r} in column {col.name!r}: values "
                                "must be finite numbers")
        vals.append(v)
    return vals


def _scan(raw: str, src: str, role: str, delimiter: str | None, progress: bool) -> dict:
    """The header, rows (with their line numbers) and ``# V0`` line of a file (a bar)."""
    header: list[_Column] | None = None
    header_line = v0_line = 0
    csv = False
    v0: str | None = None
    rows: list[list[float]] = []
    row_lines: list[int] = []
    for lineno, line in counted_lines(raw, f"reading {Path(src).name}", progress):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = _META.match(s)
            if m:
                if v0 is not None:
                    raise DataFileError(f"{src}:{lineno}: a second '# V0' line (the first is "
                                        f"line {v0_line}): which pull velocity is meant is "
                                        "ambiguous; keep one, or pass V0 (--V0)")
                v0, v0_line = m.group(2).strip(), lineno
            continue
        if header is None:
            csv = ("," in s) if delimiter is None else delimiter == ","
            header, header_line = _header(s, src, lineno, role, csv), lineno
            continue
        rows.append(_row(s, src, lineno, header, csv))
        row_lines.append(lineno)
    if header is None:
        raise DataFileError(f"{src}: no header and no data (only comments or blank lines)")
    if not rows:
        raise DataFileError(f"{src}:{header_line}: header but no data rows")
    return {"header": header, "header_line": header_line, "rows": rows,
            "row_lines": np.asarray(row_lines), "v0": v0, "v0_line": v0_line}


def _read(path: str | os.PathLike[str], kind: str, x_unit: str | None,
          stress_unit: str | None, delimiter: str | None, progress: bool) -> dict[str, Any]:
    if kind not in KINDS:
        raise ParameterError(f"kind must be one of {', '.join(KINDS)}; got {kind!r}")
    role, x_dim, _ = KINDS[kind]
    src = str(path)
    f = _scan(_read_text(path), src, role, delimiter, progress)
    header, rows, lines_arr = f["header"], f["rows"], f["row_lines"]
    where = f"{src}:{f['header_line']}"
    units = [x_unit, stress_unit, stress_unit]
    dims = [x_dim, "stress", "stress"]
    factors = []
    for i, col in enumerate(header):
        unit = units[i] if units[i] is not None else col.unit
        if unit is None:
            flag = f"{role}_unit" if i == 0 else "stress_unit"
            raise DataFileError(f"{where}: column {col.name!r} has no unit; write it in the "
                                f"header (e.g. '{col.name} [{DIMENSIONS[dims[i]][1]}]') or pass "
                                f"{flag}")
        factors.append(_unit_factor(unit, dims[i], where, col.name))
    with np.errstate(over="ignore"):
        a = np.asarray(rows, dtype=np.float64) * np.asarray(factors)
    if not np.all(np.isfinite(a)):  # a finite number times a large unit
        i, j = (int(k) for k in np.argwhere(~np.isfinite(a))[0])
        raise DataFileError(f"{src}:{lines_arr[i]}: {rows[i][j]!r} in column "
                            f"{header[j].name!r} is beyond the floating-point range in "
                            f"{DIMENSIONS[dims[j]][1]}")
    err = a[:, 2] if len(header) == 3 else None
    if err is not None and np.any(err <= 0):
        i = int(np.flatnonzero(err <= 0)[0])
        raise DataFileError(f"{src}:{lines_arr[i]}: stress uncertainty "
                            f"{rows[i][2]!r} in column {header[2].name!r} must be > 0")
    x = a[:, 0]
    if kind == "relaxation":
        _check_time_order(x, lambda i: f"{src}:{lines_arr[i]}", lambda i: repr(rows[i][0]),
                          "{} on line " + "{}", lines=lines_arr)
    elif np.any(x <= 0):
        i = int(np.flatnonzero(x <= 0)[0])
        raise DataFileError(f"{src}:{lines_arr[i]}: velocity {rows[i][0]!r} must be > 0")
    _check_stress_sign(a[:, 1], src, lines_arr, header[1].name)
    out: dict[str, Any] = {"x": x, "sigma": a[:, 1], "sigma_err": err, "source": src}
    if kind == "relaxation" and f["v0"] is not None:
        try:
            out["V0"] = to_si(f["v0"], "velocity", "V0")
        except ParameterError as exc:
            raise DataFileError(f"{src}:{f['v0_line']}: {exc}") from None
        if not out["V0"] > 0:
            raise DataFileError(f"{src}:{f['v0_line']}: V0 must be > 0; got {f['v0']!r}")
    return out


def read_relaxation(path: str | os.PathLike[str], *, time_unit: str | None = None,
                    stress_unit: str | None = None, V0: Any = None,
                    delimiter: str | None = None, progress: bool = False) -> RelaxationData:
    """Read a stress-relaxation file: time since the stop, stress, [uncertainty].

    Parameters
    ----------
    path : path-like
        The file (format: see the module docstring).
    time_unit, stress_unit : str, optional
        Units of the columns (pint syntax: ``"ms"``, ``"kPa"``); override the
        header's. The uncertainty column takes the stress unit.
    V0 : float or str, optional
        Pull velocity before the stop: m/s, or a string with a unit
        (``"0.37 mm/s"``). Overrides a ``# V0 = ...`` comment in the file.
    delimiter : {None, ",", " "}
        Force CSV (``","``) or whitespace; default: CSV if the header has a comma.
    progress : bool
        Show a bar on stderr while a long file (over 50 000 lines) is read.

    Returns
    -------
    RelaxationData
        In SI units (s, Pa; V0 in m/s).

    Raises
    ------
    DataFileError
        Naming the file, the line and the problem.

    Examples
    --------
    >>> import pathlib, tempfile, softbond as sb
    >>> path = pathlib.Path(tempfile.mkdtemp(), "relax.csv")
    >>> _ = path.write_text("# V0 = 0.37 mm/s\\nt [s], sigma [kPa]\\n0, 0.43\\n10, 0.14\\n")
    >>> d = sb.read_relaxation(path); path.unlink(); path.parent.rmdir()
    >>> d.t, d.sigma, d.V0   # in SI: s, Pa, m/s
    (array([ 0., 10.]), array([430., 140.]), 0.00037)
    """
    d = _read(path, "relaxation", time_unit, stress_unit, delimiter, progress)
    if V0 is not None:
        try:
            d["V0"] = to_si(V0, "velocity", "V0")
        except ParameterError as exc:
            raise DataFileError(f"{path}: {exc}") from None
    return RelaxationData(**d)


def read_steady(path: str | os.PathLike[str], *, velocity_unit: str | None = None,
                stress_unit: str | None = None, delimiter: str | None = None,
                progress: bool = False) -> SteadyData:
    """Read a steady friction file: sliding velocity, stress, [uncertainty].

    Parameters are as for :func:`read_relaxation` (``velocity_unit`` for the
    first column). Velocities must be > 0; any order.

    Returns
    -------
    SteadyData
        In SI units (m/s, Pa).
    """
    return SteadyData(**_read(path, "steady", velocity_unit, stress_unit, delimiter, progress))


def read_data(path: str | os.PathLike[str], kind: str, *, x_unit: str | None = None,
              stress_unit: str | None = None, V0: Any = None,
              delimiter: str | None = None, progress: bool = False) -> RelaxationData | SteadyData:
    """Read a data file of *kind* ``"relaxation"`` or ``"steady"`` (*x_unit*: the unit of
    the first column, time or velocity; *progress*: a bar on stderr for a long file)."""
    if kind == "relaxation":
        return read_relaxation(path, time_unit=x_unit, stress_unit=stress_unit, V0=V0,
                               delimiter=delimiter, progress=progress)
    if kind == "steady":
        if V0 is not None:
            raise ParameterError("V0 applies to relaxation data only")
        return read_steady(path, velocity_unit=x_unit, stress_unit=stress_unit,
                           delimiter=delimiter, progress=progress)
    raise ParameterError(f"kind must be one of {', '.join(KINDS)}; got {kind!r}")


def _check_time_order(t: np.ndarray, where, shown, previous: str, lines=None) -> None:
    """DataFileError unless the times *t* (s) start at >= 0 and increase.

    *where(i)* names point i in the message (``file: point 3`` or
    ``file:12``), *shown(i)* its time as written; *previous* words the point
    before a decrease (``{}`` for its time and, with *lines*, its line).
    """
    if t[0] < 0:
        raise DataFileError(f"{where(0)}: time {shown(0)} is negative; time counts from the "
                            "stop, t >= 0")
    i = _first_not_increasing(t)
    if i is not None:
        before = previous.format(shown(i), *(() if lines is None else (lines[i],)))
        raise DataFileError(f"{where(i + 1)}: time {shown(i + 1)} is not greater than "
                            f"{before} (time must increase)")


def _first_not_increasing(t: np.ndarray) -> int | None:
    """Index i of the first pair with t[i+1] <= t[i], or None if t increases."""
    bad = np.flatnonzero(np.diff(t) <= 0)
    return int(bad[0]) if bad.size else None
