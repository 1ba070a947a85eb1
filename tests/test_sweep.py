"""softbond.sweep: spec parsing, point-by-point equality, masks, resumption."""

from __future__ import annotations

import itertools
import json
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("dask")
pytest.importorskip("xarray")

import softbond as sb
from softbond import sweep as sw

RELAX_SPEC = """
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
           "event_t_hat", "tail_amplitude", "n_jumps", "first_jump_t_hat"]
times = [0.0, 1.0, 5.0]
fractions = [0.5, 0.1]
"""


def _spec(text: str, source: str = "spec.toml") -> sw.SweepSpec:
    return sw.parse_spec(text, source)


# -- spec ------------------------------------------------------------------------
@pytest.mark.parametrize("n_v0, n_t", [(1, 1), (4, 5), (32, 10), (64, 10), (100, 100),
                                        (1000, 1000)])
def test_default_chunks_balance_dask_cost_and_parallelism(n_v0, n_t):
    """The automatic chunk: at most ~2 s of estimated work, at least 16 chunks unless
    that makes chunks cheaper than 0.08 s; then a power of two of chunks, each worth
    at least 0.08 s (dask's 2.5-4 ms a task stays under 5%)."""
    s = _spec(f"""
preset = "base"
[grid]
V0 = {{ log = [0.5, 8.0, {n_v0}] }}
t_wsw = {{ linear = [1.5, 3.0, {n_t}] }}
[quantities.relaxation]
times = [1.0, 5.0]
""")
    per_point = sw.estimate_seconds(s) / s.n_points
    chunk_cost = s.chunk_size * per_point
    assert chunk_cost <= 2.0 + per_point
    if s.n_chunks < 16:
        # as many chunks as the sweep holds chunks of 0.08 s, rounded down to 2**k
        worth = s.n_points * per_point / 0.08
        assert s.n_chunks == (1 if worth < 2 else 2 ** int(np.log2(worth))), worth
        assert s.n_chunks == 1 or chunk_cost >= 0.08
    if (n_v0, n_t) == (32, 10):  # the benchmark's 320 relaxation points: 4 chunks of 80
        assert (s.n_chunks, s.chunk_size) == (4, 80)
    if (n_v0, n_t) == (1000, 1000):  # a large sweep: chunks of 2 s, more than 16
        assert s.n_chunks > 16 and abs(chunk_cost - 2.0) <= per_point


def test_a_missing_kappa_or_v0_is_suggested_from_the_preset_experiment():
    """The gelatin preset's block gives kappa (about 3.2e-8, the paper's gelatin) and
    its experiment V0: the message says so, and the spec with that value parses."""
    import re

    spec = """preset = "gelatin-5pct"
[grid]
u_s = [0.5, 1.0]
[quantities.reslide]
V_hat = 2.0
hold_times = [1.0, 10.0]
"""
    with pytest.raises(sb.ConfigError, match=r"fixed\.kappa: missing") as exc:
        _spec(spec)
    m = re.search(r"preset 'gelatin-5pct' has kappa = ([0-9.e+-]+)", str(exc.value))
    assert m, str(exc.value)
    system = sb.experiment("gelatin-5pct").system
    kappa = float(m.group(1))
    assert kappa == system.kappa and 2e-8 < kappa < 4e-8
    fixed = _spec(spec.replace("[grid]", f"[fixed]\nkappa = {kappa!r}\n[grid]"))
    assert fixed.fixed["kappa"] == kappa
    with pytest.raises(sb.ConfigError, match=r"has V0 = 1\.52"):
        _spec(spec.replace("[quantities.reslide]\nV_hat = 2.0\nhold_times = [1.0, 10.0]",
                           "[quantities.relaxation]\ntimes = [1.0]"))
    # a preset without a block suggests nothing it does not have
    with pytest.raises(sb.ConfigError) as exc:
        _spec(spec.replace("gelatin-5pct", "base"))
    assert "has kappa" not in str(exc.value)


