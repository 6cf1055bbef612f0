"""search.png: how the search went, run by run (docs/search.md).

Three panels over the generations: (a) the best's mean distance over 30
fresh eval seeds every N generations with a band of one sd, beside its
stored single draw (faint); (b) the median step size sigma of the
offspring (log scale), with the run's min-max band; (c) the share of
offspring whose body plan differs from their parent's (``novel``), and the
number of distinct plans among them on a second axis.  Files made before the
search figures were stored say so in panel (c).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from animat_cl.analyze.progress import restart_generations, search_history
from animat_cl.plots._draw import figure, save


def plot_search(infos: list, progress: list, path: Path) -> Path:
    """``infos``: ``runfile.RunInfo`` per run; ``progress``: its ``analyze.progress.Progress``."""
    fig, (a, b, c) = figure(3, 1, figsize=(8.5, 9), sharex=True)
    c2 = c.twinx()
    stored = False
    for i, (info, p) in enumerate(zip(infos, progress)):
        col = f"C{i % 10}"
        g = np.arange(info.generations_done)
        label = info.path.stem
        a.plot(g, info.history["best_distance"], color=col, lw=0.6, alpha=0.3)
        a.plot(p.generations, p.mean, color=col, marker="o", ms=3, label=label)
        a.fill_between(p.generations, p.mean - np.nan_to_num(p.sd), p.mean + np.nan_to_num(p.sd), color=col,
                       alpha=0.15, lw=0)
        h = search_history(info)
        b.plot(g, h["sigma_median"], color=col, label=label)
        b.fill_between(g, h["sigma_min"], h["sigma_max"], color=col, alpha=0.12, lw=0)
        if np.isfinite(h["novel"]).any():
            stored = True
            c.plot(g, h["novel"], color=col, label=f"{label}: new plans")
            c2.plot(g, h["plans"], color=col, ls=":", lw=1)
        for r in restart_generations(h["restarts"]):  # es.restart_after: a fresh population
            for ax in (a, b, c):
                ax.axvline(r + 0.5, color=col, ls="--", lw=0.8, alpha=0.6)
    n_seeds = progress[0].n_seeds if progress else 30
    a.set_ylabel("best's distance\n(body units)")
    a.set_title(f"(a) the best's mean over {n_seeds} eval seeds (dots, band: one sd) and its stored draw (faint); "
                "dashed: restarts", fontsize=9)
    a.set_ylim(bottom=0)
    a.legend(fontsize=8, loc="best")
    b.set_yscale("log")
    b.set_ylabel("offspring step size sigma")
    b.set_title("(b) median step size of the offspring (band: min to max)", fontsize=9)
    c.set_ylim(0, 1.02)
    c.set_ylabel("share with a new body plan")
    c2.set_ylabel("distinct plans (dotted)")
    c2.set_ylim(bottom=0)
    c.set_title("(c) offspring whose body plan differs from their parent's (solid), distinct plans (dotted)",
                fontsize=9)
    if not stored:
        c.text(0.5, 0.5, "not stored: these run files were made before the search figures were",
               transform=c.transAxes, ha="center", va="center", color="0.4")
    c.set_xlabel("generation")
    for ax in (a, b, c):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return save(fig, path)
