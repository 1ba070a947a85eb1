"""``softbond figures``: the paper's Figs 1-7 (and Fig 8) with data files and a report."""

from __future__ import annotations

import argparse
import contextlib
import multiprocessing
import signal
import sys
from pathlib import Path

from .._results import format_csv
from ..errors import ParameterError
from ..inputs.params import PAPER_GAMMA_HAT, StrongBondParams
from . import _common

EPILOG = """\
exit status: 0 when every curve relaxed; 1 when some curves run away (their
V0_hat lies on a velocity-weakening branch of the steady law, as every
V0_hat = 5 curve does with --gamma-hat 0): those curves are named on stderr
and in report.md, a figure none of whose curves relaxes is not drawn (no
empty figures), and everything else is written as usual; 2 on bad arguments
(nothing written).
"""

HELP = "reproduce the paper's Figs 1-7 (and Fig 8, the full model): plots, data, report"
DESCRIPTION = ("Writes DIR/fig1 ... fig6 (the parametric study) as plots and data "
               "(figN.csv, long format curve,t_hat,sigma_hat,V_hat,branch), fig7 (the "
               "gelatin relaxation in seconds and pascals), fig8 (full-model stops at "
               "kappa = 1e-2, 1e-3, 1e-4 against the quasi-steady curve, with "
               "fig8.csv holding max abs(delta sigma)/sigma0 against kappa) and "
               "DIR/report.md stating, per figure, the paper's claim, the numbers "
               "and the verdict.")  # one paragraph: FORMATTER prints it as it stands
FORMATTER = argparse.RawDescriptionHelpFormatter

#: largest --n: the CSV files hold every curve at --n times (17 curves), and
#: writing them is the cost that grows with it (about 1 s per 10,000 on a 2-core
#: machine; 20,000 gives about 25 MB of CSV)
MAX_N = 20_000
#: curves written at --n times (Figs 1-6 and Fig 7), and bytes per CSV row
_CURVES, _ROW_BYTES = 17, 68


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", metavar="DIR", default="figures",
                   help="output directory (created if missing; default ./figures)")
    p.add_argument("--gamma-hat", type=_common.real, default=PAPER_GAMMA_HAT, metavar="X",
                   help="chain friction gamma_hat for Figs 1-6 (default 0.1895, the "
                        "paper's only printed value)")
    p.add_argument("--n", type=_common.positive_int, default=400, metavar="N",
                   help=f"output times per curve in the CSV files (default 400, at most "
                        f"{MAX_N})")
    p.add_argument("--format", choices=("png", "pdf", "svg"), default="png",
                   help="figure file format (default png)")
    p.add_argument("--full-model", action=argparse.BooleanOptionalAction, default=True,
                   help="make Fig 8 (three full-model runs, about 5 s of CPU, the dearest "
                        "in a second process while Figs 1-7 are drawn; default on)")


def run(args: argparse.Namespace) -> int:
    StrongBondParams(gamma_hat=args.gamma_hat)  # validate before any work
    if args.n > MAX_N:
        rows = _CURVES * args.n
        raise ParameterError(
            f"--n: {args.n} output times per curve would write {rows:.3g} CSV rows (about "
            f"{rows * _ROW_BYTES / 1e6:.3g} MB); allowed: at most {MAX_N} (the figures "
            "themselves do not depend on --n)")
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


def _say(text: str) -> None:
    print(f"softbond figures: {text}", file=sys.stderr, flush=True)


def _make(out: Path, args: argparse.Namespace) -> int:
    """Compute and write the figures into the existing directory *out*."""
    from ..convergence import FIG8_KAPPAS

    ext = args.format
    # Fig 8's full-model runs (about as much work as drawing Figs 1-7) go to a
    # second process at once, and run while this one computes and draws Figs 1-7
    background = _Background(FIG8_KAPPAS) if args.full_model else None
    try:
        return _make_all(out, args, ext, background)
    finally:
        if background is not None:
            background.close()


def _make_all(out: Path, args: argparse.Namespace, ext: str, background) -> int:
    from ..paper import gelatin_figure, gelatin_report_markdown, paper_figures, report_markdown
    from ..plotting.paper import plot_paper_figure

    figs = paper_figures(args.gamma_hat, n=max(args.n, 2),
                         progress=lambda d, t: _say(f"Figs 1-6: {d}/{t} computed"))
    written = []
    for f in figs:
        relaxed = f.relaxed
        if relaxed:
            fig = plot_paper_figure([r for _, r in relaxed], [lab for lab, _ in relaxed],
                                    title=f"Fig {f.number}: {f.tex_title} "
                                          rf"($\hat\gamma = {args.gamma_hat:g}$)")
            _save(fig, out / f"fig{f.number}.{ext}")
            _common.emit_csv(format_csv(f.long_table()), str(out / f"fig{f.number}.csv"))
            written.append(f"fig{f.number}")
    g7 = gelatin_figure(n=max(args.n, 2))
    sysm = g7.experiment.system
    fig = plot_paper_figure([g7.result], [r"gelatin 5% on glass, $V_0 = 0.37$ mm/s"],
                            title="Fig 7: gelatin 5% on glass (the paper's fitted parameters)",
                            time_label=r"time since the stop $t$ [s]",
                            stress_label=r"stress $\sigma$ [kPa]",
                            time_scale=sysm.t_star, stress_scale=sysm.sigma_star / 1e3,
                            time_unit="s")
    _save(fig, out / f"fig7.{ext}")
    _common.emit_csv(format_csv(g7.table()), str(out / "fig7.csv"))
    written.append("fig7")
    rows, tail = [g7.verdict_row()], [gelatin_report_markdown(g7)]
    if args.full_model:
        cmp = _fig8(out, ext, background)
        rows.append(cmp.verdict_row())
        tail.append(cmp.report_markdown())
        written.append("fig8")
    report = "\n".join([report_markdown(figs, args.gamma_hat, tuple(rows)), *tail])
    _common.emit_csv(report + "\n", str(out / "report.md"))
    runaway = False
    for f in figs:
        _say(f"Fig {f.number} ({f.title}): {f.verdict}: {f.headline}")
        runaway |= bool(f.runaways)
    _say(f"Fig 7 (gelatin): {g7.verdict}: {g7.headline}")
    if args.full_model:
        _say(f"Fig 8 (full model): {cmp.verdict}: {cmp.headline}")
    _say(f"wrote {', '.join(written)} ({ext}, csv) and report.md to {out}")
    if runaway:
        names = "; ".join(f"Fig {f.number}: {', '.join(f.runaways)}" for f in figs
                          if f.runaways)
        skipped = [f"fig{f.number}" for f in figs if not f.relaxed]
        _say(f"curves that run away (V0_hat on a velocity-weakening branch of the steady "
             f"law, so steady sliding before the stop is unstable and there is no "
             f"quasi-steady relaxation; see `softbond simulate`): {names}"
             + (f"; not drawn: {', '.join(skipped)}" if skipped else "") + "; exit status 1")
        return 1
    return 0