def test_ranges_and_shape():
    s = _spec("""
[fixed]
V0 = 5.0
[grid]
u_s = { log = [0.1, 10.0, 3] }
t_wsw = { linear = [1.0, 2.0, 5] }
lambda_ws = [1.0, 2.0]
[quantities.relaxation]
outputs = ["decay_constant"]
""")
    assert s.dims == ("u_s", "t_wsw", "lambda_ws")
    assert s.shape == (3, 5, 2) and s.n_points == 30
    np.testing.assert_allclose(s.axes[0].values, [0.1, 1.0, 10.0], rtol=1e-15)
    assert s.axes[1].values == tuple(np.linspace(1.0, 2.0, 5))
    assert [a.spacing for a in s.axes] == ["log", "linear", "list"]
    # C order, u_s through u_ws = u_w/u_s at the point's u_w
    p, v0, _ = s.point(2 * 10 + 3 * 2 + 1)
    assert (p.u_ws, p.t_wsw, p.lambda_ws, v0) == (1.0 / 10.0, 1.75, 2.0, 5.0)
    bounds = [s.chunk_bounds(k) for k in range(s.n_chunks)]
    assert bounds[0][0] == 0 and bounds[-1][1] == 30
    assert all(a[1] == b[0] for a, b in itertools.pairwise(bounds))


def test_fixed_u_s_or_u_ws_with_u_w_on_the_grid():
    grid = "[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n"
    s = _spec("[bonds]\nu_s = 0.5\n" + grid)
    assert [s.point(i)[0].u_s for i in range(2)] == [0.5, 0.5]
    s = _spec("[bonds]\nu_ws = 4.0\n" + grid)
    assert [s.point(i)[0].u_ws for i in range(2)] == [4.0, 4.0]


def test_hash_depends_on_content_only():
    a = _spec(RELAX_SPEC, "a.toml")
    b = _spec(RELAX_SPEC.replace('title = "events"', 'title = "events"  # same'), "b.toml")
    c = _spec(RELAX_SPEC.replace("14.0]", "15.0]"))
    assert a.hash == b.hash != c.hash


