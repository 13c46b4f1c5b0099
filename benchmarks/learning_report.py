"""What the learning check's runs say: per robot statistics, verdicts, the report and the figure.

``benchmarks/learning.py`` runs the check and calls these; they read only the runs it stores
(``learning-all-DATE.json``), so ``python benchmarks/learning.py --report-only --out FILE``
rebuilds the text, the figure and the docs table from a finished or half-finished file.
Computing (:func:`summarise`, :func:`compare`, :func:`pace`) and rendering (:func:`render_text`,
:func:`docs_table`, :func:`plot_curves`) live apart: pure functions compute the numbers, so
that tests check them without drawing anything, and the views call them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import robench as _robench  # noqa: F401  first: it pins the numeric kernels before numpy loads

# isort: split

import numpy as np

ROBOTS = ("hopper", "half-cheetah", "walker2d", "ant", "humanoid", "reacher")
"""Every robot of the paper, in the order of the check's last line."""

ALPHA = 0.05
"""Welch's test level below which a difference is called beyond noise."""

PENDING = "pending"
"""The last line's marker for a robot whose seeds are not all run on both sides."""

DOCS_START = "<!-- learning-table:start (benchmarks/learning.py --docs writes it) -->"
DOCS_END = "<!-- learning-table:end -->"


def ratio(robench_mean: float, sb3_mean: float) -> float | None:
    """robench against SB3 as one number, > 1 when robench scores higher.

    Positive returns: ``robench / sb3``. Negative returns (Reacher's are costs, distance and
    control, below 0): ``sb3 / robench``, the ratio of the costs, so that 0.9 means the same
    thing on every robot (robench's score 10 % worse). Means of opposite signs, or a zero
    mean, have no ratio: None.
    """
    if robench_mean > 0 and sb3_mean > 0:
        return robench_mean / sb3_mean
    if robench_mean < 0 and sb3_mean < 0:
        return sb3_mean / robench_mean
    return None


@dataclass(frozen=True)
class Side:
    """One side's runs on one robot."""

    n: int
    """Finished seeds."""
    mean: float
    """Mean final score over the seeds (nan when n is 0)."""
    std: float
    """Sample standard deviation over the seeds (ddof 1; nan when n < 2)."""
    steps_per_s: float
    """Env steps per second of training per worker, wall clock (evaluation excluded)."""
    steps_per_cpu_s: float
    """Env steps per CPU second of the training process (what an idle core would give)."""


@dataclass(frozen=True)
class Comparison:
    """robench against SB3 on one robot's final scores."""

    ratio: float | None
    """:func:`ratio` of the means."""
    interval: tuple[float, float] | None
    """95 % bootstrap percentile interval of the ratio (seeds resampled within each side)."""
    t: float | None
    """Welch's t statistic (robench − SB3)."""
    p: float | None
    """Welch's two-sided p-value."""
    verdict: str
    """The finding in words, no stronger than the seeds allow."""


def side_stats(runs: Sequence[Mapping]) -> Side:
    """:class:`Side` of the runs of one side on one robot (each with ``return``,
    ``env_steps``, ``train_seconds`` and ``train_cpu_seconds``)."""
    scores = np.array([r["return"] for r in runs], dtype=float)
    n = len(scores)
    wall = [r["env_steps"] / r["train_seconds"] for r in runs if r.get("train_seconds")]
    cpu = [r["env_steps"] / r["train_cpu_seconds"] for r in runs if r.get("train_cpu_seconds")]
    return Side(
        n=n,
        mean=float(scores.mean()) if n else float("nan"),
        std=float(scores.std(ddof=1)) if n > 1 else float("nan"),
        steps_per_s=float(np.mean(wall)) if wall else float("nan"),
        steps_per_cpu_s=float(np.mean(cpu)) if cpu else float("nan"),
    )


