"""Reading measured data files: formats, units, and precise errors."""

from __future__ import annotations

import numpy as np
import pytest

from softbond.errors import DataFileError
from softbond.inputs.data import RelaxationData, SteadyData, read_data, read_relaxation, read_steady


def write(tmp_path, text, name="d.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


class TestFormats:
    def test_csv_with_bracket_units_and_comments(self, tmp_path):
        p = write(tmp_path, "# a comment\n\n# V0 = 0.37 mm/s\nt [ms], sigma [kPa], "
                            "sigma_err [kPa]\n0, 1.5, 0.01\n# mid comment\n250, 1.25, 0.02\n")
        d = read_relaxation(p)
        np.testing.assert_allclose(d.t, [0.0, 0.25])
        np.testing.assert_allclose(d.sigma, [1500.0, 1250.0])
        np.testing.assert_allclose(d.sigma_err, [10.0, 20.0])
        assert d.V0 == pytest.approx(3.7e-4)
        assert d.n == 2 and d.has_uncertainty

    def test_whitespace_with_underscore_units(self, tmp_path):
        p = write(tmp_path, "t_s   sigma_Pa\n0   100\n1.5 90\n", "d.txt")
        d = read_relaxation(p, V0="1 um/s")
        np.testing.assert_allclose(d.sigma, [100.0, 90.0])
        assert d.V0 == pytest.approx(1e-6)
        assert d.sigma_err is None

    def test_whitespace_with_bracket_units_containing_spaces(self, tmp_path):
        p = write(tmp_path, "V [mm/s]  sigma [kPa]\n0.1 1\n0.01 0.5\n", "s.txt")
        d = read_steady(p)
        np.testing.assert_allclose(d.V, [1e-4, 1e-5])
        np.testing.assert_allclose(d.sigma, [1000.0, 500.0])

    def test_units_from_arguments_override(self, tmp_path):
        p = write(tmp_path, "t,sigma\n0,2\n60,1\n")
        d = read_data(p, "relaxation", x_unit="min", stress_unit="MPa")
        np.testing.assert_allclose(d.t, [0.0, 3600.0])
        np.testing.assert_allclose(d.sigma, [2e6, 1e6])

    def test_datasets_are_frozen(self, tmp_path):
        d = read_relaxation(write(tmp_path, "t [s], sigma [Pa]\n0, 1\n1, 0.5\n"))
        with pytest.raises(ValueError):
            d.sigma[0] = 3.0
        with pytest.raises(AttributeError):
            d.V0 = 1.0
        assert list(d.to_dataframe().columns) == ["t_s", "sigma_Pa"]

    def test_array_constructors_validate(self):
        with pytest.raises(DataFileError, match="time must increase"):
            RelaxationData(np.array([0.0, 2.0, 1.0]), np.ones(3))
        with pytest.raises(DataFileError, match="must be > 0"):
            SteadyData(np.array([0.0, 1.0]), np.ones(2))


# (file text, the problem the message must state, the line it must name)
MALFORMED = {
    "non-numeric": ("t [s], sigma [kPa]\n0, 1\n1, abc\n", r"'abc' in column 'sigma' is not a "
                                                          "number", 3),
    "nan": ("t [s], sigma [kPa]\n0, 1\n1, nan\n2, 0.5\n", "must be finite", 3),
    "wrong-field-count": ("t [s], sigma [kPa]\n0, 1\n1, 0.9, 7\n", "expected 2 values", 3),
    "time-not-increasing": ("t [s], sigma [kPa]\n0, 1\n2, 0.9\n2, 0.8\n",
                            "time 2.0 is not greater than 2.0 on line 3", 4),
    "unknown-unit": ("t [s], sigma [kPascal]\n0, 1\n1, 0.9\n", "unknown unit 'kPascal'", 1),
    "wrong-dimension": ("t [s], sigma [mm]\n0, 1\n1, 0.9\n", "which is not a stress", 1),
    "time-with-velocity-unit": ("t [m/s], sigma [Pa]\n0, 1\n1, 0.9\n", "not a time", 1),
    "no-unit": ("t [s], sigma\n0, 1\n1, 0.9\n", "column 'sigma' has no unit", 1),
    "header-is-numbers": ("0, 1\n1, 0.9\n", "not a header", 1),
    "negative-uncertainty": ("t [s], sigma [Pa], err [Pa]\n0, 1, 0.1\n1, 0.9, -0.1\n",
                             "uncertainty", 3),
    "no-data": ("# only a comment\n", "no header and no data", None),
    "bad-V0": ("# V0 = 3 kPa\nt [s], sigma [Pa]\n0, 1\n1, 0.9\n", "not a velocity", 1),
}


@pytest.mark.parametrize("case", list(MALFORMED))
def test_malformed_file_names_file_line_and_problem(tmp_path, case):
    text, problem, line = MALFORMED[case]
    p = write(tmp_path, text, f"{case}.csv")
    with pytest.raises(DataFileError) as exc:
        read_relaxation(p)
    msg = str(exc.value)
    assert msg.startswith(str(p))
    if line is not None:
        assert msg.startswith(f"{p}:{line}:"), msg
    assert problem in msg


def test_steady_velocity_must_be_positive(tmp_path):
    p = write(tmp_path, "V [m/s], sigma [Pa]\n1e-3, 1\n0, 0.9\n")
    with pytest.raises(DataFileError, match=rf"{p.name}:3: velocity 0.0 must be > 0"):
        read_steady(p)


def test_too_few_points_for_the_free_parameters(tmp_path):
    d = read_relaxation(write(tmp_path, "t [s], sigma [Pa]\n0, 1\n1, 0.9\n"), V0=1e-3)
    with pytest.raises(DataFileError, match=r"2 data point.* but 3 free parameter"):
        d.check_enough(3)


# -- found by fuzz/fuzz_readers.py ------------------------------------------------------
BAD_UNITS = {
    # header unit -> what the message must say (each used to raise a foreign exception
    # or hang)
    "t (s": "unbalanced brackets",  # tokenize.TokenError
    "0**-1 s": "division by zero",  # ZeroDivisionError
    "10**10**10 s": "out of the floating-point range",  # a hang (a gigantic integer)
    "s**nan": "exponent is not finite",  # pint DimensionalityError
    "s*0": "not a positive multiple of s",  # parsed: every time 0
    "(-1 s)": "not a positive multiple of s",  # parsed: times negated
}


@pytest.mark.parametrize("unit", list(BAD_UNITS))
def test_malicious_units_are_data_file_errors(tmp_path, unit):
    p = write(tmp_path, "t, sigma [Pa]\n0, 1\n1, 0.5\n")
    with pytest.raises(DataFileError) as exc:
        read_relaxation(p, time_unit=unit)
    msg = str(exc.value)
    assert msg.startswith(f"{p}:1: ") and BAD_UNITS[unit] in msg, msg


def test_underscore_unit_that_does_not_parse(tmp_path):
    p = write(tmp_path, "t_0**-1 s, sigma_Pa\n0, 1\n1, 0.5\n")  # used to raise ZeroDivisionError
    with pytest.raises(DataFileError, match="column 't_0\\*\\*-1 s' has no unit"):
        read_relaxation(p)


def test_value_times_unit_beyond_float_range(tmp_path):
    # 1e306 kPa overflows to inf: used to warn (RuntimeWarning) and fail without the line
    p = write(tmp_path, "t [s], sigma [kPa]\n0, 1\n1, 1e306\n")
    with pytest.raises(DataFileError, match=r":3: 1e\+306 in column 'sigma' is beyond the "
                                            r"floating-point range in Pa"):
        read_relaxation(p)


def test_byte_order_mark_is_not_part_of_the_text(tmp_path):
    p = tmp_path / "bom.csv"  # Excel writes UTF-8 with a BOM; the comment used to be a header
    p.write_bytes("# from a spreadsheet\nt [s], sigma [Pa]\n0, 1\n1, 0.5\n".encode("utf-8-sig"))
    d = read_relaxation(p)
    np.testing.assert_allclose(d.sigma, [1.0, 0.5])


@pytest.mark.parametrize("header", ["t [s]  sigma (kg/(m*s^2))", "t [s], sigma (kg/(m*s^2))",
                                    "t [s]  sigma [kg/(m*s^2)]", "t [s], sigma [kg/(m*s^2)]"])
def test_units_with_parentheses_in_the_header(tmp_path, header):
    sep = "," if "," in header else " "
    p = write(tmp_path, f"{header}\n0{sep}1\n1{sep}0.5\n")  # used to lose the unit
    np.testing.assert_allclose(read_relaxation(p).sigma, [1.0, 0.5])


@pytest.mark.parametrize("line", [
    "t" + " " * 30000 + "x [s], sigma [Pa]",  # quadratic backtracking in the header pattern
    "t [s] " + "a (" * 10000,  # ... in the whitespace tokenizer
    "t [s] " + "_" * 30000 + "x",  # ... in the underscore-unit search
    "# V0 = 1" + " " * 30000 + "mm/s\nt [s], sigma [Pa]",  # ... in the V0 comment pattern
])
def test_long_lines_are_read_in_linear_time(tmp_path, line):
    import contextlib
    import time

    p = write(tmp_path, f"{line}\n0, 1\n1, 0.5\n")
    t0 = time.perf_counter()
    with contextlib.suppress(DataFileError):
        read_relaxation(p)
    assert time.perf_counter() - t0 < 0.5  # each took seconds (30 000 characters)


def test_missing_or_unreadable_data_file_is_a_data_file_error(tmp_path):
    # was a bare FileNotFoundError / IsADirectoryError, unlike the TOML readers
    with pytest.raises(DataFileError, match=r"nope\.csv: cannot read data file \(no such file\)"):
        read_relaxation(tmp_path / "nope.csv")
    with pytest.raises(DataFileError, match="cannot read data file"):
        read_relaxation(tmp_path)
