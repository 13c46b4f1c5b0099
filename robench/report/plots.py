"""The report's figures (matplotlib, Agg): E_1 heat maps, ART-difference curves, training
curves, episode-weight diagnostics. Each plotting function also returns the numbers it drew, so
tests can check them.

The aggregate figures across tasks (performance profiles, interval estimates, probability of
improvement) draw what :mod:`robench.stats.aggregate` computed, and return the path they
wrote."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from robench import metrics
from robench.folder import CURVE, EVAL, GRID
from robench.record import TrialRecord
from robench.report.formats import pyplot
from robench.report.names import method_label, task_label
from robench.report.tables import Report, nearest_k, trial_dirs
from robench.stats.inference import art_groups

__all__ = [
    "art_groups",
    "heatmap_values",
    "plot_aggregate_intervals",
    "plot_art",
    "plot_heatmaps",
    "plot_performance_profile",
    "plot_probability_of_improvement",
    "plot_training_curves",
    "plot_weight_diagnostics",
]

DPI = 100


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

    plt = pyplot()
    space = make_task(task).space
    if space.dim != 2:
        return {}
    names = space.names
    values = {}
    for method in report.methods:
        k = nearest_k(report, method, task, 1.0)
        dirs = [d for d in trial_dirs(report, method, task, k) if (d / GRID).exists()]
        if dirs:
            values[method] = heatmap_values([pd.read_csv(d / GRID) for d in dirs], names)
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
        ax.set_title(method_label(method))
        ax.set_xlabel(p0.label)
        ax.set_ylabel(p1.label)
    for ax in list(axes.flat)[len(values) :]:
        ax.axis("off")
    # below the panels, across their width: on a phone the figure scrolls sideways, and a bar
    # at the right edge was off-screen
    fig.colorbar(
        image, ax=axes.ravel().tolist(), label="E_1 of test return", location="bottom",
        shrink=0.6, aspect=40,
    )  # fmt: skip
    fig.suptitle(f"{task_label(task)}: E_1 over sub-ranges (brighter is better)")
    fig.savefig(out)
    plt.close(fig)
    return values


def plot_art(report: Report, task: str, out: str | Path, ks=(0, 1, 5, 21)) -> dict:
    """Normalised ART differences between consecutive k for DB-UOR and DF-UOR:
    ``(ART_{k'} − ART_k) / |ART_k|`` per group, test returns pooled over seeds.
    Returns ``{method: {(k, k'): differences}}``."""
    plt = pyplot()
    result: dict = {}
    for method in ("db-uor", "df-uor"):
        p = report.planned[(report.planned.method == method) & (report.planned.task == task)]
        trained = [k for k in ks if k in set(p.train_k.dropna())]
        pooled = {}
        for k in trained:
            dirs = trial_dirs(report, method, task, float(k))
            if dirs:
                pooled[k] = np.concatenate([pd.read_csv(d / EVAL)["return"] for d in dirs])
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
        ax.set_title(method_label(method))
        ax.set_xlabel("group of test trajectories (1 = lowest returns)")
        ax.set_ylabel("normalised ART difference")
        if result.get(method):
            ax.legend(fontsize=8)
    fig.suptitle(f"{task_label(task)}: effect of k on the average return per group")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return result


def _read_curves(dirs: list[Path]) -> list[tuple[pd.DataFrame, float]]:
    """``(curve.csv, report_k)`` of each trial folder that has a curve; ``report_k`` (the k of a
    baseline's ``e_k`` column) defaults to 1, its value before trial.json recorded it."""
    out = []
    for d in dirs:
        if not (d / CURVE).exists():
            continue
        record = TrialRecord.read_or_none(d)
        out.append((pd.read_csv(d / CURVE), 1.0 if record is None else record.report_k))
    return out


def _on_grid(series: list[pd.DataFrame], col: str, points: int = 50):
    """Each curve's ``col`` interpolated on ``points`` env steps from 0 to the shortest run's
    end, NaN rows dropped. ``[curve]`` → ``(grid (points,), values (curves, points))``."""
    clean = [c[["env_steps", col]].dropna() for c in series]
    clean = [c for c in clean if len(c)]
    if not clean:
        return None, None
    grid = np.linspace(0, min(c["env_steps"].max() for c in clean), points)
    return grid, np.array([np.interp(grid, c["env_steps"], c[col]) for c in clean])


def curve_panels() -> tuple[tuple[str, float, str, str], ...]:
    """The learning-curve figures' panels, one per metric the registry gives a curve
    (:func:`robench.stats.registry.curve_metrics`; the paper's: E_0, E_1, worst 10%):
    ``(training curve column, k its UOR trials are trained at, title, metric name)``."""
    from robench.stats.registry import curve_metrics

    return tuple((e.curve[0], e.train_k, e.curve[1], e.name) for e in curve_metrics())


def _panel_column(curve: pd.DataFrame, report_k: float, col: str, k) -> pd.DataFrame | None:
    """``curve`` with the panel's values under ``col``, or None where this trial lacks them.

    Stores written before curve.csv had ``e1`` only hold ``e_k``, which is E_1 when the trial
    is a baseline whose report_k is 1, or a UOR trial trained at k = 1."""
    if col in curve:
        return curve
    if col == "e1" and "e_k" in curve and (k if k is not None else report_k) == 1.0:
        return curve.assign(e1=curve["e_k"])
    return None


def plot_training_curves(report: Report, task: str, out: str | Path) -> dict:
    """The paper's training-curve figure: E_0 (mean return), E_1 and worst 10% of the training
    episodes against env steps, mean ± std band over seeds.

    Baselines (methods without a k) appear in every panel. UOR methods appear in each panel with
    the trials trained at that panel's k (E_0: k = 0, E_1: k = 1, worst 10%: k = 21), or the
    closest trained k, which the legend names. A trial without the panel's column (an old store)
    is left out of that panel.

    Returns:
        ``{method: {panel_column: mean}}``, panel columns ``mean_return``, ``e1``, ``worst10``,
        each mean ``(50,)`` over the seeds of the trials drawn in that panel (for a UOR method,
        each panel its own k).
    """
    plt = pyplot()
    panels = curve_panels()
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4), dpi=DPI)
    drawn: dict = {}
    seeds = 0
    for ax, (col, panel_k, title, _metric) in zip(axes, panels):
        for method in report.methods:
            k = nearest_k(report, method, task, panel_k)
            read = _read_curves(trial_dirs(report, method, task, k))
            curves = [c for c in (_panel_column(*r, col, k) for r in read) if c is not None]
            grid, ys = _on_grid(curves, col)
            if grid is None:
                continue
            mean, std = ys.mean(0), ys.std(0)
            seeds = max(seeds, len(ys))
            label = method_label(method) + ("" if k is None else f" (k={k:g})")
            color = f"C{report.methods.index(method) % 10}"  # one colour per method throughout
            ax.plot(grid, mean, label=label, color=color)
            ax.fill_between(grid, mean - std, mean + std, alpha=0.2, color=color)
            drawn.setdefault(method, {})[col] = mean
        ax.set_title(title)
        ax.set_xlabel("env steps sampled")
        steps_axis(ax)
        if ax.get_legend_handles_labels()[0]:
            # per panel: a UOR method's k differs from panel to panel; 10 pt, since the page
            # shows this 15-inch figure at a third of its size (8 pt read as 6 px)
            ax.legend(fontsize=10)
    band = "mean ± std over seeds" if seeds > 1 else "one seed, no band"
    return save_panels(
        fig,
        axes,
        drawn,
        out,
        ylabel="return (training episodes)",
        title=f"{task_label(task)}: training curves ({band})",
    )


def steps_axis(ax) -> None:
    """An env-steps x axis with at most five ticks, labelled ``10k``, ``1.2M``: twelve full
    numbers ran together on a panel a third of a figure wide ("10000120001400")."""
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    def compact(x: float, _pos) -> str:
        for factor, suffix in ((1e6, "M"), (1e3, "k")):
            if abs(x) >= factor:
                return f"{x / factor:.3g}{suffix}"
        return f"{x:g}"

    ax.xaxis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]))
    ax.xaxis.set_major_formatter(FuncFormatter(compact))


