"""The one argument checker (softbond._checks) and the public API walked with
bad values: every numeric argument of every public function refuses strings,
None, complex numbers, arbitrary objects and NaN with a ParameterError that
names the argument, and accepts what numpy users pass."""

from __future__ import annotations

import math

import numpy as np
import pytest

import softbond as sb
from softbond._checks import as_real, as_real_array
from softbond.errors import DataFileError, ParameterError
from softbond.inputs.params import as_params

BAD = {"str": "abc", "None": None, "complex": 3 + 0j, "object": object(), "nan": math.nan,
       "complex_array": np.array([1 + 1j]), "bool": True, "dict": {"a": 1},
       # issue 27 item 11-12: a time span, an integer beyond the float range, nested
       # and object arrays, masked values (never silently unmasked)
       "timedelta": np.timedelta64(5, "s"), "huge_int": 10**400, "ragged": [[1.0, 2.0], [3.0]],
       "object_array": np.array([object(), 1.0], dtype=object),
       "masked": np.ma.masked_array([1.0, 2.0], mask=[False, True]),
       "masked_scalar": np.ma.masked}


# -- the checker itself --------------------------------------------------------------
@pytest.mark.parametrize("good", [2, 2.0, np.float32(2.0), np.int64(2), np.array(2.0),
                                  np.array(2)], ids=repr)
def test_as_real_accepts_real_scalars(good):
    v = as_real(good, "x")
    assert type(v) is float and v == 2.0


@pytest.mark.parametrize("bad", [*BAD.values(), [1.0], np.array([1.0, 2.0]), 10**400],
                         ids=[*BAD, "list", "array", "huge_int"])
def test_as_real_refuses_with_the_name(bad):
    with pytest.raises(ParameterError, match=r"^kappa \(stiffness ratio\) must be"):
        as_real(bad, "kappa", "stiffness ratio")


def test_as_real_ranges_say_what_is_allowed():
    with pytest.raises(ParameterError, match=r"dt must be finite and > 0; got 0.0"):
        as_real(0.0, "dt", positive=True, finite=True)
    with pytest.raises(ParameterError, match=r"f must be > 0 and < 1; got 1.0"):
        as_real(1, "f", lo=0, hi=1, lo_open=True, hi_open=True)
    assert as_real(math.inf, "t", positive=True) == math.inf


def test_complex_is_never_cast_to_real():
    with pytest.raises(ParameterError, match="complex"):
        as_real_array(np.array([1.0, 2.0 + 0j]), "x")
    with pytest.raises(ParameterError, match="complex"):
        as_real(3 + 0j, "x")


@pytest.mark.parametrize("good", [[1, 2], (1.0, 2.0), np.array([1, 2]), np.array([1.0, 2.0]),
                                  [np.float32(1), 2]], ids=repr)
def test_as_real_array_accepts_array_likes(good):
    a = as_real_array(good, "x")
    assert a.dtype == np.float64 and a.tolist() == [1.0, 2.0]


def test_as_real_array_accepts_a_pandas_series():
    pd = pytest.importorskip("pandas")
    a = as_real_array(pd.Series([1, 2, 3]), "x", lo=0)
    assert a.tolist() == [1.0, 2.0, 3.0]


@pytest.mark.parametrize("bad", [[1.0, "x"], [[1.0], [1.0, 2.0]], [None], ["1"],
                                 np.array(["a"]), np.array([True]), [object()],
                                 np.array(["2020-01-01"], dtype="datetime64[D]")],
                         ids=["str_in_list", "ragged", "None_in_list", "str_list", "str_array",
                              "bool_array", "object_in_list", "datetime"])
def test_as_real_array_refuses_non_reals(bad):
    with pytest.raises(ParameterError, match=r"^x must be"):
        as_real_array(bad, "x")


def test_as_params():
    assert as_params(None) == sb.StrongBondParams()
    with pytest.raises(ParameterError, match=r"params must be a softbond\.StrongBondParams"):
        as_params({"u_w": 1})


# -- the public API walked with bad values ---------------------------------------------
P = sb.StrongBondParams()
SYSTEM = sb.PhysicalSystem(sigma_star=1e3, V_star=1e-4, K_b=1e5,
                           molecular=sb.MolecularParameters(tau_w=1e-3))


def _relaxation():
    return sb.relax(5.0, P, t_end=5.0, n=20)


def _steady():
    return sb.steady_state([0.1, 1.0], P)


def _snapshot_sim():
    return sb.simulate([sb.slide(1.0, 2.0)], P, kappa=0.1, dt=0.05)


