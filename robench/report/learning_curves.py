"""Sample-efficiency curves from the held-out validation set (``validation.csv``).

Training curves come from each method's own episodes (EPOpt's worst ε, DB-UOR's blocks), so
they do not compare across methods. A suite with ``evaluation.curve`` measures every trial's
policy on one validation set drawn from D at fixed shares of the budget; this module turns
those measurements into the paper's metrics per point and draws them:

- per task, E_0, E_1 and the worst 10% against env steps, mean ± std over seeds, each UOR
  method with its trials trained at the panel's k (the tables' matching rule);
- across tasks, the IQM of scores normalised per task (by the references of the in-range test
  set, which is drawn from the same D) with stratified-bootstrap CIs: rliable's
  sample-efficiency figure.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from robench.folder import VALIDATION
from robench.report.formats import pyplot
from robench.report.names import method_label, task_label
from robench.report.plots import curve_panels, save_panels, steps_axis
from robench.report.tables import Report, metric_value, nearest_k, trial_dirs

__all__ = [
    "VALIDATION_FILE",
    "gap_curves",
    "plot_gap_curves",
    "plot_validation_aggregate",
    "plot_validation_curves",
    "points",
    "validation_aggregate",
]

VALIDATION_FILE = VALIDATION


def points(report: Report, method: str, task: str, train_k, metric: str) -> pd.DataFrame:
    """One row per (trial, point) of the finished trials of ``method`` on ``task`` trained at
    ``train_k`` that have a ``validation.csv``: ``trial_id``, ``point``, ``share``,
    ``env_steps`` and ``value``, the ``metric`` (``E0``, ``E1``, ``worst10``, any ``E<k>``)
    of the point's validation returns."""
    rows = []
    for path in trial_dirs(report, method, task, train_k):
        file = path / VALIDATION_FILE
        if not file.exists():
            continue
        frame = pd.read_csv(file)
        for point, group in frame.groupby("point", sort=True):
            rows.append(
                {
                    "trial_id": path.name,
                    "point": int(point),
                    "share": float(group["share"].iloc[0]),
                    "env_steps": float(group["env_steps"].iloc[0]),
                    "value": metric_value(group["return"].to_numpy(), metric),
                }
            )
    return pd.DataFrame(rows, columns=["trial_id", "point", "share", "env_steps", "value"])


def _panels(report: Report, task: str):
    """``(panel column, metric, title, [(method, k, points frame)])`` of each panel."""
    for col, panel_k, title, metric in curve_panels():
        drawn = []
        for method in report.methods:
            k = nearest_k(report, method, task, panel_k)
            frame = points(report, method, task, k, metric)
            if len(frame):
                drawn.append((method, k, frame))
        yield col, metric, title, drawn


def _draw_marks(ax, marks) -> None:
    """Dashed vertical lines, each labelled at the foot of the panel (legends sit above) on the
    side with more room."""
    low, high = ax.get_xlim()
    for x, label in marks:
        right = x > (low + high) / 2
        ax.axvline(x, color="0.4", linestyle="--", linewidth=0.8)
        ax.annotate(
            label, (x, 0.0), xycoords=("data", "axes fraction"), xytext=(-3 if right else 3, 3),
            textcoords="offset points", ha="right" if right else "left", va="bottom", fontsize=7,
            color="0.3",
        )  # fmt: skip


def _finish_panel(ax, title: str, marks) -> None:
    """A curve panel's marks, title, x label and legend (when something is drawn)."""
    _draw_marks(ax, marks)
    ax.set_title(title)
    ax.set_xlabel("env steps sampled")
    steps_axis(ax)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)