def save_panels(fig, axes, drawn: dict, out: str | Path, *, ylabel: str, title: str) -> dict:
    """Finish a row of curve panels: nothing drawn, no file (and ``{}``); else the first
    panel's y label, the title, and the file. Returns ``drawn``."""
    plt = pyplot()
    if not drawn:
        plt.close(fig)
        return {}
    axes[0].set_ylabel(ylabel)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return drawn


# What each method did with the episodes it sampled (curve.csv columns, all in [0, 1]).
WEIGHT_DIAGNOSTICS = {
    "kept_fraction": "kept fraction",
    "ess": "ESS / episodes",
    "max_weight_share": "max weight share",
}
_DIAGNOSTIC_STYLES = dict(zip(WEIGHT_DIAGNOSTICS, ("-", "--", ":")))


def plot_weight_diagnostics(report: Report, task: str, out: str | Path) -> dict:
    """One panel per method: the fraction of each iteration's episodes kept (weight > 0), the
    effective sample size of their weights over the episode count, and the largest weight's
    share of the total, against env steps, mean over seeds. A kept fraction below 1 shows a
    method that selects episodes; an ESS near 1/episodes or a max share near 1, weights that
    rest on a few of them. UOR methods draw one line per trained k. Trials whose curve.csv
    predates these columns are left out; with none left, no figure is written.

    Returns:
        ``{method: {train_k or None: {column: mean (50,)}}}``.
    """
    plt = pyplot()
    values: dict = {}
    for method in report.methods:
        p = report.planned[(report.planned.method == method) & (report.planned.task == task)]
        ks = sorted(p.train_k.dropna().unique()) or [None]
        for k in ks:
            curves = [c for c, _ in _read_curves(trial_dirs(report, method, task, k))]
            for col in WEIGHT_DIAGNOSTICS:
                grid, ys = _on_grid([c for c in curves if col in c], col)
                if grid is not None:
                    values.setdefault(method, {}).setdefault(k, {})[col] = (grid, ys.mean(0))
    if not values:
        return {}
    cols = min(3, len(values))
    rows = -(-len(values) // cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False, dpi=DPI, layout="constrained"
    )
    for ax, (method, by_k) in zip(axes.flat, values.items()):
        for i, (k, lines) in enumerate(by_k.items()):
            # colour: the trained k; line style: the diagnostic (figure legend)
            for col, (grid, mean) in lines.items():
                ax.plot(grid, mean, color=f"C{i}", ls=_DIAGNOSTIC_STYLES[col])
            if k is not None:
                ax.plot([], [], color=f"C{i}", label=f"k={k:g}")
        # headroom above 1 for the legend of the ks, which covered the lines at the top
        ax.set_ylim(0, 1.32)
        ax.set_yticks([0, 0.25, 0.5, 0.75, 1])
        ax.set_title(method_label(method))
        ax.set_xlabel("env steps sampled")
        steps_axis(ax)
        if ax.get_legend_handles_labels()[0]:
            n_ks = len(ax.get_legend_handles_labels()[0])
            ax.legend(fontsize=8, loc="upper center", ncols=n_ks, frameon=False)
    for row in axes:
        row[0].set_ylabel("fraction or share (0 to 1)")
    for ax in list(axes.flat)[len(values) :]:
        ax.axis("off")
    handles = [
        plt.Line2D([], [], color="black", ls=_DIAGNOSTIC_STYLES[col], label=label)
        for col, label in WEIGHT_DIAGNOSTICS.items()
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=9)
    title = "what each method kept and how concentrated its weights were"
    fig.suptitle(f"{task_label(task)}: {title}")
    fig.savefig(out)
    plt.close(fig)
    return {
        method: {k: {col: mean for col, (_, mean) in lines.items()} for k, lines in by_k.items()}
        for method, by_k in values.items()
    }


