"""The report's figures (matplotlib, Agg): E_1 heat maps, ART-difference curves, training
curves. Each plotting function also returns the numbers it drew, so tests can check them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from robench import metrics
from robench.report import METHOD_LABELS, TASK_LABELS, Report

__all__ = ["art_groups", "heatmap_values", "plot_art", "plot_heatmaps", "plot_training_curves"]

DPI = 100


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _trial_dirs(report: Report, method: str, task: str, train_k) -> list[Path]:
    p = report.planned
    sel = p[(p.method == method) & (p.task == task) & (p.status == "done")]
    sel = sel[sel.train_k.isna()] if train_k is None else sel[sel.train_k == train_k]
    return [Path(r.path) for r in sel.itertuples()]


def _uor_k(report: Report, method: str, task: str, wanted: float):
    p = report.planned[(report.planned.method == method) & (report.planned.task == task)]
    ks = sorted(p.train_k.dropna().unique())
    if not ks:
        return None
    return min(ks, key=lambda k: (abs(k - wanted), k))


def heatmap_values(grids: list[pd.DataFrame], names: tuple[str, str], k: float = 1.0) -> np.ndarray:
    """E_k of each heat-map cell, averaged over seeds.

    Args:
        grids: One grid.csv frame per seed (columns ``cell_<name>``, ``return``).
        names: The two parameter names (rows: the first, columns: the second).
        k: Preference degree of the cell metric.

    Returns:
        ``(cells_0, cells_1)`` array; NaN where a cell has no episode.
    """
    a, b = names
    n0 = int(max(g[f"cell_{a}"].max() for g in grids)) + 1
    n1 = int(max(g[f"cell_{b}"].max() for g in grids)) + 1
    per_seed = np.full((len(grids), n0, n1), np.nan)
    for s, g in enumerate(grids):
        for (i, j), cell in g.groupby([f"cell_{a}", f"cell_{b}"]):
            per_seed[s, int(i), int(j)] = metrics.uor(cell["return"].to_numpy(), k)
    with np.errstate(invalid="ignore"):
        return np.nanmean(per_seed, axis=0) if len(grids) else per_seed[0]


def plot_heatmaps(report: Report, task: str, out: str | Path) -> dict:
    """One figure per task: an E_1 heat map per method over the 10×10 sub-ranges (UOR methods
    trained at k = 1). Returns ``{method: values}``."""
    from robench.api import make_task

    plt = _plt()
    space = make_task(task).space
    if space.dim != 2:
        return {}
    names = space.names
    values = {}
    for method in report.methods:
        k = _uor_k(report, method, task, 1.0)
        dirs = [d for d in _trial_dirs(report, method, task, k) if (d / "grid.csv").exists()]
        if dirs:
            values[method] = heatmap_values([pd.read_csv(d / "grid.csv") for d in dirs], names)
    if not values:
        return {}
    vmin = np.nanmin([np.nanmin(v) for v in values.values()])
    vmax = np.nanmax([np.nanmax(v) for v in values.values()])
    cols = min(3, len(values))
    rows = -(-len(values) // cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.2 * cols, 3.6 * rows), squeeze=False, dpi=DPI, layout="constrained"
    )
    p0, p1 = space.params
    image = None
    for ax, (method, v) in zip(axes.flat, values.items()):
        image = ax.imshow(
            v.T,
            origin="lower",
            aspect="auto",
            cmap="viridis",
            vmin=vmin,
            vmax=vmax,
            extent=(p0.low, p0.high, p1.low, p1.high),
        )
        ax.set_title(METHOD_LABELS.get(method, method))
        ax.set_xlabel(p0.label)
        ax.set_ylabel(p1.label)
    for ax in list(axes.flat)[len(values) :]:
        ax.axis("off")
    fig.colorbar(image, ax=axes.ravel().tolist(), label="E_1 of test return")
    fig.suptitle(f"{TASK_LABELS.get(task, task)}: E_1 over sub-ranges (brighter is better)")
    fig.savefig(out)
    plt.close(fig)
    return values


def art_groups(returns: np.ndarray, groups: int = 10) -> np.ndarray:
    """Average return of the trajectories (ART) in each of ``groups`` equal-size groups of the
    returns sorted ascending (the paper's Figures 3–4). ``(n,)`` → ``(groups,)``."""
    r = np.sort(np.asarray(returns, dtype=float))
    if r.size < groups:
        raise ValueError(f"ART needs at least {groups} returns, got {r.size}")
    return np.array([chunk.mean() for chunk in np.array_split(r, groups)])


def plot_art(report: Report, task: str, out: str | Path, ks=(0, 1, 5, 21)) -> dict:
    """Normalised ART differences between consecutive k for DB-UOR and DF-UOR:
    ``(ART_{k'} − ART_k) / |ART_k|`` per group, test returns pooled over seeds.
    Returns ``{method: {(k, k'): differences}}``."""
    plt = _plt()
    result: dict = {}
    for method in ("db-uor", "df-uor"):
        p = report.planned[(report.planned.method == method) & (report.planned.task == task)]
        trained = [k for k in ks if k in set(p.train_k.dropna())]
        pooled = {}
        for k in trained:
            dirs = _trial_dirs(report, method, task, float(k))
            if dirs:
                pooled[k] = np.concatenate([pd.read_csv(d / "eval.csv")["return"] for d in dirs])
        groups = min([10, *(r.size for r in pooled.values())])
        arts = {k: art_groups(r, groups) for k, r in pooled.items()}
        present = [k for k in trained if k in arts]
        result[method] = {
            (a, b): (arts[b] - arts[a]) / np.maximum(np.abs(arts[a]), 1e-12)
            for a, b in zip(present[:-1], present[1:])
        }
    if not any(result.values()):
        return {}
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), dpi=DPI, squeeze=False)
    for ax, method in zip(axes[0], ("db-uor", "df-uor")):
        for (a, b), d in result.get(method, {}).items():
            ax.plot(np.arange(1, len(d) + 1), d, marker="o", label=f"k={a} → {b}")
        ax.axhline(0, color="grey", lw=0.8)
        ax.set_title(METHOD_LABELS[method])
        ax.set_xlabel("group of test trajectories (1 = lowest returns)")
        ax.set_ylabel("normalised ART difference")
        if result.get(method):
            ax.legend(fontsize=8)
    fig.suptitle(f"{TASK_LABELS.get(task, task)}: effect of k on the average return per group")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return result