def plot_validation_curves(
    report: Report, task: str, out: str | Path, *, marks: tuple[tuple[float, str], ...] = ()
) -> dict:
    """E_0, E_1 and the worst 10% of the validation set against env steps, mean ± std over
    seeds (at each point, over the trials that reached it). ``marks``: ``(env steps, label)``
    pairs drawn as dashed vertical lines (a shorter study's budget, say).

    Returns:
        ``{method: {metric: (points,) mean}}``; ``{}`` (and no file) without validation data.
    """
    plt = pyplot()
    panels = list(_panels(report, task))
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4), dpi=100)
    drawn: dict = {}
    for ax, (_, metric, title, series) in zip(axes, panels):
        for method, k, frame in series:
            by_point = frame.groupby("point")
            x = by_point["env_steps"].mean().to_numpy()
            mean = by_point["value"].mean().to_numpy()
            std = by_point["value"].std(ddof=1).fillna(0.0).to_numpy()  # as the tables
            color = f"C{report.methods.index(method) % 10}"
            label = method_label(method) + ("" if k is None else f" (k={k:g})")
            ax.plot(x, mean, marker="o", markersize=3, label=label, color=color)
            ax.fill_between(x, mean - std, mean + std, alpha=0.2, color=color)
            drawn.setdefault(method, {})[metric] = mean
        _finish_panel(ax, f"{title}, validation set", marks)
    return save_panels(
        fig,
        axes,
        drawn,
        out,
        ylabel="return (held-out validation environments)",
        title=f"{task_label(task)}: learning curves on held-out environments (± std)",
    )


GAP_COLUMNS = ["metric", "method", "train_k", "share", "env_steps", "gap", "seeds"]


def gap_curves(report: Report, task: str, baseline: str = "dr-g") -> pd.DataFrame:
    """How far each method trails ``baseline`` on ``task``'s validation set as the budget
    grows: at each share of the budget, the baseline's mean over seeds minus the method's, per
    panel metric (E_0, E_1, worst 10%) and for every k a method trained at (the baseline, if a
    UOR method, at the panel's k). A positive gap is the baseline's lead; a gap that shrinks
    with env steps says the method catches up. A share enters when both sides reached it.

    Returns:
        One row per (metric, method, k, share): columns :data:`GAP_COLUMNS` (``env_steps``
        the mean over both sides' trials, ``seeds`` the fewer of the two sides' counts);
        empty without the baseline's points.
    """
    rows = []
    planned = report.planned
    for _col, panel_k, _title, metric in curve_panels():
        base = points(report, baseline, task, nearest_k(report, baseline, task, panel_k), metric)
        if base.empty:
            continue
        base_by = base.groupby("share")
        for method in report.methods:
            if method == baseline:
                continue
            mine = planned[(planned.method == method) & (planned.task == task)]
            for k in sorted(mine["train_k"].dropna().unique()) or [None]:
                frame = points(report, method, task, k, metric)
                if frame.empty:
                    continue
                by = frame.groupby("share")
                for share in sorted(set(by.groups) & set(base_by.groups)):
                    b, m = base_by.get_group(share), by.get_group(share)
                    rows.append(
                        (
                            metric, method, None if k is None else float(k), float(share),
                            float(pd.concat([b, m])["env_steps"].mean()),
                            float(b["value"].mean() - m["value"].mean()),
                            int(min(len(b), len(m))),
                        )
                    )  # fmt: skip
    return pd.DataFrame(rows, columns=GAP_COLUMNS)


def plot_gap_curves(
    report: Report,
    task: str,
    out: str | Path,
    *,
    baseline: str = "dr-g",
    marks: tuple[tuple[float, str], ...] = (),
) -> dict:
    """:func:`gap_curves` drawn: one panel per metric, the baseline's lead over each method
    against env steps, with a zero line (level with the baseline) and ``marks`` as in
    :func:`plot_validation_curves`.

    Returns:
        ``{label: {metric: (points,) gaps}}``; ``{}`` (and no file) without data.
    """
    data = gap_curves(report, task, baseline)
    plt = pyplot()
    panels = curve_panels()
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4), dpi=100)
    drawn: dict = {}
    for ax, (_col, panel_k, title, metric) in zip(axes, panels):
        here = data[data.metric == metric]
        for (method, k), frame in here.groupby(["method", "train_k"], dropna=False, sort=False):
            label = method_label(method) + ("" if pd.isna(k) else f" (k={k:g})")
            color = f"C{report.methods.index(method) % 10}"
            style = "-" if pd.isna(k) or k == nearest_k(report, method, task, panel_k) else ":"
            ax.plot(frame["env_steps"], frame["gap"], marker="o", markersize=3,
                    linestyle=style, color=color, label=label)  # fmt: skip
            drawn.setdefault(label, {})[metric] = frame["gap"].to_numpy()
        if len(here):
            ax.axhline(0.0, color="0.2", linewidth=0.8)
        _finish_panel(ax, f"{title}: {method_label(baseline)} minus the method", marks)
    return save_panels(
        fig,
        axes,
        drawn,
        out,
        ylabel=f"{method_label(baseline)}'s lead (held-out return)",
        title=f"{task_label(task)}: {method_label(baseline)}'s lead on held-out environments "
        "(mean over seeds; solid: the panel's k)",
    )