@pytest.mark.parametrize("text, key", [
    ("[grid]\nu_w = [1.0]\n[quantities.relax]\n", "quantities.relax"),
    ("[grid]\nu_w = 1.0\n[quantities.steady]\nV_hat = [1.0]\n", "grid.u_w"),
    ("[grid]\nu_w = [-1.0]\n[quantities.steady]\nV_hat = [1.0]\n", "grid.u_w"),
    ("[grid]\nu_w = { log = [0.0, 1.0, 3] }\n[quantities.steady]\nV_hat = [1.0]\n",
     "grid.u_w.log[0]"),
    ("[grid]\nu_w = { linear = [1.0, 2.0, 0] }\n[quantities.steady]\nV_hat = [1.0]\n",
     "grid.u_w.linear[2]"),
    ("[grid]\nu_w = [1.0, 2.0]\n[quantities.relaxation]\n", "fixed.V0"),
    ("[bonds]\nu_s = 0.5\n[grid]\nu_ws = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n",
     "u_s"),
    ("[bonds]\nu_w = 2.0\n[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n",
     "grid.u_w"),
    ("[grid]\nkappa = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n", "grid.kappa"),
    ("[fixed]\nkappa = 0.1\n[grid]\nu_w = [1.0, 2.0]\n[quantities.reslide]\n",
     "quantities.reslide.V_hat"),
    ("[grid]\nu_w = [1.0, 2.0]\n[quantities.reslide]\nV_hat = 1.0\nhold_times = [1.0]\n",
     "fixed.kappa"),
    ("[grid]\nkappa = [0.1, -1.0]\n[quantities.reslide]\nV_hat = 1.0\nhold_times = [1.0]\n",
     "grid.kappa"),
    ("[fixed]\nkappa = 0.0\n[grid]\nu_w = [1.0]\n[quantities.reslide]\nV_hat = 1.0\n"
     "hold_times = [1.0]\n", "fixed.kappa"),
    ("[fixed]\nkappa = 0.1\n[grid]\nu_w = [1.0]\n[quantities.reslide]\nV_hat = 1.0\n",
     "quantities.reslide.hold_times"),
    ("[fixed]\nkappa = 0.1\n[grid]\nu_w = [1.0]\n[quantities.reslide]\nV_hat = 1.0\n"
     "hold_times = [1.0]\nhold_times_relax = [0.1]\n", "quantities.reslide.hold_times"),
    ("[fixed]\nkappa = 0.1\n[grid]\nu_w = [1.0]\n[quantities.reslide]\nV_hat = 1.0\n"
     "hold_times = [1.0, -2.0]\n", "quantities.reslide.hold_times[1]"),
    ("[fixed]\nkappa = 0.1\n[grid]\nu_w = [1.0]\n[quantities.reslide]\nV_hat = 1.0\n"
     "hold_times = [1.0, 1.0]\n", "quantities.reslide.hold_times"),
    ("[fixed]\nkappa = 0.1\n[grid]\nu_w = [1.0]\n[quantities.reslide]\nV_hat = 1.0\n"
     "hold_times = [1.0]\ndt = 0\n", "quantities.reslide.dt"),
    ("[fixed]\nkappa = 0.1\n[grid]\nu_w = [1.0]\n[quantities.reslide]\nV_hat = 1.0\n"
     "hold_times = [1.0]\nreslide_duration = 5.0\nreslide_duration_relax = 0.5\n",
     "quantities.reslide.reslide_duration"),
    ("[fixed]\nkappa = 0.1\n[grid]\nu_w = [1.0]\n[quantities.reslide]\nV_hat = 1.0\n"
     "hold_times = [1.0]\noutputs = ['peak']\n", "quantities.reslide.outputs"),
    ("[fixed]\nkappa = 0.1\n[grid]\nu_w = [1.0]\n[quantities.reslide]\nV_hat = 1.0\n"
     "hold_times = [1.0]\nhold = 3\n", "quantities.reslide.hold"),
    ("[fixed]\nkappa = 0.1\n[grid]\nu_w = [1.0]\n[quantities.reslide]\nV_hat = [1.0]\n"
     "hold_times = [1.0]\n", "quantities.reslide.V_hat"),
    ("[fixed]\nkappa = 0.1\n[grid]\nV0 = [1.0, 2.0]\n[quantities.reslide]\nV_hat = 1.0\n"
     "hold_times = [1.0]\n", "grid.V0"),
    ("[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\noutputs = ['x']\n",
     "quantities.steady.outputs"),
    ("[fixed]\nV0 = 5.0\n[grid]\nu_w = [1.0, 2.0]\n[quantities.relaxation]\n"
     "outputs = ['sigma_c']\n", "quantities.relaxation.times"),
    ("preset = 'nope'\n[grid]\nu_w = [1.0]\n[quantities.steady]\nV_hat = [1.0]\n",
     "preset: unknown preset 'nope'"),
    ("[grid]\nu_w = [1.0, 2.0]\n[quantities.steady]\nV_hat = [1.0]\n[plot]\nvariable = 'c'\n",
     "plot.variable"),
    ("[grid\n", "not valid TOML"),
])
def test_bad_specs_name_file_and_key(text, key):
    with pytest.raises(sb.ConfigError) as exc:
        _spec(text, "my.toml")
    msg = str(exc.value)
    assert msg.startswith("my.toml: ") and key in msg


def test_missing_spec_file(tmp_path):
    with pytest.raises(sb.ConfigError, match="no such spec file"):
        sw.load_spec(tmp_path / "none.toml")


# -- numbers ---------------------------------------------------------------------
def _expected_point(spec: sw.SweepSpec, index: int) -> dict:
    """The library's own point-by-point calls, written out independently."""
    idx = np.unravel_index(index, spec.shape)
    vals = {a.name: a.values[int(i)] for a, i in zip(spec.axes, idx, strict=True)}
    v0 = vals.pop("V0", spec.fixed.get("V0"))
    p = sb.StrongBondParams(**{k: v for k, v in spec.fixed.items()
                               if k not in ("V0", "kappa", "preset")})
    p = p.replace(**vals)
    out = {}
    if spec.steady is not None:
        s = sb.steady_state(np.asarray(spec.steady.V_hat), p)
        out.update(steady_sigma_hat=s.sigma_hat, bonds=s.bonds, weak_bonds=s.weak_bonds,
                   strong_bonds=s.strong_bonds)
    q = spec.relaxation
    r = sb.relax(v0, p)
    summ = r.summary(q.times, q.fractions)
    nan = float("nan")
    out.update(decay_constant=r.decay_constant, sigma0_hat=r.sigma0_hat,
               tail_amplitude=r.tail_amplitude, event_t_hat=r.event_t_hat,
               event=sw.EVENT_CODES[r.event], n_jumps=float(len(r.jumps)),
               first_jump_t_hat=r.jumps[0].t_hat if r.jumps else -1.0,
               sigma_c=np.array([nan if summ[f"sigma_at_{t:g}"] is None
                                 else summ[f"sigma_at_{t:g}"] for t in q.times]),
               time_to_fraction=np.array([nan if summ[f"time_to_{f:g}"] is None
                                          else summ[f"time_to_{f:g}"] for f in q.fractions]))
    return out