def rule_ess(n: int, k: float) -> float:
    """The ESS fraction (Σw)²/Σw² / n of E_k's rank weights over n equal-mass episodes: what a
    UOR method's weights leave of a round of n when nothing else weights its episodes."""
    return metrics.weight_diagnostics(metrics.rank_weights(np.ones(n), k))["ess"]


def plot_ess_by_k(report: Report, out: str | Path) -> dict:
    """The effective sample size each trained k left the methods trained at several k (UOR),
    against k: the measured ESS fraction over the last quarter of training and the episodes
    per iteration (the diagnostics table's, mean over seeds; one marker per task and method),
    beside the rule's own value for n equal-mass episodes (:func:`rule_ess`) at each round
    size n of the report, and its limit (2k+1)/(k+1)². No figure when no method was trained
    at more than one k.

    Returns:
        ``{(task, method): [(k, ess, episodes per iteration), …]}``.
    """
    d = report.diagnostics
    if d.empty or "ess_last" not in d:
        return {}
    d = d[d.train_k.notna() & d.ess_last.notna()]
    points: dict = {}
    for (task, method), group in d.groupby(["task", "method"], sort=False):
        if group.train_k.nunique() < 2:
            continue
        for r in group.sort_values("train_k").itertuples():
            n = 0 if np.isnan(r.episodes) else int(np.rint(r.episodes))
            points.setdefault((task, method), []).append((float(r.train_k), r.ess_last, n))
    if not points:
        return {}
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.2, 4.4), dpi=DPI, layout="constrained")
    k_max = max(k for rows in points.values() for k, _, _ in rows)
    ks = np.linspace(0.0, max(k_max * 1.15, 1.0), 200)
    ax.plot(ks, (2 * ks + 1) / (ks + 1) ** 2, color="black", label="rule, n → ∞: (2k+1)/(k+1)²")
    sizes = sorted({n for rows in points.values() for _, _, n in rows if n > 1})
    # one legend entry for the rule at every round size, not one black line per size that
    # all look alike (a figure once had seven); the sizes are in the markers' labels
    for j, n in enumerate(sizes):
        ax.plot(
            ks,
            [rule_ess(n, k) for k in ks],
            color="black",
            ls="--",
            lw=1.2,  # at 0.8 its legend entry's dashes could not be seen
            label=f"rule at each round's n equal-mass episodes ({', '.join(map(str, sizes))})"
            if j == 0
            else None,
        )
    tasks = list(dict.fromkeys(t for t, _ in points))
    methods = list(dict.fromkeys(m for _, m in points))
    markers = "osD^vP*X"
    for i, ((task, method), rows) in enumerate(points.items()):
        n = rows[0][2]
        m = methods.index(method)
        ax.plot(
            [k for k, _, _ in rows],
            [e for _, e, _ in rows],
            marker=markers[m % len(markers)],
            color=f"C{tasks.index(task)}",
            ls="none",
            # hollow, each series a size of its own: a marker on another one still shows
            ms=11 - 2.5 * (i % 4),
            mfc="none",
            mew=1.6,
            label=f"{method_label(method)}, {task_label(task)}" + (f" ({n} episodes)" if n else ""),
        )
    ax.set_xscale("symlog", linthresh=1.0)
    trained = sorted({k for rows in points.values() for k, _, _ in rows})
    ax.set_xticks(trained, [f"{k:g}" for k in trained])
    ax.set_yscale("log")
    ax.set_xlabel("preference degree k (trained)")
    ax.set_ylabel("ESS / episodes, last quarter")
    ax.set_title("How much of each round the UOR weights leave to learn from")
    # below the axes: inside, it covered the markers at small k
    # one column: two of these long labels side by side were wider than the figure
    fig.legend(
        *ax.get_legend_handles_labels(), fontsize=8, loc="outside lower center", ncols=1,
        handlelength=3,
    )  # fmt: skip
    fig.savefig(out)
    plt.close(fig)
    return points


