"""``softbond stability`` through the installed console script."""

from __future__ import annotations

import io

import numpy as np
import pytest

import softbond as sb
from test_docs import documented_columns
from test_stability import kappa_c_ode

from clitools import run_cli


def _table(text: str) -> np.ndarray:
    return np.genfromtxt(io.StringIO(text), delimiter=",", names=True)


def test_table_to_stdout_against_the_independent_characteristic_function():
    r = run_cli("stability", "--v", "1", "8", "--preset", "base", "--gamma-hat", "0",
                "--kappa", "0.01")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0] == ("V_hat,sigma_hat,slope,kappa_c,omega_c,period_hat,"
                                        "crossings,stable")
    d = _table(r.stdout)
    k_ref, w_ref = kappa_c_ode(8.0, sb.StrongBondParams(gamma_hat=0.0), (2.0, 5.0))
    assert d["kappa_c"][1] == pytest.approx(k_ref, rel=1e-6)
    assert d["omega_c"][1] == pytest.approx(w_ref, rel=1e-6)
    assert d["period_hat"][1] == pytest.approx(2 * np.pi / w_ref, rel=1e-6)
    # V = 1 sits on a rising branch: stable at every stiffness
    assert d["kappa_c"][0] == 0.0 and np.isnan(d["omega_c"][0])
    assert d["stable"].tolist() == [1, 0]  # 0.01 < kappa_c(8) = 0.0242


@pytest.mark.slow
def test_quasi_steady_criterion_and_si_columns_with_a_physical_preset(tmp_path):
    out, png = tmp_path / "st.csv", tmp_path / "map.png"
    r = run_cli("stability", "--v-range", "0.2", "2", "9", "--preset", "gelatin-5pct",
                "--u-ws", "3.3333333333333335", "--t-wsw", "2", "--tau-ws", "0.5",
                "--lambda-ws", "3", "--out", out, "--plot", png)
    assert r.returncode == 0, r.stderr
    assert r.stdout == ""
    d = _table(out.read_text())
    p = sb.StrongBondParams(u_ws=1 / 0.3)
    h = 1e-5  # the slope by central differences of the steady law's quadrature route
    slope = (sb.steady_stress(d["V_hat"] * (1 + h), p, method="quadrature")
             - sb.steady_stress(d["V_hat"] * (1 - h), p, method="quadrature")) \
        / (2 * h * d["V_hat"])
    assert np.array_equal(d["kappa_c"] > 0, slope < 0)
    system = sb.experiment("gelatin-5pct").system
    np.testing.assert_allclose(d["K_b_c_Pa_per_m"], d["kappa_c"] * system.K_b / system.kappa,
                               rtol=1e-12)
    np.testing.assert_allclose(d["V_m_per_s"], d["V_hat"] * system.V_star, rtol=1e-12)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*tmp*"))


@pytest.mark.parametrize("args,needle", [
    (["stability", "--v", "0"], "V_hat"),
    (["stability", "--v", "1", "--u-w", "0"], "u_w"),
    (["stability", "--v", "1", "--kappa", "-1"], "--kappa"),
    (["stability", "--v", "1", "--plot", "map.txt"], "--plot"),
    (["stability"], "--v"),
])
def test_bad_input_exits_2_without_traceback(args, needle, tmp_path):
    r = run_cli(*args, cwd=tmp_path)
    assert r.returncode == 2
    assert needle in r.stderr and "Traceback" not in r.stderr
    assert not list(tmp_path.iterdir())  # no partial file


@pytest.mark.slow
def test_table_columns_are_as_documented(tmp_path):
    always, other = documented_columns("stability")
    r = run_cli("stability", "--v", "1", "8", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0].split(",") == always
    r = run_cli("stability", "--v", "1", "--preset", "gelatin-5pct", "--kappa", "1e-8",
                cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0].split(",") == always + other
