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
@pytest.mark.slow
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


# -- whole commands (fuzz/fuzz_cli.py) ---------------------------------------------------
import fuzz_cli as fc  # noqa: E402

#: whole-command examples in the suite: a few hundred, ~10 ms of CPU each
CLI_EXAMPLES = 300


@pytest.mark.slow
def test_commands_survive_fuzzing():
    stats = fc.run_cli(CLI_EXAMPLES, seed=2026, deadline=DEADLINE * 3, script_every=150)
    assert stats.total >= 0.9 * CLI_EXAMPLES
    # both outcomes are reached, and only them (check_cli_case raises on anything else)
    assert stats.statuses[0] >= 0.05 * stats.total, stats.line()
    assert stats.statuses[2] >= 0.3 * stats.total, stats.line()
    assert set(stats.statuses) <= {0, 2, 3}
    assert stats.script_runs >= 1  # the console script agreed on a sample
    assert {"steady", "relax", "simulate", "fit"} <= set(stats.commands)


def _fails_with(monkeypatch, behaviour, needle):
    import softbond.cli as cli

    monkeypatch.setattr(cli, "_main", behaviour)
    with pytest.raises(fc.CliFailure, match=needle):
        fc.check_cli_case(fc.CliCase(("steady", "--v", "1")))


def test_cli_harness_fails_on_a_traceback(monkeypatch):
    def boom(argv):
        raise KeyError("x")
    _fails_with(monkeypatch, boom, "traceback KeyError")


def test_cli_harness_fails_on_a_refusal_without_the_error_line(monkeypatch):
    _fails_with(monkeypatch, lambda argv: 2, "without a 'softbond: error:' line")


def test_cli_harness_fails_on_another_exit_status(monkeypatch):
    _fails_with(monkeypatch, lambda argv: 1, "exit status 1")


def test_cli_harness_fails_on_a_foreign_warning(monkeypatch):
    def warns(argv):
        np.float64(1e308) * 10.0  # overflow: a RuntimeWarning
        return 0
    _fails_with(monkeypatch, warns, "foreign warning")


def test_cli_harness_fails_on_a_partial_file(monkeypatch):
    import sys
    from pathlib import Path

    def leaves(argv):
        Path("half.csv").write_text("t_hat\n")
        print("softbond: error: bad", file=sys.stderr)
        return 2
    _fails_with(monkeypatch, leaves, r"left \['half.csv'\] behind")


def test_cli_harness_fails_on_a_hang(monkeypatch):
    import softbond.cli as cli

    def sleeps(argv):
        try:
            time.sleep(5)
        except Exception:
            return 0
        return 0
    monkeypatch.setattr(cli, "_main", sleeps)
    t0 = time.perf_counter()
    with pytest.raises(fc.CliFailure, match="hang"):
        fc.check_cli_case(fc.CliCase(("steady",)), hard_limit=0.2)
    assert time.perf_counter() - t0 < 2