def _reference(report: Report, metric: str, task: str) -> tuple[float, float] | None:
    refs = report.references
    if refs.empty:
        return None
    hit = refs[(refs.test_set == "in-range") & (refs.metric == metric) & (refs.task == task)]
    if hit.empty or not bool(hit["used"].iloc[0]):
        return None
    low, high = float(hit["low"].iloc[0]), float(hit["high"].iloc[0])
    return (low, high) if np.isfinite(low) and np.isfinite(high) and high != low else None


def validation_aggregate(
    report: Report, *, reps: int = 2000, seed: int = 0
) -> dict[str, dict[str, pd.DataFrame]]:
    """Across tasks: the IQM of normalised validation scores at each share of the budget, with
    its 95% stratified-bootstrap CI (tasks are the strata, seeds the runs), per metric and
    method. A task enters a method's curve when it has a reference (the in-range test set's)
    and that method's points; a share is kept when every such task reached it.

    Returns:
        ``{metric: {method: frame}}``, each frame with columns ``share``, ``iqm``, ``low``,
        ``high``, ``tasks`` and ``min_runs`` (the fewest runs of a task at that share; with
        one, the interval understates the uncertainty), the metrics of the curve panels
        (:func:`~robench.report.plots.curve_panels`; UOR methods at each panel's k); ``{}``
        without references.
    """
    from robench.stats.aggregate import iqm_interval

    out: dict[str, dict[str, pd.DataFrame]] = {}
    if report.references.empty:
        return out
    for _col, panel_k, _title, metric in curve_panels():
        for method in report.methods:
            per_task = {}
            for task in report.tasks:
                ref = _reference(report, metric, task)
                k = nearest_k(report, method, task, panel_k)
                frame = points(report, method, task, k, metric)
                if ref is None or frame.empty:
                    continue
                frame = frame.assign(score=(frame["value"] - ref[0]) / (ref[1] - ref[0]))
                per_task[task] = frame.pivot_table(
                    index="share", columns="trial_id", values="score"
                )
            if not per_task:
                continue
            shares = sorted(set.intersection(*(set(f.index) for f in per_task.values())))
            rows = []
            for share in shares:
                scores = {t: f.loc[share].dropna().to_numpy() for t, f in per_task.items()}
                est = iqm_interval(scores, reps=reps, seed=seed)
                fewest = min(len(v) for v in scores.values())
                rows.append((share, est.point, est.low, est.high, len(per_task), fewest))
            if rows:
                out.setdefault(metric, {})[method] = pd.DataFrame(
                    rows, columns=["share", "iqm", "low", "high", "tasks", "min_runs"]
                )
    return out


def plot_validation_aggregate(
    report: Report, out: str | Path, *, reps: int = 2000, seed: int = 0
) -> dict:
    """:func:`validation_aggregate` drawn: one panel per metric, the IQM against the share of
    the budget with its 95% CI band, per method.

    Returns:
        ``{method: {metric: (points, 3) array of (iqm, low, high)}}``; ``{}`` without data.
    """
    data = validation_aggregate(report, reps=reps, seed=seed)
    if not data:
        return {}
    plt = pyplot()
    panels = curve_panels()
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4), dpi=100)
    drawn: dict = {}
    for ax, (_col, _panel_k, title, metric) in zip(axes, panels):
        for method, frame in data.get(metric, {}).items():
            values = frame[["iqm", "low", "high"]].to_numpy()
            color = f"C{report.methods.index(method) % 10}"
            ax.plot(
                frame["share"],
                values[:, 0],
                marker="o",
                markersize=3,
                color=color,
                label=method_label(method),
            )
            ax.fill_between(frame["share"], values[:, 1], values[:, 2], alpha=0.2, color=color)
            drawn.setdefault(method, {})[metric] = values
        ax.set_title(f"{title}: IQM across tasks")
        ax.set_xlabel("share of the training budget")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    sentence = report.aggregate_info.get("normalisation", "normalised per task")
    return save_panels(
        fig,
        axes,
        drawn,
        out,
        ylabel="normalised score (95% CI)",
        title=f"Learning curves on held-out environments across tasks ({sentence})",
    )