#: (label, call taking the bad value, the argument's name in the message)
CALLS = [
    ("e1", lambda b: sb.e1(b), "x"),
    ("g1", lambda b: sb.g1(b), "x"),
    ("e1_scaled", lambda b: sb.e1_scaled(b), "x"),
    ("g1_scaled", lambda b: sb.g1_scaled(b), "x"),
    ("k_scaled", lambda b: sb.k_scaled(b), "x"),
    ("e1_g1", lambda b: sb.e1_g1(b), "x"),
    ("steady_stress", lambda b: sb.steady_stress(b, P), "V_hat"),
    ("steady_state", lambda b: sb.steady_state(b, P), "V_hat"),
    ("steady_stress_slope", lambda b: sb.steady_stress_slope(b, P), "V_hat"),
    ("steady_stress_slope.rel_step", lambda b: sb.steady_stress_slope(1.0, P, rel_step=b),
     "rel_step"),
    ("steady_stress.params", lambda b: sb.steady_stress(1.0, b if b is not None else "x"),
     "params"),
    ("zero_velocity_slope.params",
     lambda b: sb.zero_velocity_slope(b if b is not None else "x"), "params"),
    ("stress_maximum.V_range", lambda b: sb.stress_maximum(P, V_range=(b, 1e3)), "V_range"),
    ("steady_extrema.V_range", lambda b: sb.steady_extrema(P, V_range=(1e-3, b)), "V_range"),
    ("steady_extrema.points_per_decade",
     lambda b: sb.steady_extrema(P, points_per_decade=b), "points_per_decade"),
    ("SteadyState.age_density", lambda b: _steady().age_density(b), "a_hat"),
    ("relax.V0_hat", lambda b: sb.relax(b, P), "V0_hat"),
    ("relax.t_end", lambda b: sb.relax(5.0, P, t_end=b, n=10), "t_end"),
    ("relax.n", lambda b: sb.relax(5.0, P, t_end=5.0, n=b), "n"),
    ("relax.times", lambda b: sb.relax(5.0, P, times=[0.0, b]), "times"),
    ("RelaxationResult.time_to_fraction", lambda b: _relaxation().time_to_fraction(b),
     "fraction"),
    ("RelaxationResult.sigma_at", lambda b: _relaxation().sigma_at(b), "t_hat"),
    ("RelaxationResult.V_at", lambda b: _relaxation().V_at(b), "t_hat"),
    ("RelaxationResult.summary", lambda b: _relaxation().summary(observation_times=(b,)),
     "observation_times"),
    ("RelaxationResult.summary.fractions", lambda b: _relaxation().summary(fractions=(b,)),
     "fractions"),
    ("BondFrictionLaw.state", lambda b: sb.BondFrictionLaw(P).state(b), "V_hat"),
    ("FrictionLaw.stress", lambda b: sb.FrictionLaw(lambda v: v).stress(b), "V_hat"),
    ("StrongBondParams", lambda b: sb.StrongBondParams(u_w=b), "u_w"),
    ("StrongBondParams.replace", lambda b: P.replace(gamma_hat=b), "gamma_hat"),
    ("slide.V_hat", lambda b: sb.slide(b, 1.0), "V_hat"),
    ("slide.duration", lambda b: sb.slide(1.0, b), "duration"),
    ("hold", lambda b: sb.hold(b), "duration"),
    ("simulate.kappa", lambda b: sb.simulate([sb.hold(1.0)], P, kappa=b), "kappa"),
    ("simulate.dt", lambda b: sb.simulate([sb.hold(1.0)], P, kappa=1.0, dt=b), "dt"),
    ("simulate.snapshot_times",
     lambda b: sb.simulate([sb.hold(1.0)], P, kappa=1.0, snapshot_times=[b]), "snapshot_times"),
    ("simulate.max_steps", lambda b: sb.simulate([sb.hold(1.0)], P, kappa=1.0, max_steps=b),
     "max_steps"),
    ("slide_hold_slide.V_hat", lambda b: sb.slide_hold_slide(b, [1.0], P, kappa=1.0), "V_hat"),
    ("slide_hold_slide.hold_times",
     lambda b: sb.slide_hold_slide(1.0, [1.0, b], P, kappa=1.0), "hold_times"),
    ("quasi_steady_validity.V_hat", lambda b: sb.quasi_steady_validity(b, 0.1, P), "V_hat"),
    ("quasi_steady_validity.dV_dt_hat",
     lambda b: sb.quasi_steady_validity(1.0, b, P), "dV_dt_hat"),
    ("relaxation_validity.kappa", lambda b: sb.relaxation_validity(_relaxation(), b), "kappa"),
    ("relaxation_validity.t_hat",
     lambda b: sb.relaxation_validity(_relaxation(), 0.1, t_hat=[1.0, b]), "t_hat"),
    ("PhysicalSystem.sigma_star", lambda b: sb.PhysicalSystem(sigma_star=b, V_star=1.0),
     "sigma_star"),
    ("PhysicalSystem.velocity_from_hat", lambda b: SYSTEM.velocity_from_hat(b), "V_hat"),
    ("PhysicalSystem.stress_from_hat", lambda b: SYSTEM.stress_from_hat(b), "sigma_hat"),
    ("PhysicalSystem.time_from_hat", lambda b: SYSTEM.time_from_hat(b), "t_hat"),
    ("PhysicalSystem.length_from_hat", lambda b: SYSTEM.length_from_hat(b), "x_hat"),
    ("PhysicalSystem.age_from_hat", lambda b: SYSTEM.age_from_hat(b), "a_hat"),
    ("PhysicalSystem.velocity_to_hat", lambda b: SYSTEM.velocity_to_hat(b), "V"),
    ("PhysicalSystem.stress_to_hat", lambda b: SYSTEM.stress_to_hat(b), "sigma"),
    ("PhysicalSystem.time_to_hat", lambda b: SYSTEM.time_to_hat(b), "t"),
    ("MolecularParameters", lambda b: sb.MolecularParameters(tau_w=b), "tau_w"),
    ("ConsistencyReport.rtol", lambda b: SYSTEM.consistency(P, rtol=b, warn=False), "rtol"),
    # issue 27 item 11: the protocol, the initial state, snapshot times, data, free names
    ("simulate.protocol", lambda b: sb.simulate(b, P, kappa=1e-2), "protocol"),
    ("simulate.protocol.list", lambda b: sb.simulate([sb.hold(1.0), b], P, kappa=1e-2),
     "protocol"),
    ("simulate.initial", lambda b: sb.simulate([sb.hold(1.0)], P, kappa=1.0, initial=b),
     "initial"),
    ("simulate.initial_V_hat", lambda b: sb.simulate([sb.hold(1.0)], P, kappa=1.0,
                                                     initial="steady", initial_V_hat=b),
     "initial_V_hat"),
    ("simulate.snapshot_times.whole",
     lambda b: sb.simulate([sb.hold(1.0)], P, kappa=1.0, snapshot_times=b), "snapshot_times"),
    ("simulate.tol", lambda b: sb.simulate([sb.hold(1.0)], P, kappa=1.0, tol=b), "tol"),
    ("RelaxationData.x", lambda b: sb.RelaxationData([0.0, b], [1.0, 2.0]), "time"),
    ("RelaxationData.sigma", lambda b: sb.RelaxationData([0.0, 1.0], [1.0, b]), "stress"),
    ("RelaxationData.sigma_err",
     lambda b: sb.RelaxationData([0.0, 1.0], [1.0, 2.0], [0.1, b]), "uncertainty"),
    ("RelaxationData.x.whole", lambda b: sb.RelaxationData(b, [1.0, 2.0]), "time"),
    ("RelaxationData.V0", lambda b: sb.RelaxationData([0.0, 1.0], [2.0, 1.0], V0=b), "V0"),
    ("SteadyData.x", lambda b: sb.SteadyData([1.0, b], [1.0, 2.0]), "velocity"),
    ("fit.free", lambda b: sb.fit(_DATA, b, params=P), "free"),
    ("fit.data", lambda b: sb.fit(b, ("sigma_star",), params=P), "data"),
    ("fit.n_starts", lambda b: sb.fit(_DATA, ("sigma_star",), params=P, n_starts=b),
     "n_starts"),
    ("fit.values", lambda b: sb.fit(_DATA, ("sigma_star",), params=P, values=b), "values"),
    ("fit.bounds", lambda b: sb.fit(_DATA, ("sigma_star",), params=P, bounds=b), "bounds"),
    ("fit.spread", lambda b: sb.fit(_DATA, ("sigma_star",), params=P, spread=b), "spread"),
    ("fit.seed", lambda b: sb.fit(_DATA, ("sigma_star",), params=P, seed=b), "seed"),
    ("fit.n_steps", lambda b: sb.fit(_DATA, ("sigma_star",), params=P, n_steps=b), "n_steps"),
    ("quasi_steady_validity.n_age", lambda b: sb.quasi_steady_validity(1.0, 0.1, P, n_age=b),
     "n_age"),
]