# ---------------------------------------------------------------------------------------------
# aggregate figures across tasks, drawn from robench.stats.aggregate's results


def _method_label(method: str) -> str:
    return method_label(method)


def _finite(values, what: str) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    if not np.isfinite(a).all():
        raise ValueError(f"{what} must be finite")
    return a


def _ci(confidence: float) -> str:
    return f"{confidence:.0%} stratified-bootstrap CIs"


def _table_rows(table: pd.DataFrame, columns: Sequence[str], figure: str) -> pd.DataFrame:
    missing = [c for c in ("method", *columns) if c not in table.columns]
    if missing:
        raise ValueError(
            f"{figure}: the table lacks the columns {missing} "
            "(pass robench.stats.aggregate.aggregate_table's result)"
        )
    if table.empty:
        raise ValueError(f"{figure}: the table has no rows")
    return table


def plot_performance_profile(
    profiles: Mapping[str, tuple],
    taus: Sequence[float] | np.ndarray,
    out: str | Path,
    *,
    normalization: str,
    confidence: float = 0.95,
    title: str | None = None,
) -> Path:
    """Performance profiles: per method the fraction of runs scoring above τ, with its band.

    Args:
        profiles: method → ``(point, low, high)``, three ``(K,)`` arrays, e.g.
            :func:`robench.stats.aggregate.performance_profile_interval` of each method.
        taus: ``(K,)`` thresholds the profiles were computed at (the x axis).
        out: Path of the PNG.
        normalisation: What the normalised score means, e.g. ``"0 = random policy, 1 = DR-G
            mean"``; written under the x axis.
        confidence: The coverage the bands were computed with (named in the title).
        title: Figure title (default: a description of the plot).

    Returns:
        ``Path(out)``.
    """
    t = _finite(taus, "taus")
    if t.ndim != 1 or t.size < 2:
        raise ValueError("plot_performance_profile: taus must be 1-D with at least 2 thresholds")
    if not profiles:
        raise ValueError("plot_performance_profile: no profiles to draw")
    curves = {}
    for method, estimate in profiles.items():
        if len(estimate) != 3:
            raise ValueError(f"profile of {method!r} must be (point, low, high)")
        arrays = [_finite(a, f"profile of {method!r}") for a in estimate]
        if any(a.shape != t.shape for a in arrays):
            shapes = [a.shape for a in arrays]
            raise ValueError(
                f"profile of {method!r} has shapes {shapes}, expected {t.shape} like taus"
            )
        curves[method] = arrays
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=DPI, layout="constrained")
    for i, (method, (point, low, high)) in enumerate(curves.items()):
        color = f"C{i % 10}"
        ax.plot(t, point, color=color, label=_method_label(method))
        ax.fill_between(t, low, high, color=color, alpha=0.2, lw=0)
    ax.set_xlim(t.min(), t.max())
    ax.set_ylim(0, 1.02)
    ax.set_xlabel(f"normalised score τ ({normalization})")
    ax.set_ylabel("fraction of runs with score > τ")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or f"performance profiles (bands: {_ci(confidence)})")
    fig.savefig(out)
    plt.close(fig)
    return Path(out)


