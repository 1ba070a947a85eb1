"""A short fuzzing run of the file readers (the long run and the contract:
fuzz/README.md), and checks that the harness itself catches what it should."""

from __future__ import annotations

import dataclasses
import time
import types
import warnings

import numpy as np
import pytest

from softbond.errors import ConfigError, DataFileError

import fuzz_readers as fr

#: examples per target: a few hundred, about 20 s for the four on two cores
EXAMPLES = 300
#: per-input deadline here: the harness's 2 s would make a loaded CI machine
#: flaky (the slowest input takes ~1.4 s on a quiet one); real hangs took minutes
DEADLINE = 10.0


@pytest.mark.parametrize("target", list(fr.TARGETS))
def test_reader_survives_fuzzing(target):
    stats = fr.run_target(target, EXAMPLES, seed=2026, deadline=DEADLINE)
    # counted at each call of the reader; hypothesis may stop a few short
    assert stats.total >= 0.9 * EXAMPLES
    rejected = sum(stats.rejected.values())
    # the strategies reach both outcomes, and only the package's own errors
    assert stats.parsed >= 0.05 * stats.total and rejected >= 0.3 * stats.total, stats.line()
    assert set(stats.rejected) <= {"DataFileError", "ConfigError", "ParameterError"}


@pytest.mark.parametrize("target,text", [
    ("data", "t [ms], sigma [kPa], sigma_err [kPa]\n0, 1.5, 0.01\n250, 1.25, 0.02\n"),
    ("config", fr._CONFIG_SEEDS[0]),
    ("protocol", fr._PROTOCOL_SEEDS[0]),
    ("sweep", fr._SWEEP_SEEDS[2]),
])
def test_seed_files_parse(target, text):
    # the mutations start from valid files
    case = fr.Case(text.encode(), ".csv" if target == "data" else ".toml",
                   {"kind": "relaxation"} if target == "data" else {})
    assert fr.check_case(fr.TARGETS[target], case) == "parsed"


def _target(call, check=lambda result, options: None):
    return dataclasses.replace(fr.TARGETS["protocol"], call=call, check=check)


def test_harness_fails_on_a_foreign_exception():
    def call(path, options):
        if b"kappa" in path.read_bytes():
            raise KeyError("kappa")
        return fr.load_protocol(path)

    with pytest.raises(fr.ForeignFailure, match="foreign exception KeyError") as exc:
        fr.run_target("protocol", 100, seed=1, target=_target(call))
    assert b"kappa" in exc.value.case.blob  # the reproducer travels with the failure


@pytest.mark.parametrize("error,needle", [
    (ConfigError(""), "empty message"),
    (DataFileError("line 3: bad"), "does not name the file"),
])
def test_harness_fails_on_an_unhelpful_message(error, needle):
    def call(path, options):
        raise error

    with pytest.raises(fr.ForeignFailure, match=needle):
        fr.check_case(_target(call), fr.Case(b"", ".toml"))


def test_harness_fails_on_a_runtime_warning():
    def call(path, options):
        return np.float64(1e308) * 10.0  # overflow: a RuntimeWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the harness must turn it into an error itself
        with pytest.raises(fr.ForeignFailure, match="RuntimeWarning"):
            fr.check_case(_target(call), fr.Case(b"", ".toml"))


def test_harness_fails_on_a_hang():
    def call(path, options):
        try:
            time.sleep(5)
        except Exception:  # a reader's broad except must not swallow the alarm
            return None

    t0 = time.perf_counter()
    with pytest.raises(fr.ForeignFailure, match="hang"):
        fr.check_case(_target(call), fr.Case(b"", ".toml"), hard_limit=0.2)
    assert time.perf_counter() - t0 < 2


def test_harness_fails_on_a_broken_promise():
    x = np.array([0.0, 2.0, 1.0])  # time does not increase
    x.setflags(write=False)
    fake = types.SimpleNamespace(x=x, sigma=x, sigma_err=None, kind="relaxation", V0=None)
    target = dataclasses.replace(fr.TARGETS["data"], call=lambda path, options: fake)
    with pytest.raises(fr.ForeignFailure, match="increasing"):
        fr.check_case(target, fr.Case(b"", ".csv"))
