"""An image scraper for sphinx-gallery (used by docs/conf.py)."""

from __future__ import annotations

_SHOWN: dict[str, set[int]] = {}


def softbond_figures(block, block_vars, gallery_conf, **kwargs):
    """Image scraper for the Figures softbond's plot functions return: they
    are made without pyplot (no global state), so sphinx-gallery's matplotlib
    scraper does not see them. Saves a Figure that a block's last expression
    gives (``result.plot()``) or that a global name holds, once each."""
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    glb = block_vars["example_globals"]
    shown = _SHOWN.setdefault(str(block_vars["src_file"]), set())
    figs = []
    for v in (glb.get("___"), *glb.values()):
        if isinstance(v, Figure) and id(v) not in shown:
            if v.canvas.manager is not None:  # pyplot's: the matplotlib scraper saves it
                shown.add(id(v))
            else:
                figs.append(v)
    paths = []
    for fig in dict.fromkeys(figs):  # each once, in order
        shown.add(id(fig))
        path = next(block_vars["image_path_iterator"])
        fig.savefig(path, dpi=110)
        paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])