def _with_ci(table: pd.DataFrame) -> np.ndarray:
    """Per row, whether its interval can be drawn: not when a task has a single run
    (``min_runs`` < 2), whose stratified bootstrap resamples that run alone."""
    if "min_runs" not in table:
        return np.ones(len(table), dtype=bool)
    return table["min_runs"].fillna(2).to_numpy(float) >= 2


def _no_ci_words(with_ci: np.ndarray) -> str:
    """What a figure says when some or all of its intervals are left out, and why."""
    if with_ci.all():
        return ""
    which = "no CIs" if not with_ci.any() else "no CI where a bar is missing"
    return f"; {which}: a task with a single run adds no spread to the resamples"


def _pad_x(ax, values: np.ndarray) -> None:
    """x limits 8% of the span beyond the smallest and largest value, so that no marker sits
    on the frame or falls off it (without the room, the lowest method's tick disappeared)."""
    values = values[np.isfinite(values)]
    if values.size == 0:
        return
    low, high = float(values.min()), float(values.max())
    pad = 0.08 * (high - low) if high > low else max(abs(high) * 0.1, 0.1)
    ax.set_xlim(low - pad, high + pad)


def _interval_bars(ax, y, lo, hi, point, colors, with_ci) -> None:
    """Each row's interval as a bar (only where it has one) and its point as a dot."""
    ax.barh(
        y[with_ci],
        (hi - lo)[with_ci],
        left=lo[with_ci],
        height=0.6,
        color=np.array(colors)[with_ci],
        alpha=0.6,
    )
    # the point alone, a dot: a vertical tick through it read as an error bar
    ax.plot(point, y, "o", color="black", ms=5)