def plot_training_curves(report: Report, task: str, out: str | Path) -> dict:
    """Mean return, E_k and worst-10% of the training episodes against env steps, mean ± std
    band over seeds, one line per method (UOR methods at k = 1). Returns the plotted means."""
    plt = _plt()
    panels = [("mean_return", "mean return"), ("e_k", "E_k (training k)"), ("worst10", "worst 10%")]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4), dpi=DPI)
    drawn = {}
    for method in report.methods:
        k = _uor_k(report, method, task, 1.0)
        dirs = [d for d in _trial_dirs(report, method, task, k) if (d / "curve.csv").exists()]
        if not dirs:
            continue
        curves = [pd.read_csv(d / "curve.csv") for d in dirs]
        grid = np.linspace(0, min(c["env_steps"].max() for c in curves), 50)
        label = METHOD_LABELS.get(method, method) + ("" if k is None else f" (k={k:g})")
        drawn[method] = {}
        for ax, (col, title) in zip(axes, panels):
            ys = np.array([np.interp(grid, c["env_steps"], c[col]) for c in curves])
            mean, std = ys.mean(0), ys.std(0)
            ax.plot(grid, mean, label=label)
            ax.fill_between(grid, mean - std, mean + std, alpha=0.2)
            ax.set_title(title)
            ax.set_xlabel("env steps sampled")
            drawn[method][col] = mean
    if not drawn:
        plt.close(fig)
        return {}
    axes[0].set_ylabel("return (training episodes)")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{TASK_LABELS.get(task, task)}: training curves (mean ± std over seeds)")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return drawn