def test_grid_equals_point_by_point_calls(tmp_path):
    spec = _spec(RELAX_SPEC)
    ds = sw.run_sweep(spec, tmp_path / "s.nc")
    events = set()
    for index in range(spec.n_points):
        idx = dict(zip(spec.dims, np.unravel_index(index, spec.shape), strict=True))
        exp = _expected_point(spec, index)
        events.add(exp["event"])
        for name, want in exp.items():
            got = ds[name].isel(idx).values
            assert np.array_equal(got, want, equal_nan=True), (name, idx, got, want)
    # the grid covers both ways a relaxation ends: folds are jumped, no point is left
    # as an impasse (it used to be, at gamma_hat = 0, V0 = 2 and 4)
    assert events == {0, 1}
    assert ds.attrs["n_runaway"] > 0 and ds.attrs["n_impasse"] == 0
    jumped = ds.n_jumps.values > 0
    assert np.any(jumped) and np.all(ds.event.values[jumped] == 0)
    assert np.all((ds.first_jump_t_hat.values > 0) == jumped)
    assert np.all(ds.first_jump_t_hat.values[~jumped & (ds.event.values == 0)] == -1.0)
    assert ds.first_jump_t_hat.attrs["no_jump_value"] == -1.0
    # every masked value is explained by a non-zero event
    for name in ("sigma_c", "time_to_fraction"):
        masked = np.isnan(ds[name]).any(dim=[d for d in ds[name].dims if d not in spec.dims])
        assert not np.any(masked.values & (ds.event.values == 0))


def _raw_netcdf(path):
    """The file's variables (data, attributes) and global attributes, read by a reader
    other than xarray's: scipy's for netCDF-3, h5netcdf's for netCDF-4."""
    with open(path, "rb") as fh:
        magic = fh.read(4)
    def text(v):
        return v.decode() if isinstance(v, bytes) else v
    if magic[:3] == b"CDF":
        from scipy.io import netcdf_file

        with netcdf_file(path, "r", mmap=False) as f:
            return ({n: (v.data.copy(), {k: text(a) for k, a in v._attributes.items()})
                     for n, v in f.variables.items()},
                    {k: text(a) for k, a in f._attributes.items()})
    import h5netcdf

    with h5netcdf.File(path, "r") as f:
        return ({n: (f[n][...], {k: text(a) for k, a in f[n].attrs.items()})
                 for n in f.variables}, {k: text(a) for k, a in f.attrs.items()})