_DATA = sb.RelaxationData(np.linspace(0.0, 10.0, 12), np.linspace(1000.0, 500.0, 12),
                          V0=1e-3)

#: which bad values a call may legitimately accept (documented meanings)
ACCEPTS = {
    # None means "the default" for these arguments
    ("relax.t_end", "None"), ("steady_stress.params", "None"), ("MolecularParameters", "None"),
    ("zero_velocity_slope.params", "None"), ("simulate.initial_V_hat", "None-no"),
    ("RelaxationData.sigma_err", "None-no"), ("RelaxationData.V0", "None"),
    ("fit.values", "None"), ("fit.bounds", "None"), ("fit.n_steps", "None"),
    # a str is a quantity with a unit for the to_hat conversions ('abc' is refused
    # by the unit parser: still a ParameterError, checked below all the same)
}


@pytest.mark.parametrize("bad_name", list(BAD))
@pytest.mark.parametrize("label,call,arg", CALLS, ids=[c[0] for c in CALLS])
def test_public_api_refuses_bad_values_with_a_parameter_error(label, call, arg, bad_name):
    if (label, bad_name) in ACCEPTS:
        pytest.skip("None means the default here")
    bad = BAD[bad_name]
    # (a dataset reports a NaN point as a data problem, naming the point)
    kinds = (ParameterError, DataFileError) if label.startswith(("Relax", "Steady")) \
        else ParameterError
    with pytest.raises(kinds) as exc:
        call(bad)
    assert arg in str(exc.value), str(exc.value)