def plot_aggregate_intervals(
    table: pd.DataFrame,
    out: str | Path,
    *,
    normalization: str,
    confidence: float = 0.95,
    title: str | None = None,
) -> Path:
    """rliable's interval estimates: one panel per aggregate (IQM, mean), one row per method,
    the point estimate as a tick on a bar spanning its confidence interval.

    Args:
        table: :func:`robench.stats.aggregate.aggregate_table`'s result (columns ``method``,
            ``iqm``, ``iqm_lo``, ``iqm_hi``, ``mean``, ``mean_lo``, ``mean_hi``).
        out: Path of the PNG.
        normalisation: What the normalised score means (written under the x axes).
        confidence: The coverage the table's intervals were computed with (for the title).
        title: Figure title.

    Returns:
        ``Path(out)``.
    """
    panels = (("iqm", "IQM"), ("mean", "mean"))
    columns = [f"{c}{s}" for c, _ in panels for s in ("", "_lo", "_hi")]
    table = _table_rows(table, columns, "plot_aggregate_intervals")
    for c in columns:
        _finite(table[c], f"plot_aggregate_intervals: column {c!r}")
    plt = pyplot()
    n = len(table)
    fig, axes = plt.subplots(
        1, 2, figsize=(8.4, 1.0 + 0.45 * n), dpi=DPI, squeeze=False, layout="constrained"
    )
    y = np.arange(n)[::-1]  # first method on top
    labels = [_method_label(m) for m in table["method"]]
    with_ci = _with_ci(table)
    for ax, (col, name) in zip(axes[0], panels):
        lo, hi, point = (table[f"{col}{s}"].to_numpy(float) for s in ("_lo", "_hi", ""))
        colors = [f"C{i % 10}" for i in range(n)]
        _interval_bars(ax, y, lo, hi, point, colors, with_ci)
        _pad_x(ax, np.concatenate([lo[with_ci], hi[with_ci], point]))
        ax.set_yticks(y, labels if ax is axes[0][0] else [""] * n)
        ax.set_title(name)
        ax.set_xlabel("normalised score")
        ax.grid(axis="x", alpha=0.3)
    no_ci = _no_ci_words(with_ci).removeprefix("; ")
    fig.supxlabel(normalization + (f"\n{no_ci}" if no_ci else ""), fontsize=9)
    fig.suptitle(title or f"aggregate scores across tasks ({_ci(confidence)})")
    fig.savefig(out)
    plt.close(fig)
    return Path(out)


def plot_probability_of_improvement(
    table: pd.DataFrame,
    out: str | Path,
    *,
    reference: str,
    confidence: float = 0.95,
    title: str | None = None,
) -> Path:
    """P(method > reference) with its confidence interval, one row per method other than the
    reference, and a dashed line at 0.5 (no difference).

    Args:
        table: :func:`robench.stats.aggregate.aggregate_table`'s result (columns ``method``,
            ``p_improve``, ``p_lo``, ``p_hi``) computed against ``reference``.
        out: Path of the PNG.
        reference: The method the table's probabilities are against (its row is left out).
        confidence: The coverage the table's intervals were computed with (for the title).
        title: Figure title.

    Returns:
        ``Path(out)``.
    """
    columns = ("p_improve", "p_lo", "p_hi")
    table = _table_rows(table, columns, "plot_probability_of_improvement")
    if reference not in set(table["method"]):
        raise ValueError(
            f"plot_probability_of_improvement: the reference {reference!r} is not in the table "
            f"(methods: {list(table['method'])})"
        )
    # colours by position in the whole table, as in plot_aggregate_intervals
    colors = [f"C{i % 10}" for i, m in enumerate(table["method"]) if m != reference]
    rows = table[table["method"] != reference]
    if rows.empty:
        raise ValueError("plot_probability_of_improvement: no method besides the reference")
    for c in columns:
        values = _finite(rows[c], f"plot_probability_of_improvement: column {c!r}")
        if ((values < 0) | (values > 1)).any():
            raise ValueError(f"plot_probability_of_improvement: column {c!r} must be in [0, 1]")
    plt = pyplot()
    n = len(rows)
    # 7.2 wide: a title of the metric and the test set was cut at 6
    fig, ax = plt.subplots(figsize=(7.2, 1.4 + 0.45 * n), dpi=DPI, layout="constrained")
    y = np.arange(n)[::-1]
    lo, hi, point = (rows[c].to_numpy(float) for c in ("p_lo", "p_hi", "p_improve"))
    with_ci = _with_ci(rows)
    _interval_bars(ax, y, lo, hi, point, colors, with_ci)
    ax.axvline(0.5, color="grey", ls="--", lw=1)
    ax.set_xlim(-0.05, 1.05)  # P = 0 and P = 1 off the frame, where they can be seen
    ax.set_xticks([0, 0.25, 0.5, 0.75, 1])
    ax.set_yticks(y, [_method_label(m) for m in rows["method"]])
    ref = _method_label(reference)
    no_ci = _no_ci_words(with_ci).removeprefix("; ")
    ax.set_xlabel(
        f"P(a run of the method > a run of {ref}), mean over tasks"
        + (f"\n{no_ci}" if no_ci else "")
    )
    ax.grid(axis="x", alpha=0.3)
    ax.set_title(title or f"probability of improvement over {ref} ({confidence:.0%} CIs)")
    fig.savefig(out)
    plt.close(fig)
    return Path(out)