@pytest.mark.parametrize("fmt", ["netCDF-3", "netCDF-4"])
def test_file_has_fill_values_not_nan_and_round_trips(tmp_path, monkeypatch, fmt):
    if fmt == "netCDF-4":  # the format of datasets over NETCDF3_MAX_BYTES
        monkeypatch.setattr(sw.assembly, "NETCDF3_MAX_BYTES", 0)
    spec = _spec(RELAX_SPEC)
    ds = sw.run_sweep(spec, tmp_path / "s.nc")
    with open(tmp_path / "s.nc", "rb") as fh:
        assert fh.read(4) == (b"CDF\x02" if fmt == "netCDF-3" else b"\x89HDF")
    variables, attrs = _raw_netcdf(tmp_path / "s.nc")
    raw = variables["sigma_c"][0]
    assert variables["sigma_c"][1]["_FillValue"] == sw.FILL_VALUE
    assert attrs["spec_hash"] == spec.hash
    assert "[quantities.relaxation]" in attrs["spec_toml"]
    for name, (data, _) in variables.items():
        if data.dtype.kind == "f":
            assert not np.any(np.isnan(data)), name
    ev = variables["event"][0]
    assert list(variables["event"][1]["flag_values"]) == [0, 1, 2, 3, 4]
    assert np.any(raw == sw.FILL_VALUE)
    assert np.all((raw == sw.FILL_VALUE).any(axis=-1) <= (ev != 0))
    # a finished file is recognised as this spec's (no recomputation), in both formats
    assert sw.SweepRun(spec, tmp_path / "s.nc").is_up_to_date()
    back = sw.open_result(tmp_path / "s.nc")
    for name in ds.data_vars:
        assert np.array_equal(back[name].values, ds[name].values, equal_nan=True)
        assert back[name].attrs["long_name"] == ds[name].attrs["long_name"]
    assert back.u_s.attrs["units"] == "1" and back.V0.attrs["long_name"]
    assert not (tmp_path / "s.nc.parts").exists()


@pytest.mark.slow
def test_100x100_grid_on_two_local_workers(tmp_path):
    """10 000 relaxation summaries (c and sigma0) on a LocalCluster of 2 workers."""
    spec = _spec("""
[grid]
V0 = { log = [0.1, 10.0, 100] }
u_s = { log = [0.1, 1.0, 100] }
[quantities.relaxation]
outputs = ["decay_constant", "sigma0_hat"]
""")
    assert spec.n_points == 10_000
    t0 = time.perf_counter()
    with sw.open_client(n_workers=2) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        ds = sw.run_sweep(spec, tmp_path / "big.nc", client=client)
    elapsed = time.perf_counter() - t0
    print(f"100x100 sweep on 2 workers: {elapsed:.2f} s")
    c = np.empty(spec.shape)
    s0 = np.empty(spec.shape)
    for i, v0 in enumerate(spec.axes[0].values):
        for j, u_s in enumerate(spec.axes[1].values):
            p = sb.StrongBondParams().replace(u_s=u_s)
            c[i, j] = sb.zero_velocity_slope(p)
            s0[i, j] = sb.steady_stress(np.array([v0]), p)[0]
    assert np.array_equal(ds.decay_constant.values, c)
    assert np.array_equal(ds.sigma0_hat.values, s0)
    # and the closed forms are what relax() itself reports
    for i, j in [(0, 0), (50, 20), (99, 99), (7, 93)]:
        r = sb.relax(spec.axes[0].values[i], sb.StrongBondParams().replace(
            u_s=spec.axes[1].values[j]))
        assert (r.decay_constant, r.sigma0_hat) == (c[i, j], s0[i, j])


# -- resumption ------------------------------------------------------------------
def test_interrupted_run_resumes_without_recomputing(tmp_path):
    spec = _spec(RELAX_SPEC)
    out = tmp_path / "r.nc"
    first = sw.SweepRun(spec, out)
    it = first.iter_run()
    for _ in range(2):
        next(it)
    it.close()  # stop after two chunks
    assert first.computed == [0, 1]
    man = first.manifest()
    assert man["spec_hash"] == spec.hash and man["runs"][0]["status"] == "interrupted"
    assert not out.exists()

    second = sw.SweepRun(spec, out)
    ds = second.run()
    assert second.reused == 2
    assert second.computed == list(range(2, spec.n_chunks))
    ref = sw.run_sweep(spec, tmp_path / "ref.nc")
    for name in ref.data_vars:
        assert np.array_equal(ds[name].values, ref[name].values, equal_nan=True)


def test_parts_of_another_spec_are_refused(tmp_path):
    out = tmp_path / "r.nc"
    it = sw.SweepRun(_spec(RELAX_SPEC), out).iter_run()
    next(it)
    it.close()
    other = _spec(RELAX_SPEC.replace("14.0]", "15.0]"))
    with pytest.raises(sb.ConfigError, match="different spec"):
        next(sw.SweepRun(other, out).iter_run())
    ds = sw.run_sweep(other, out, fresh=True)
    assert float(ds.V0[-1]) == 15.0
    # a second identical call finds the file up to date and computes nothing
    run = sw.SweepRun(other, out)
    assert run.is_up_to_date()
    man_before = out.stat().st_mtime_ns
    sw.run_sweep(other, out)
    assert out.stat().st_mtime_ns == man_before