def _save(fig, path: Path) -> None:
    """Save a figure of the paper atomically, drawn once: its layout is fixed
    (plotting.paper), so it is saved at its own size (no tight bounding box,
    which draws the figure a second time)."""
    from .._io import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=150, format=path.suffix[1:].lower())


def _fig8(out: Path, ext: str, background: _Background):
    _say("Fig 8: waiting for the full-model runs")
    from ..convergence import full_model_comparison
    from ..plotting.paper import plot_full_model_comparison

    cmp = full_model_comparison(background.kappas, simulations=background.result())
    fig = plot_full_model_comparison(
        cmp, title=r"Fig 8: full model at $\kappa \to 0$ against the quasi-steady "
                   r"relaxation ($\hat V_0 = 5$, $u_s = 0.3$)")
    _save(fig, out / f"fig8.{ext}")
    _common.emit_csv(format_csv(cmp.table()), str(out / "fig8.csv"))
    _common.emit_csv(format_csv(cmp.curves_table()), str(out / "fig8_curves.csv"))
    return cmp


#: the signals the program answers (Ctrl-C, a scheduler's SIGTERM, a closed terminal)
_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP")
                 if hasattr(signal, n))


@contextlib.contextmanager
def _signals_deferred():
    """Hold SIGINT, SIGTERM and SIGHUP back while the second process is forked,
    and hand them to the program's handlers after: one that arrived inside the
    fork's at-fork handlers (where Python ignores exceptions, so the interrupt
    was lost and the run went on to write everything) is raised here instead.
    A Python-level handler records them meanwhile (a thread's signal mask would
    not do: another thread of the process may take the signal). Main thread
    only."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []

    def hold(signum, frame) -> None:
        got.append(signum)

    old = {s: signal.signal(s, hold) for s in _SIGNALS}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
        if got:
            handler = old[got[0]]
            if callable(handler):
                handler(got[0], None)
            elif handler == signal.SIG_DFL and got[0] == signal.SIGINT:
                raise KeyboardInterrupt


def _background_run(conn, kappas: tuple[float, ...]) -> None:
    """In the second process: Fig 8's full-model stops, sent back through *conn*
    as a dict kappa -> Simulation."""
    # the first process answers Ctrl-C and ends this one; a SIGTERM or SIGHUP
    # sent to it ends it at once
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for s in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_DFL)
    from ..convergence import full_model_stop

    try:
        conn.send((True, {k: full_model_stop(k) for k in kappas}))
    except BaseException as exc:  # handed to the first process, which raises it
        try:
            conn.send((False, exc))
        except Exception:  # an exception that does not pickle: its text
            conn.send((False, RuntimeError(f"{type(exc).__name__}: {exc}")))
    finally:
        conn.close()


class _Background:
    """``full_model_stop(kappa)`` for each of *kappas* in a second process
    (forked where the platform can, so that it starts with the modules
    already imported).

    :meth:`result` waits for them (a dict kappa -> Simulation); if that
    process cannot be started or dies, they are run here instead (the same
    computation, only slower).
    """

    def __init__(self, kappas) -> None:
        self.kappas = tuple(kappas)
        self._proc = self._conn = None
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        try:
            self._conn, child = ctx.Pipe(duplex=False)
            self._proc = ctx.Process(target=_background_run, args=(child, self.kappas),
                                     name="softbond-figures-fig8", daemon=True)
            try:
                with _signals_deferred():
                    self._proc.start()
            except BaseException:  # an interrupt held during the fork: end the child now
                self.close(kill=True)
                raise
            child.close()
        except OSError:
            self.close()

    def result(self) -> dict:
        from ..convergence import full_model_stop

        if self._conn is not None:
            try:
                ok, value = self._conn.recv()
            except (EOFError, OSError):
                ok, value = None, None  # the process died: run it here
            if ok is True:
                return value
            if ok is False:
                raise value
        _say("Fig 8: the second process gave no result; running the full model here")
        return {k: full_model_stop(k) for k in self.kappas}

    def close(self, kill: bool = False) -> None:
        """End the second process if it still runs (*kill*: at once, SIGKILL, for
        a child that may not have set its own handlers yet), and release the pipe."""
        if self._proc is not None and self._proc.pid is not None:
            if self._proc.is_alive() and kill:
                self._proc.kill()
            elif self._proc.is_alive():
                self._proc.terminate()
            self._proc.join(timeout=10)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join()
        if self._conn is not None:
            self._conn.close()
        self._proc = self._conn = None