@pytest.mark.parametrize("value", [[0.5, 1.0], np.array([1, 2]), np.array(1.0)], ids=repr)
def test_public_api_accepts_what_numpy_users_pass(value):
    ref = sb.steady_stress(np.asarray(value, dtype=float), P)
    assert np.array_equal(sb.steady_stress(value, P), ref)
    r = _relaxation()
    assert np.array_equal(r.sigma_at(value), r.sigma_at(np.asarray(value, dtype=float)))
    assert np.array_equal(_steady().age_density(value)[0],
                          _steady().age_density(np.asarray(value, dtype=float))[0])


def test_public_api_accepts_a_pandas_series():
    pd = pytest.importorskip("pandas")
    s = pd.Series([0.5, 1.0, 2.0])
    assert np.array_equal(sb.steady_stress(s, P), sb.steady_stress(s.to_numpy(), P))
    assert np.array_equal(sb.e1(s), sb.e1(s.to_numpy()))


# -- issue 27 items 11-12, as reported -------------------------------------------------
_GEL_DATA = sb.RelaxationData([0.0, 1.0, 2.0, 3.0], [4.0, 3.0, 2.5, 2.2], V0=1e-3)

REPORTED = [
    ("simulate(None)", lambda: sb.simulate(None, kappa=1e-2), r"^protocol must be"),
    ("snapshot_times=5.0", lambda: sb.simulate([sb.hold(1.0)], P, kappa=1.0,
                                               snapshot_times=5.0), r"^snapshot_times must"),
    ("initial=array", lambda: sb.simulate([sb.hold(1.0)], P, kappa=1.0,
                                          initial=np.array(["steady", "rest"])),
     r"^initial must be one of"),
    ("fit(data, 5)", lambda: sb.fit(_GEL_DATA, 5), r"^free \(the parameters to fit\) must"),
    ("RelaxationData huge int", lambda: sb.RelaxationData([0, 10**400], [1, 2]),
     r"x \(time, s\) must be a real number; got an integer too large"),
    ("timedelta64 parameter", lambda: sb.StrongBondParams(u_w=np.timedelta64(5, "s")),
     r"^u_w .* must be a real number"),
    ("timedelta64 velocity", lambda: sb.steady_stress(np.timedelta64(5, "s")), r"^V_hat"),
    ("timedelta64 count", lambda: sb.relax(5.0, P, n=np.timedelta64(50)), r"^n \("),
    ("masked steady_stress", lambda: sb.steady_stress(np.ma.masked_array([1, 2], mask=[0, 1])),
     r"^V_hat .* masked array with 1 masked value"),
    ("masked RelaxationData", lambda: sb.RelaxationData(
        [0.0, 1.0, 2.0], np.ma.masked_array([3.0, 2.0, 1.0], mask=[0, 1, 0])),
     r"sigma \(stress, Pa\) must be unmasked"),
    ("masked element in a list", lambda: sb.steady_stress([1.0, np.ma.masked]),
     r"^V_hat .* masked value"),
]


@pytest.mark.parametrize("label,call,match", REPORTED, ids=[r[0] for r in REPORTED])
def test_reported_wrong_types_are_parameter_errors(label, call, match):
    with pytest.raises(ParameterError, match=match):
        call()


def test_a_masked_array_with_nothing_masked_is_its_data():
    v = np.ma.masked_array([0.5, 2.0], mask=[False, False])
    assert np.array_equal(sb.steady_stress(v, P), sb.steady_stress([0.5, 2.0], P))
    d = sb.RelaxationData(np.ma.masked_array([0.0, 1.0]), np.ma.masked_array([2.0, 1.0]))
    assert type(d.sigma) is np.ndarray and np.array_equal(d.sigma, [2.0, 1.0])