def test_log_records_each_chunk_once(tmp_path):
    spec = _spec(RELAX_SPEC)
    run = sw.SweepRun(spec, tmp_path / "l.nc")
    list(run.iter_run())
    entries = run.log()
    assert sorted(e["chunk"] for e in entries) == list(range(spec.n_chunks))
    man = json.loads((run.parts / "manifest.json").read_text())
    assert man["runs"][-1]["status"] == "complete"
    assert man["runs"][-1]["computed"] == spec.n_chunks


def test_heat_map_returns_figure(tmp_path):
    from matplotlib.figure import Figure

    from softbond.plotting import plot_sweep_map

    ds = sw.run_sweep(_spec(RELAX_SPEC), tmp_path / "p.nc")
    fig = plot_sweep_map(ds, "sigma_c", "V0", "u_s", select={"t_hat": 1.0})
    assert isinstance(fig, Figure)
    assert "t_hat = 1" in fig.axes[0].get_title()
    assert isinstance(plot_sweep_map(ds, "event", "V0", "u_s"), Figure)


# -- re-slide (time-dependent model) ---------------------------------------------------
RESLIDE_SPEC = """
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
"""


def _expected_reslide(spec: sw.SweepSpec, index: int, *, relax: bool = False):
    """slide_hold_slide at one grid point, its inputs written out independently."""
    idx = np.unravel_index(index, spec.shape)
    vals = {a.name: a.values[int(i)] for a, i in zip(spec.axes, idx, strict=True)}
    kappa = vals.pop("kappa", spec.fixed.get("kappa"))
    p = sb.preset("base").replace(**vals)
    holds = np.array(spec.reslide.hold_times)
    if relax:
        holds = holds / kappa
    return sb.slide_hold_slide(1.0, holds, p, kappa=kappa, reslide_duration=10.0, dt=0.1)


def test_reslide_grid_equals_point_by_point_calls(tmp_path):
    spec = _spec(RESLIDE_SPEC)
    assert spec.dims == ("kappa", "u_s") and spec.extra_coords()["hold_time"] == (1.0, 10.0)
    ds = sw.run_sweep(spec, tmp_path / "r.nc")
    for index in range(spec.n_points):
        idx = dict(zip(spec.dims, np.unravel_index(index, spec.shape), strict=True))
        r = _expected_reslide(spec, index)
        for name in ("peak_sigma_hat", "peak_minus_steady", "peak_delay_t_hat",
                     "hold_end_sigma_hat", "hold_end_strong_bonds"):
            got = ds[name].isel(idx).values
            assert np.array_equal(got, getattr(r, name)), (name, idx, got)
        assert np.array_equal(ds.interior_peak.isel(idx).values, r.interior_peak.astype(int))
        assert int(ds.reslide_event.isel(idx)) == 0
    assert ds.peak_sigma_hat.dims == ("kappa", "u_s", "hold_time")
    assert ds.reslide_event.dims == ("kappa", "u_s")
    assert ds.interior_peak.dtype == np.int8 and ds.reslide_event.dtype == np.int8
    for name in (*ds.data_vars, *ds.coords):
        assert ds[name].attrs["long_name"], name
    assert ds.peak_sigma_hat.attrs["units"] == "1"
    assert ds.hold_time.attrs["long_name"] == "hold duration t_h/tau_w"
    assert list(ds.reslide_event.attrs["flag_values"]) == [0, 3, 4]
    assert ds.attrs["n_reslide_completed"] == 4 and ds.attrs["n_reslide_solver_error"] == 0
    # the static friction grows with the hold, and with kappa (a stiffer block)
    assert np.all(ds.peak_sigma_hat.diff("hold_time") > 0)
    assert np.all(ds.peak_sigma_hat.diff("kappa") > 0)


