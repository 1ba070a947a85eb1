"""``softbond figures``: the paper's Figs 1-6 with data files and a report."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from .._results import format_csv
from ..errors import ParameterError
from ..params import PAPER_GAMMA_HAT, StrongBondParams
from . import _common


def register(sub) -> None:
    p = sub.add_parser(
        "figures",
        help="reproduce the paper's Figs 1-7: plots, data, report",
        description="Writes DIR/fig1.png ... fig6.png (the parametric study), their data "
                    "DIR/fig1.csv ... fig6.csv (long format curve,t_hat,sigma_hat), "
                    "DIR/fig7.png and fig7.csv (the gelatin relaxation in seconds and "
                    "pascals) and DIR/report.md stating, per figure, the paper's claim and "
                    "what the model gives.",
    )
    p.add_argument("--out", metavar="DIR", default="figures",
                   help="output directory (created if missing; default ./figures)")
    p.add_argument("--gamma-hat", type=_common.real, default=PAPER_GAMMA_HAT, metavar="X",
                   help="chain friction gamma_hat for every curve (default 0.1895, the "
                        "paper's only printed value)")
    p.add_argument("--n", type=_common.positive_int, default=400, metavar="N",
                   help="output times per curve (default 400)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    StrongBondParams(gamma_hat=args.gamma_hat)  # validate before any work
    if not args.out.strip():
        raise ParameterError("--out: empty directory name")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out: {str(out)!r} exists and is not a directory")
    if not out.parent.exists():
        raise ParameterError(f"--out: parent directory {str(out.parent)!r} does not exist")

    # made before the work so that an unwritable place fails at once; removed
    # again if the run fails or is interrupted before writing anything into it
    created = not out.exists()
    try:
        out.mkdir(exist_ok=True)
    except OSError as exc:
        raise ParameterError(f"--out: cannot create directory {str(out)!r} "
                             f"({exc.strerror})") from None
    try:
        return _make(out, args)
    except BaseException:
        if created:
            with contextlib.suppress(OSError):
                out.rmdir()  # only if still empty
        raise


def _make(out: Path, args: argparse.Namespace) -> int:
    """Compute and write the figures into the existing directory *out*."""
    from ..paper import paper_figures, report_markdown
    from ..plotting import plot_relaxation

    def progress(done: int, total: int) -> None:
        print(f"softbond figures: {done}/{total} computed", file=sys.stderr, flush=True)

    figs = paper_figures(args.gamma_hat, n=max(args.n, 2), progress=progress)
    for f in figs:
        fig = plot_relaxation(list(f.results), f.labels,
                              title=f"Fig {f.number}: {f.title} "
                                    rf"($\hat\gamma$ = {args.gamma_hat:g})")
        _common.save_figure(fig, str(out / f"fig{f.number}.png"))
        _common.emit_csv(format_csv(f.long_table()), str(out / f"fig{f.number}.csv"))
    from ..paper import gelatin_figure, gelatin_report_markdown

    g7 = gelatin_figure(n=max(args.n, 2))
    fig = plot_relaxation([g7.result], ["gelatin 5% on glass, V0 = 0.37 mm/s"],
                          title="Fig 7: gelatin 5% on glass (paper's fitted parameters)",
                          time_label="time since stop t [s]", stress_label=r"stress $\sigma$ [kPa]",
                          time_scale=g7.experiment.system.t_star,
                          stress_scale=g7.experiment.system.sigma_star / 1e3)
    _common.save_figure(fig, str(out / "fig7.png"))
    _common.emit_csv(format_csv(g7.table()), str(out / "fig7.csv"))
    report = report_markdown(figs, args.gamma_hat) + "\n" + gelatin_report_markdown(g7)
    _common.emit_csv(report + "\n", str(out / "report.md"))
    for f in figs:
        verdict = "holds" if f.holds else "does not hold"
        print(f"Fig {f.number} ({f.title}): paper's trend {verdict}", file=sys.stderr)
    print(f"softbond figures: wrote {out}/fig1..fig7.png/.csv and report.md",
          file=sys.stderr)
    return 0
