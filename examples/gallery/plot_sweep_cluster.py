"""
A parameter sweep on a (local) cluster
======================================

:mod:`softbond.sweep` maps the model over a grid of parameters and writes
an xarray Dataset to netCDF. A spec is TOML text (or a file); the work is cut
into chunks that run on a dask cluster — here a LocalCluster of two worker
processes on this machine; give :func:`softbond.sweep.open_client` a
scheduler address (``tcp://HOST:8786``) to use a real cluster instead.

The worker processes start by re-importing the main script, so a script
that starts a cluster keeps that under ``if __name__ == "__main__":``.
"""

import tempfile
from pathlib import Path

from softbond.plotting import plot_sweep_map
from softbond.sweep import open_client, parse_spec, run_sweep

spec = parse_spec("""
preset = "base"
[fixed]
V0 = 5.0

[grid]
u_s = { log = [0.2, 1.0, 8] }
t_wsw = { linear = [1.0, 3.0, 6] }

[quantities.relaxation]
outputs = ["decay_constant", "sigma0_hat", "event"]
""")

if __name__ == "__main__":
    out = Path(tempfile.mkdtemp()) / "sweep.nc"
    with open_client(n_workers=2) as client:
        ds = run_sweep(spec, out, client=client)
    print(ds)

# %%
# The decay constant c = lim σ̂0/V̂ of the late tail over the grid (grey
# cells: no value, e.g. an impasse; see the ``event`` variable):
if __name__ == "__main__":
    fig = plot_sweep_map(ds, "decay_constant", "u_s", "t_wsw")