def compare(
    robench: Sequence[float], sb3: Sequence[float], *, resamples: int = 10_000, seed: int = 0
) -> Comparison:
    """Welch's t-test and a bootstrap interval of :func:`ratio` on two sides' final scores.

    The verdict says "within noise" when Welch's p is ≥ :data:`ALPHA`, and "above" or "below
    SB3 beyond noise" otherwise; it gives the interval, which says how large a gap the seeds
    could have missed. Fewer than two seeds on a side give no test.
    """
    from scipy import stats

    a, b = np.asarray(robench, dtype=float), np.asarray(sb3, dtype=float)
    if len(a) == 0 or len(b) == 0:
        missing = (
            "not run yet"
            if len(a) + len(b) == 0
            else f"no {'SB3' if len(a) else 'robench'} run yet"
        )
        return Comparison(None, None, None, None, missing)
    r = ratio(float(a.mean()), float(b.mean()))
    if len(a) < 2 or len(b) < 2:
        return Comparison(r, None, None, None, f"too few seeds for a test ({len(a)} + {len(b)})")
    test = stats.ttest_ind(a, b, equal_var=False)
    t, p = float(test.statistic), float(test.pvalue)

    def statistic(x, y, axis=-1):
        mx, my = np.mean(x, axis=axis), np.mean(y, axis=axis)
        pos, neg = (mx > 0) & (my > 0), (mx < 0) & (my < 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(pos, mx / my, np.where(neg, my / mx, np.nan))

    boot = stats.bootstrap(
        (a, b),
        statistic,
        n_resamples=resamples,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(seed),
    )
    lo, hi = float(boot.confidence_interval.low), float(boot.confidence_interval.high)
    interval = (lo, hi) if np.isfinite(lo) and np.isfinite(hi) else None
    n = f"{len(a)} + {len(b)} seeds"
    where = f"ratio interval {lo:.2f}–{hi:.2f}" if interval else "no ratio interval"
    if not np.isfinite(p):  # both sides constant
        words = "no test: both sides gave constant scores"
    elif p >= ALPHA:
        words = "within noise of SB3"
    else:
        words = f"{'above' if t > 0 else 'below'} SB3 beyond noise"
    return Comparison(r, interval, t, p, f"{words} (Welch p = {p:.2g}, {n}; {where})")


@dataclass(frozen=True)
class Plan:
    """What the check runs on one robot."""

    task: str
    """Registry name of the robot."""
    budget_env_steps: int
    """Env steps each run trains for."""
    seeds: tuple[int, ...]
    """Seeds a side."""


@dataclass(frozen=True)
class Robot:
    """Everything the check says about one robot."""

    plan: Plan
    robench: Side
    sb3: Side
    comparison: Comparison

    @property
    def complete(self) -> bool:
        """Every planned seed has run on both sides."""
        n = len(self.plan.seeds)
        return self.robench.n >= n and self.sb3.n >= n


def summarize(runs: Sequence[Mapping], plan: Mapping[str, Mapping]) -> list[Robot]:
    """One :class:`Robot` per robot of ``plan`` (``task -> {budget_env_steps, seeds}``), in
    :data:`ROBOTS` order, from the runs at that robot's budget."""
    out = []
    for task in [t for t in ROBOTS if t in plan] + [t for t in plan if t not in ROBOTS]:
        budget = int(plan[task]["budget_env_steps"])
        mine = [r for r in runs if r["task"] == task and r["budget_env_steps"] == budget]
        by_side = {s: [r for r in mine if r["side"] == s] for s in ("robench", "sb3")}
        out.append(
            Robot(
                plan=Plan(task, budget, tuple(plan[task]["seeds"])),
                robench=side_stats(by_side["robench"]),
                sb3=side_stats(by_side["sb3"]),
                comparison=compare(
                    [r["return"] for r in by_side["robench"]],
                    [r["return"] for r in by_side["sb3"]],
                ),
            )
        )
    return out


PACE_SHARES = (0.2, 0.5, 1.0)
"""The shares of the budget at which :func:`pace` reads each side's mean learning curve."""


@dataclass(frozen=True)
class Pace:
    """How fast each side learns on one robot, from the runs' evaluation curves."""

    scores: Mapping[str, tuple[float, ...]]
    """Per side, its mean curve's value at each of :data:`PACE_SHARES` of the budget: the
    first point at or past that many env steps (nan where a side has no such point); the
    last is the final scores' mean."""
    reach: float | None
    """The share of the budget (mean env steps over the budget) of the first point of
    robench's mean curve at or above SB3's mean final score; None when no point is, or a side
    has no curve."""
    measured: bool
    """Both sides have a curve (so a None :attr:`reach` means "not within the budget")."""


def mean_curve(runs: Sequence[Mapping]) -> tuple[np.ndarray, np.ndarray]:
    """The mean over runs of their evaluation curves, point by point, cut to the shortest
    curve: (mean env steps, mean return). The last point is the final score."""
    curves = [r["eval_curve"] for r in runs if r.get("eval_curve")]
    points = min((len(c["return"]) for c in curves), default=0)
    if not points:
        return np.array([]), np.array([])
    x = np.mean([c["env_steps"][:points] for c in curves], axis=0)
    y = np.mean([c["return"][:points] for c in curves], axis=0)
    return x, y


def pace(runs: Sequence[Mapping], plan: Plan) -> Pace:
    """:class:`Pace` of one robot from its runs at ``plan``'s budget."""
    budget = plan.budget_env_steps
    mine = [r for r in runs if r["task"] == plan.task and r["budget_env_steps"] == budget]
    curves = {s: mean_curve([r for r in mine if r["side"] == s]) for s in ("robench", "sb3")}
    scores = {}
    for side, (x, y) in curves.items():
        values = []
        for share in PACE_SHARES:
            past = np.flatnonzero(x >= int(share * budget))
            values.append(float(y[past[0]]) if len(past) else float("nan"))
        scores[side] = tuple(values)
    (x, y), (_, sb3) = curves["robench"], curves["sb3"]
    measured = bool(len(y) and len(sb3))
    hits = np.flatnonzero(y >= sb3[-1]) if measured else []
    reach = float(x[hits[0]] / budget) if len(hits) else None
    return Pace(scores, reach, measured)


def last_line(robots: Sequence[Robot]) -> str:
    """``learning robench/sb3: hopper X half-cheetah X …`` over all of :data:`ROBOTS`: the ratio
    to 2 decimals once every planned seed has run on both sides, :data:`PENDING` before, and
    ``n/a`` when the means' signs differ."""
    by_task = {r.plan.task: r for r in robots}
    cells = []
    for task in ROBOTS:
        robot = by_task.get(task)
        if robot is None or not robot.complete:
            value = PENDING
        elif robot.comparison.ratio is None:
            value = "n/a"
        else:
            value = f"{robot.comparison.ratio:.2f}"
        cells.append(f"{task} {value}")
    return "learning robench/sb3: " + " ".join(cells)


def _score(side: Side) -> str:
    if side.n == 0:
        return "—"
    std = f"{side.std:.1f}" if side.n > 1 else "n/a"
    return f"{side.mean:.1f} ± {std} (n = {side.n})"


def _rate(value: float) -> str:
    return f"{value:,.0f}" if np.isfinite(value) else "—"


def render_text(header: Sequence[str], runs: Sequence[Mapping], robots: Sequence[Robot]) -> str:
    """The ``.txt`` report: the header lines, one line per run, one block per robot, and
    :func:`last_line` last."""
    lines = list(header)
    lines.append("")
    for r in runs:
        lines.append(run_line(r))
    lines.append("")
    for robot in robots:
        c, plan = robot.comparison, robot.plan
        lines.append(f"{plan.task} ({plan.budget_env_steps:,} env steps, seeds {list(plan.seeds)})")
        for name, side in (("robench", robot.robench), ("sb3", robot.sb3)):
            lines.append(
                f"  {name:8s} {_score(side)}; {_rate(side.steps_per_s)} env steps/s per worker "
                f"({_rate(side.steps_per_cpu_s)} per CPU second)"
            )
        shown = "—" if c.ratio is None else f"{c.ratio:.2f}"
        status = "" if robot.complete else " [incomplete]"
        lines.append(f"  robench/sb3 {shown}: {c.verdict}{status}")
        lines.append(f"  {pace_line(pace(runs, plan))}")
    lines.append("")
    lines.append(last_line(robots))
    return "\n".join(lines) + "\n"


def _shares() -> str:
    return "/".join(f"{share:.0%}" for share in PACE_SHARES)


def _curve_scores(values: Sequence[float]) -> str:
    """Whole numbers, but one decimal below 100 in size (Reacher's costs of about −5)."""
    shown = (
        "—" if not np.isfinite(v) else f"{v:.0f}" if abs(v) >= 100 else f"{v:.1f}" for v in values
    )
    return " / ".join(shown)


def _reach(p: Pace) -> str:
    if not p.measured:
        return "—"
    return "not within the budget" if p.reach is None else f"{p.reach:.0%} of the budget"


def pace_line(p: Pace) -> str:
    """One robot's :class:`Pace` in words, for the text report."""
    return (
        f"mean curve at {_shares()} of the budget: robench {_curve_scores(p.scores['robench'])}, "
        f"sb3 {_curve_scores(p.scores['sb3'])}; robench reaches SB3's final mean at "
        f"{_reach(p)}"
    )


def run_line(r: Mapping) -> str:
    """One finished run: side, robot, seed, score, steps and speed."""
    rate = r["env_steps"] / r["train_seconds"] if r.get("train_seconds") else float("nan")
    return (
        f"{r['side']:8s} {r['task']:13s} seed {r['seed']:2d}: {r['return']:9.1f}  "
        f"({r['env_steps']:,} steps, {r['seconds']:.0f} s, {_rate(rate)} env steps/s)"
    )


def docs_table(
    robots: Sequence[Robot],
    notes: Mapping[str, tuple[str, str]],
    runs: Sequence[Mapping],
) -> str:
    """The docs page's three Markdown tables: the plan (per robot the budget, the seeds, the
    published result it should approach and why this budget; ``notes[task]`` is that
    ``(reference, why)``), the results (both sides' scores, the ratio and verdict, and both
    sides' env steps/s per worker) and the pace (each side's mean curve at
    :data:`PACE_SHARES` of the budget, when robench reaches SB3's final mean, and each side's
    minutes per 10⁶ env steps on one worker, from ``runs``)."""
    plan = [
        "| robot | budget (env steps) | seeds a side | published plain PPO | why this budget |",
        "|---|---|---|---|---|",
    ]
    results = [
        "| robot | robench | SB3 | robench/SB3 | verdict | env steps/s per worker: robench | SB3 |",
        "|---|---|---|---|---|---|---|",
    ]
    for robot in robots:
        reference, why = notes.get(robot.plan.task, ("—", "—"))
        plan.append(
            f"| {robot.plan.task} | {robot.plan.budget_env_steps:,} | {len(robot.plan.seeds)} "
            f"| {reference} | {why} |"
        )
        c = robot.comparison
        shown = "—" if c.ratio is None else f"{c.ratio:.2f}"
        if not robot.complete and robot.robench.n + robot.sb3.n:
            shown += " (incomplete)"
        results.append(
            f"| {robot.plan.task} | {_score(robot.robench)} | {_score(robot.sb3)} | {shown} "
            f"| {c.verdict} | {_rate(robot.robench.steps_per_s)} "
            f"| {_rate(robot.sb3.steps_per_s)} |"
        )
    paces = [
        f"| robot | mean curve at {_shares()} of the budget: robench | SB3 "
        "| robench reaches SB3's final mean at | minutes per 10⁶ env steps, one worker: robench "
        "| SB3 |",
        "|---|---|---|---|---|---|",
    ]
    for robot in robots:
        p = pace(runs, robot.plan)
        paces.append(
            f"| {robot.plan.task} | {_curve_scores(p.scores['robench'])} "
            f"| {_curve_scores(p.scores['sb3'])} | {_reach(p)} "
            f"| {_minutes(robot.robench.steps_per_s)} | {_minutes(robot.sb3.steps_per_s)} |"
        )
    return "\n\n".join("\n".join(t) for t in (plan, results, paces))


def _minutes(steps_per_s: float) -> str:
    return f"{1e6 / steps_per_s / 60:.1f}" if np.isfinite(steps_per_s) else "—"


def write_docs_table(page: Path, table: str, note: str) -> None:
    """Replace what lies between :data:`DOCS_START` and :data:`DOCS_END` on ``page`` with
    ``table`` and the sentence ``note`` (where its numbers come from)."""
    text = page.read_text()
    if DOCS_START not in text or DOCS_END not in text:
        raise ValueError(f"{page} has no {DOCS_START!r} … {DOCS_END!r} block to fill")
    head, rest = text.split(DOCS_START, 1)
    _, tail = rest.split(DOCS_END, 1)
    body = f"\n{table}\n\n{note}\n"
    page.write_text(head + DOCS_START + body + DOCS_END + tail)


def plot_curves(runs: Sequence[Mapping], robots: Sequence[Robot], path: Path) -> None:
    """Both sides' evaluation curves per robot (mean over seeds, each seed faint) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    steps = FuncFormatter(lambda x, _: f"{x / 1e6:g}M" if abs(x) >= 1e6 else f"{x / 1e3:g}k")

    cols = max(1, min(3, len(robots)))  # a one-robot file gets one panel
    rows = max(1, -(-len(robots) // cols))
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.8 * rows), squeeze=False)
    colours = {"robench": "tab:blue", "sb3": "tab:orange"}
    for ax, robot in zip(axes.flat, robots):
        for side in ("robench", "sb3"):
            mine = [
                r
                for r in runs
                if r["task"] == robot.plan.task
                and r["side"] == side
                and r["budget_env_steps"] == robot.plan.budget_env_steps
                and r.get("eval_curve")
            ]
            for r in mine:
                c = r["eval_curve"]
                ax.plot(c["env_steps"], c["return"], color=colours[side], alpha=0.25, lw=0.8)
            x, y = mean_curve(mine)
            if len(y):
                ax.plot(x, y, color=colours[side], lw=2, label=f"{side} (n = {len(mine)})")
        c = robot.comparison
        shown = "" if c.ratio is None else f", robench/SB3 {c.ratio:.2f}"
        ax.set_title(f"{robot.plan.task}{shown}", fontsize=11)
        ax.set_xlabel("env steps")
        ax.xaxis.set_major_formatter(steps)
        ax.set_ylabel("deterministic return")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=9, loc="best")
        else:
            ax.set_xticks([])
            ax.set_yticks([])
            ax.text(0.5, 0.5, "not run yet", ha="center", va="center", transform=ax.transAxes)
    for ax in list(axes.flat)[len(robots) :]:
        ax.axis("off")
    title = "Learning check: robench's PPO core beside SB3 PPO + VecNormalize"
    fig.suptitle(title if cols > 1 else "Learning check: robench beside SB3", fontsize=13)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