def test_reslide_hold_times_in_relaxation_units_follow_kappa(tmp_path):
    text = RESLIDE_SPEC.replace("hold_times = [1.0, 10.0]", "hold_times_relax = [0.2, 1.0]")
    text = text.replace("u_s = [0.5, 0.66]\n", "").replace("outputs = [", "# outputs = [")
    text = text.replace('"hold_end_sigma_hat"', '# "hold_end_sigma_hat"')
    spec = _spec(text)
    assert spec.reslide.outputs == ("peak_sigma_hat", "peak_minus_steady", "interior_peak",
                                    "reslide_event")
    ds = sw.run_sweep(spec, tmp_path / "rr.nc")
    assert "relaxation" in ds.hold_time.attrs["long_name"]
    for i in range(spec.n_points):
        r = _expected_reslide(spec, i, relax=True)
        assert np.array_equal(ds.peak_sigma_hat.isel(kappa=i).values, r.peak_sigma_hat)
        assert np.array_equal(ds.peak_minus_steady.isel(kappa=i).values, r.peak_minus_steady)


def test_reslide_solver_error_is_an_event_with_fill_values(tmp_path, monkeypatch):
    real = sw.evaluate.slide_hold_slide

    def flaky(V_hat, holds, params, **kw):
        if kw["kappa"] == 1.0 and params.u_s == 0.5:
            raise sb.SolverError("step cannot be solved (test)")
        return real(V_hat, holds, params, **kw)

    monkeypatch.setattr(sw.evaluate, "slide_hold_slide", flaky)
    text = RESLIDE_SPEC.replace("dt = 0.1", "dt = 0.2")
    ds = sw.run_sweep(_spec(text), tmp_path / "e.nc")
    ev = ds.reslide_event.values
    assert ev.tolist() == [[0, 0], [3, 0]]
    assert np.all(np.isnan(ds.peak_sigma_hat.values[1, 0]))
    assert np.all(ds.interior_peak.values[1, 0] == -1)
    assert np.all(np.isfinite(ds.peak_sigma_hat.values[ev == 0]))
    assert ds.attrs["n_reslide_solver_error"] == 1
    assert "step cannot be solved" in ds.attrs["solver_errors"]
    variables, _ = _raw_netcdf(tmp_path / "e.nc")
    for name, (data, _) in variables.items():
        if data.dtype.kind == "f":
            assert not np.any(np.isnan(data)), name
    assert np.all(variables["peak_sigma_hat"][0][1, 0] == sw.FILL_VALUE)
    assert variables["peak_sigma_hat"][1]["_FillValue"] == sw.FILL_VALUE
    back = sw.open_result(tmp_path / "e.nc")
    assert np.array_equal(back.peak_minus_steady.values, ds.peak_minus_steady.values,
                          equal_nan=True)


def test_reslide_chunks_stay_small():
    grid = "[fixed]\nkappa = 0.1\n[grid]\nu_s = { log = [0.5, 1.0, 40] }\n" \
           "t_wsw = { linear = [1.0, 3.0, 40] }\n"
    q = "[quantities.reslide]\nV_hat = 1.0\nhold_times = [1, 10, 100]\n"
    steady = _spec(grid.replace("kappa = 0.1\n", "") + "[quantities.steady]\nV_hat = [1.0]\n")
    reslide = _spec(grid + q)
    # ~0.1 s a hold at dt = 0.01 here: a handful of points per 2 s task, not 100
    assert 2 <= reslide.chunk_size <= 20 < steady.chunk_size
    assert _spec(grid + q + "dt = 0.1\n").chunk_size > reslide.chunk_size
    # long-lived strong bonds (small u_s somewhere on the grid) cost more ...
    assert _spec(grid.replace("0.5, 1.0, 40", "0.1, 1.0, 40") + q).chunk_size \
        < reslide.chunk_size
    # ... and so does a longer re-slide (small kappa on the grid: 3 sigma0/(kappa V))
    small_k = _spec(grid.replace("[fixed]\nkappa = 0.1\n", "").replace(
        "[grid]\n", "[grid]\nkappa = [1e-3, 1e-1]\n") + q)
    assert small_k.chunk_size < reslide.chunk_size


