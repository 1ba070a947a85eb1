"""A parameter is met once per layer on its way down (issues 14, 24): ``--u-ws``
from ``softbond relax`` to the compiled steady-law kernel in at most 8 hops,
and ``--kappa`` from ``softbond simulate`` to the cohort solver's kernel, each
checked once.

The way down has three legs, each a call stack from :func:`softbond.cli.main`
(only softbond's own frames count; dataclasses' generated ``__init__`` does
not):

1. the flag becomes parameters: the stack when the
   :class:`~softbond.inputs.params.StrongBondParams` the kernel finally uses (the
   one with ``u_ws = 1.7``, held by the friction law) is validated, in its
   ``__post_init__``;
2. the parameters become the kernel's arguments: the stack when
   :data:`ARGUMENTS` is entered;
3. the call reaches the kernel: the stack at the first entry into the
   numba kernel :data:`KERNEL` (wrapped here in a Python function that
   records its caller's stack; the wrapper itself is not counted).

Each leg is at most :data:`MOST_HOPS` frames. A layer that only hands the
parameter on (a method that calls a module function of the same name, a
helper that calls the next helper) adds a hop and fails this test.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import softbond
from softbond.cli import main
from softbond.inputs.params import StrongBondParams

#: the most softbond frames on a leg, cli.main and the leg's end included
MOST_HOPS = 8
#: the compiled steady-law kernel (a numba dispatcher) and where it lives
KERNEL = ("softbond.steady._closed", "_closed_kernel")
#: the function that turns the parameters into the kernel's arguments
ARGUMENTS = ("softbond.steady._closed", "_kernel_args")
U_WS = 1.7
PACKAGE = str(Path(softbond.__file__).parent)


def _chain(frame) -> list[str]:
    """softbond frames from cli.main down to *frame*, as 'module:function'."""
    out = []
    while frame is not None:
        path = frame.f_code.co_filename
        if path.startswith(PACKAGE):
            rel = Path(path).relative_to(PACKAGE).with_suffix("").as_posix()
            out.append(f"{rel}:{frame.f_code.co_qualname}")
            if rel == "cli/__init__" and frame.f_code.co_name == "main":
                return out[::-1]
        frame = frame.f_back
    raise AssertionError(f"softbond.cli.main is not on the stack: {out[::-1]}")


def _kernel_params(frame) -> StrongBondParams | None:
    """The StrongBondParams a caller of the kernel holds (a friction law's)."""
    while frame is not None:
        for value in frame.f_locals.values():
            p = getattr(value, "params", value)
            if isinstance(p, StrongBondParams) and p.u_ws == U_WS:
                return p
        frame = frame.f_back
    return None


@pytest.fixture(scope="module")
def legs(tmp_path_factory):
    """Run ``softbond relax --u-ws 1.7`` and record the three legs."""
    import importlib

    kernel_module = importlib.import_module(KERNEL[0])
    compiled = getattr(kernel_module, KERNEL[1])
    made: dict[int, tuple[StrongBondParams, list[str]]] = {}
    found: dict[str, object] = {}

    def kernel(*args):
        if "kernel" not in found:
            caller = sys._getframe(1)
            found["kernel"] = _chain(caller)
            found["params"] = _kernel_params(caller)
        return compiled(*args)

    def profile(frame, event, arg):
        if event != "call":
            return
        code = frame.f_code
        if code.co_qualname == "StrongBondParams.__post_init__":
            p = frame.f_locals.get("self")
            if getattr(p, "u_ws", None) == U_WS:
                made[id(p)] = (p, _chain(frame))  # the object kept: its id stays its own
        elif code.co_name == ARGUMENTS[1] and "arguments" not in found \
                and frame.f_globals.get("__name__") == ARGUMENTS[0]:
            found["arguments"] = _chain(frame)

    out = tmp_path_factory.mktemp("hops") / "relax.csv"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(kernel_module, KERNEL[1], kernel)
        sys.setprofile(profile)
        try:
            status = main(["relax", "--u-ws", str(U_WS), "--n", "20", "--out", str(out)])
        finally:
            sys.setprofile(None)
    assert status == 0 and out.exists()
    assert "kernel" in found, f"{KERNEL[1]} was never called"
    assert "arguments" in found, f"{ARGUMENTS[1]} was never called"
    p = found["params"]
    assert p is not None and id(p) in made, "the kernel's parameters were not made from --u-ws"
    found["u_ws checks"] = len(made)
    return {"flag to parameters": made[id(p)][1], "parameters to kernel arguments":
            found["arguments"], "call to kernel": found["kernel"], "found": found}


@pytest.fixture(scope="module")
def legs_checks(legs):
    return legs["found"]


@pytest.mark.parametrize("leg", ["flag to parameters", "parameters to kernel arguments",
                                 "call to kernel"])
def test_u_ws_reaches_the_kernel_in_at_most_8_hops(legs, leg):
    chain = legs[leg]
    assert len(chain) <= MOST_HOPS, (f"--u-ws, {leg}: {len(chain)} hops (at most {MOST_HOPS}):\n  "
                                     + "\n  -> ".join(chain))


def test_the_legs_start_at_the_command_line(legs):
    # an independent check of the recording: each leg runs through the relax subcommand
    for name, chain in legs.items():
        if name == "found":
            continue
        assert chain[:3] == ["cli/__init__:main", "cli/__init__:_main", "cli/relax:run"], chain


def test_u_ws_is_checked_once(legs_checks):
    # one StrongBondParams made with u_ws = 1.7 is validated, once (the flag's
    # argparse type reads the number; the catalog row checks its range)
    assert legs_checks["u_ws checks"] == 1, legs_checks


# -- softbond simulate --kappa: the flag to the cohort solver's kernel ------------------
#: the cohort solver's compiled step, which takes kappa (argument KAPPA_ARG)
COHORT_KERNEL = ("softbond.dynamics._cohorts", "solve_step")
KAPPA_ARG = 13
KAPPA = 1e-3
PROTOCOL = """
preset = "base"
[initial]
state = "steady"
V_hat = 5.0
[[segment]]
kind = "hold"
duration = 0.5
"""


@pytest.fixture(scope="module")
def kappa_legs(tmp_path_factory):
    """Run ``softbond simulate --kappa 1e-3 --method direct`` and record where
    the catalog checks kappa and where the cohort kernel is first called."""
    import importlib

    from softbond.inputs.catalog import Quantity

    integrator = importlib.import_module("softbond.dynamics.integrator")
    cohorts = importlib.import_module(COHORT_KERNEL[0])
    compiled = getattr(cohorts, COHORT_KERNEL[1])
    found: dict[str, object] = {"checks": []}

    def kernel(*args):
        if "kernel" not in found:
            found["kernel"] = _chain(sys._getframe(1))
            found["kappa"] = args[KAPPA_ARG]
        return compiled(*args)

    def profile(frame, event, arg):
        if event == "call" and frame.f_code is Quantity.check.__code__:
            q = frame.f_locals.get("self")
            if getattr(q, "name", None) == "kappa" and frame.f_locals.get("value") == KAPPA:
                found["checks"].append(_chain(frame))

    tmp = tmp_path_factory.mktemp("hops-kappa")
    protocol, out = tmp / "p.toml", tmp / "sim.csv"
    protocol.write_text(PROTOCOL, encoding="utf-8")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(integrator._cohorts, COHORT_KERNEL[1], kernel)
        sys.setprofile(profile)
        try:
            status = main(["simulate", str(protocol), "--kappa", str(KAPPA), "--method",
                           "direct", "--quiet", "--out", str(out)])
        finally:
            sys.setprofile(None)
    assert status == 0 and out.exists()
    assert "kernel" in found, f"{COHORT_KERNEL[1]} was never called"
    return found


def test_kappa_flag_reaches_the_cohort_kernel(kappa_legs):
    assert kappa_legs["kappa"] == KAPPA  # the kernel runs with the flag's value
    chain = kappa_legs["kernel"]
    assert len(chain) <= MOST_HOPS, (f"--kappa, call to kernel: {len(chain)} hops (at most "
                                     f"{MOST_HOPS}):\n  " + "\n  -> ".join(chain))
    assert chain[:3] == ["cli/__init__:main", "cli/__init__:_main", "cli/simulate:run"], chain


def test_kappa_flag_is_checked_once_within_8_hops(kappa_legs):
    checks = kappa_legs["checks"]
    assert len(checks) == 1, "--kappa checked by the catalog " + str(len(checks)) + \
        " times:\n" + "\n\n".join("\n  -> ".join(c) for c in checks)
    assert len(checks[0]) <= MOST_HOPS, "\n  -> ".join(checks[0])