def test_reslide_hash_and_plot(tmp_path):
    from matplotlib.figure import Figure

    from softbond.plotting import plot_sweep_map

    a = _spec(RESLIDE_SPEC)
    assert a.hash != _spec(RESLIDE_SPEC.replace("dt = 0.1", "dt = 0.05")).hash
    assert a.hash != _spec(RESLIDE_SPEC.replace("V_hat = 1.0", "V_hat = 2.0")).hash
    # specs without a re-slide keep the hash they had before it existed
    assert "reslide" not in _spec(RELAX_SPEC).to_dict()
    ds = sw.run_sweep(_spec(RESLIDE_SPEC.replace("dt = 0.1", "dt = 0.2")), tmp_path / "p.nc")
    for var in ("peak_minus_steady", "reslide_event", "interior_peak"):
        assert isinstance(plot_sweep_map(ds, var, "kappa", "u_s"), Figure)


EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("sweep_*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_specs_parse(path):
    spec = sw.load_spec(path)
    assert spec.n_points > 1 and spec.title
    opts = sw.plot_options(spec, sw.plot_table(spec))
    assert opts.variable in spec.variables()


@pytest.mark.parametrize("n", [0, -1, 100_000])
def test_local_cluster_size_is_checked_before_starting_it(n):
    # 100000 workers used to start (and had to be killed by hand)
    with pytest.raises(sb.ParameterError, match="n_workers must be between 1 and"), \
            sw.open_client(n_workers=n):
        pass


# -- found by fuzz/fuzz_readers.py ------------------------------------------------------
_STEADY_Q = "[quantities.steady]\nV_hat = [1.0]\n"
_RESLIDE_Q = "[quantities.reslide]\nV_hat = 1.0\nhold_times = [1.0]\n"


@pytest.mark.parametrize("text,key", [
    # TypeError / ValueError in plot_options
    ("plot = [1]\n[grid]\nu_w = [1.0, 2.0]\n" + _STEADY_Q, "plot: must be a table"),
    ("plot = 'ab'\n[grid]\nu_w = [1.0, 2.0]\n" + _STEADY_Q, "plot: must be a table"),
    ("[grid]\nu_w = [1.0, 2.0]\n" + _STEADY_Q + "[plot]\nvariable = ['a']\n",
     "plot.variable: must be a name"),
    ("[grid]\nu_w = [1.0, 2.0]\n" + _STEADY_Q + "[plot]\nselect = 5.0\n",
     "plot.select: must be a table"),
    # OverflowError
    ("[fixed]\nV0 = 1" + "0" * 400 + "\n[grid]\nu_w = [1.0]\n[quantities.relaxation]\n",
     "fixed.V0: must be finite"),
    # a hang / MemoryError (np.linspace with 10**12 points)
    ("[grid]\nu_w = { linear = [1.0, 2.0, 1000000000000] }\n" + _STEADY_Q,
     "grid.u_w.linear[2]: num must be an integer from 1 to 100000"),
    # RuntimeWarning and NaN values (stop - start overflows)
    ("[grid]\ngamma_hat = { linear = [-1e308, 1e308, 3] }\n" + _STEADY_Q,
     "grid.gamma_hat.linear: the range from -1e+308 to 1e+308 overflows"),
])
def test_fuzzed_specs_are_config_errors(text, key):
    with pytest.raises(sb.ConfigError) as exc:
        _spec(text, "fuzzed.toml")
    msg = str(exc.value)
    assert msg.startswith("fuzzed.toml: ") and key in msg, msg


@pytest.mark.parametrize("bonds", [
    "",  # ZeroDivisionError: kappa * V_hat rounds to 0 in the cost estimate
    "u_ws = 1e200\ntau_ws = 1e-200\n",  # ... and u_s tau_ws rounds to 0
])
def test_reslide_cost_estimate_survives_extreme_values(bonds):
    text = (f"[bonds]\n{bonds}[fixed]\nkappa = 1e-200\n[grid]\nu_w = [1.0, 2.0]\n"
            f"{_RESLIDE_Q.replace('1.0', '1e-200', 1)}")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        spec = _spec(text)
    assert spec.chunk_size >= 1 and spec.reslide.V_hat == 1e-200
