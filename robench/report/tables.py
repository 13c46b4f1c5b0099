"""From a results store to the paper's tables, with the statistics six noisy seeds call for.

**The matching rule** (the paper's Tables 2–4): a UOR method is scored on E_0 by its trials
trained at k = 0, on E_1 by those trained at k = 1, and on E_21 and the worst-10% by those
trained at k = 21; a baseline, trained once, is scored on every metric. Extra metrics E_k
(``ks``) use the UOR trials trained at k if there are any, else those trained at the closest
k (the tidy table's ``train_k`` says which). Every value is recomputed from the trials'
``eval.csv``, so any k costs nothing. Failed or missing trials are counted, never averaged.

**Test sets.** Every table and statistic exists per test set (``test_set`` in each frame):
``in-range``, the paper's, and any other set the trials were evaluated on (``out-of-range``,
…); an ``eval.csv`` written before test sets existed is in-range only.

It also holds :class:`Report` (the tidy result that the other report modules fill in and
:mod:`robench.report.render` prints), :func:`test_set_view`, and the paper's published values
(:func:`paper_tables`, :func:`rank_agreement`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from robench import metrics
from robench.folder import EVAL, TRIAL_JSON
from robench.registry import did_you_mean
from robench.stats import registry
from robench.study.report_block import BASELINE, ReportError
from robench.study.store import load_trials
from robench.task import IN_RANGE
from robench.words import plural

# metric -> (k of E_k, or None for another metric; the k UOR methods must be trained at),
# from the metric registry (robench/stats/registry.py)
PAPER_METRICS: dict[str, tuple[float | None, float]] = {
    name: (registry.metric(name).k, registry.metric(name).train_k) for name in registry.PAPER
}


def metric_value(returns: np.ndarray, metric: str) -> float:
    """The registered metric ``metric`` (``E1``, ``worst10``, ``E2.5``, ``cvar5``) of returns."""
    return registry.metric(metric)(returns)


def metric_specs(
    ks: tuple[float, ...], extra: tuple[str, ...] = ()
) -> dict[str, tuple[float | None, float]]:
    """The paper's metrics, E_k for each of ``ks``, then the registered ``extra`` ones."""
    specs = dict(PAPER_METRICS)
    for k in ks:
        specs.setdefault(f"E{k:g}", (float(k), float(k)))
    for name in extra:
        entry = registry.metric(name)
        specs.setdefault(entry.name, (entry.k, entry.train_k))
    return specs


PLANNED_COLUMNS = ["suite", "trial_id", "method", "task", "seed", "train_k", "status", "path"]


def suites_in(root: Path) -> list[str]:
    """Folders of ``root`` that hold a suite (a manifest or trial folders)."""
    if not root.is_dir():
        return []
    out = []
    for d in sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")):
        if (d / "suite.json").exists() or any((t / TRIAL_JSON).exists() for t in d.iterdir()):
            out.append(d.name)
    return out


def _planned(root: Path, suite: str, trials: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """One suite's planned trials (from its manifest ``suite.json``) with their status, and the
    notes a reader needs: folders the manifest does not list are left out and counted,
    incomplete ones are named, mixed code versions are said."""
    from robench.study.store import read_manifest

    notes: list[str] = []
    rows = []
    here = trials[trials["suite"] == suite] if len(trials) else trials
    status = {r.trial_id: r.status for r in here.itertuples()} if len(here) else {}
    # a trial's k as its record has it (its resolved method's k); the plan's only for a trial
    # not yet run
    recorded = {}
    if len(here) and "k" in here.columns:
        recorded = {r.trial_id: None if pd.isna(r.k) else r.k for r in here.itertuples()}
    manifest = read_manifest(root / suite)
    if manifest is not None:
        for tid, spec in manifest["trials"].items():
            k = recorded[tid] if tid in recorded else spec.get("method_config", {}).get("k")
            rows.append(
                {
                    "suite": suite,
                    "trial_id": tid,
                    "method": spec["method"],
                    "task": spec["task"],
                    "seed": spec["seed"],
                    "train_k": None if k is None else float(k),
                    "status": status.get(tid, "missing"),
                    "path": str(root / suite / tid),
                }
            )
        unlisted = sorted(set(status) - set(manifest["trials"]))
        if unlisted:
            notes.append(
                f"{plural(len(unlisted), 'trial folder')} in {root / suite} "
                f"{'is' if len(unlisted) == 1 else 'are'} not in the suite's "
                "manifest (an older plan under the same name) and are left out."
            )
    else:  # a store written without a manifest: every folder is a trial of the suite
        for r in here.itertuples():
            k = getattr(r, "k", None)
            rows.append(
                {
                    "suite": suite,
                    "trial_id": r.trial_id,
                    "method": r.method,
                    "task": r.task,
                    "seed": r.seed,
                    "train_k": None if k is None or pd.isna(k) else float(k),
                    "status": r.status,
                    "path": r.path,
                }
            )
    planned = pd.DataFrame(rows, columns=PLANNED_COLUMNS)
    if len(here):
        listed = here[here["trial_id"].isin(set(planned["trial_id"]))]
        bad = listed[listed["status"] == "incomplete"]
        if len(bad):
            reasons = "; ".join(f"{r.trial_id}: {r.reason}" for r in bad.head(3).itertuples())
            more = "" if len(bad) <= 3 else f"; and {len(bad) - 3} more"
            notes.append(
                f"{plural(len(bad), 'trial')} {'is' if len(bad) == 1 else 'are'} incomplete or "
                f"corrupt and left out ({reasons}{more}); "
                "`robench run` trains them again."
            )
        if "versions" in listed:
            note = _stale_note(listed[listed["status"] == "done"], manifest)
            if note:
                notes.append(note)
        if "env_steps" in listed:
            note = _overshoot_note(listed[listed["status"] == "done"], manifest)
            if note:
                notes.append(note)
    return planned, notes


def _overshoot_note(done: pd.DataFrame, manifest: dict[str, Any] | None) -> str | None:
    """How far the finished trials of an env-step budget went past it (the last iteration
    runs whole): the median and the most, or None when none went past."""
    if manifest is None:
        return None
    past = []
    for r in done.itertuples():
        budget = (manifest["trials"].get(r.trial_id) or {}).get("budget") or {}
        amount = budget.get("env_steps") if isinstance(budget, dict) else None
        if isinstance(amount, (int, float)) and amount > 0 and r.env_steps == r.env_steps:
            past.append((float(r.env_steps) / amount - 1, r.trial_id, int(r.env_steps), amount))
    if not past or max(p for p, *_ in past) <= 0:
        return None
    most, tid, steps, amount = max(past)
    median = float(np.median([p for p, *_ in past]))
    return (
        f"the trials ran past their env-step budgets by {_share(median)} (median) and at most "
        f"{_share(most)} ({tid}: {steps:,} env steps of {int(amount):,}): the last iteration "
        "always runs whole (docs/suites.md)."
    )


def _share(x: float) -> str:
    """A share as a percentage to one decimal under 10% (``1.5%``, where ``.0%`` said ``1%``
    of 1,014,920 steps of 1,000,000), whole above (``25%``)."""
    return f"{x:.0%}" if abs(x) >= 0.1 or x == 0 else f"{x:.1%}"


def _current_versions(spec: dict[str, Any]) -> str | None:
    """The declared versions a trial's spec runs under in this checkout, described as the
    store describes a record's; None when that cannot be known without running code (a
    method or task that only a plugin provides: a report never runs a plugin)."""
    from robench.api import make_task
    from robench.method import make_method
    from robench.versions import CORE_VERSION, Versions

    try:
        method = make_method(spec["method"], spec.get("method_config") or {})
        task = make_task(spec["task"])
    except Exception:  # unknown here (a plugin's name) or no longer valid
        return None
    return Versions(CORE_VERSION, int(type(method).version), int(task.version)).describe()


def _stale_note(done: pd.DataFrame, manifest: dict[str, Any] | None) -> str | None:
    """The finished trials whose declared versions are not the current ones for their method
    and task, or unknown, with what they ran under; None when there are none. Versions that
    differ between methods are no news (a fresh store of UOR at method version 1 beside
    baselines at 0 was once said to mix two sets): only a trial `robench run --rerun-stale`
    would retrain is."""
    if manifest is None:
        return None
    stale: dict[tuple[str, str], list[str]] = {}
    for r in done.itertuples():
        spec = manifest["trials"].get(r.trial_id)
        current = None if spec is None else _current_versions(spec)
        if current is None:
            continue
        recorded = r.versions if isinstance(r.versions, str) else None
        if recorded != current:
            key = (recorded or "unknown versions", current)
            stale.setdefault(key, []).append(f"{spec['method']} on {spec['task']}")
    if not stale:
        return None
    n = sum(len(v) for v in stale.values())
    groups = [
        f"{', '.join(dict.fromkeys(who))}: {was}, now {now}"
        for (was, now), who in sorted(stale.items())
    ]
    return (
        f"{plural(n, 'finished trial')} ran under other declared versions than this "
        f"checkout's for {'its' if n == 1 else 'their'} method and task ({'; '.join(groups)}); "
        "`robench run --rerun-stale` retrains them."
    )


def trial_scores(
    root: str | Path,
    suite: str | None = None,
    ks: tuple[float, ...] = (),
    extra: tuple[str, ...] = (),
) -> tuple[pd.DataFrame, pd.DataFrame, list[str]]:
    """Per finished trial of one suite, every metric recomputed from its eval.csv.

    With ``suite`` None, ``root`` must hold exactly one suite (or be one suite's folder):
    trials of different suites are never pooled.

    Returns:
        ``(scores, planned, notes)``: ``scores`` has one row per (trial, test set, metric) with
        columns ``suite, trial_id, method, task, seed, train_k, test_set, metric, value``;
        ``planned`` one row per planned trial with its ``status`` (done, failed, incomplete,
        missing); ``notes`` what was left out and why.
    """
    root = Path(root)
    if not root.exists():
        raise ReportError(f"{root}: no results here (run a suite first: robench run SUITE)")
    if (root / "suite.json").exists() and suite is None:  # given one suite's own folder
        root, suite = root.parent, root.name
    if suite is None:
        suites = suites_in(root)
        if len(suites) > 1:
            raise ReportError(
                f"{root} holds {len(suites)} suites ({', '.join(suites)}); report one at a "
                "time with --suite NAME (trials of different suites are never pooled)",
            )
        if not suites:
            raise ReportError(f"{root}: the store holds no trials (run a suite first)")
        suite = suites[0]
    elif not (root / suite).is_dir():
        raise ReportError(f"{root}: no suite {suite!r} here{did_you_mean(suite, suites_in(root))}")
    trials = load_trials(root, suite)
    planned, notes = _planned(root, suite, trials)
    if planned.empty:
        raise ReportError(f"{root / suite}: the store holds no trials (run a suite first)")
    done = planned[planned["status"] == "done"]
    if done.empty:
        counts = planned["status"].value_counts().to_dict()
        summary = ", ".join(f"{v} {k}" for k, v in counts.items())
        failed = counts.get("failed", 0)
        advice = (
            "see each failed trial's error.txt, or rerun the suite to resume"
            if failed
            else "wait for the run to finish a trial, or rerun the suite to resume"
        )
        raise ReportError(f"{root / suite}: no finished trial to report ({summary}); {advice}")
    specs = metric_specs(ks, extra)
    rows = []
    for r in done.itertuples():
        for test_set, returns in _returns_by_test_set(Path(r.path) / EVAL).items():
            for metric in specs:
                rows.append(
                    {
                        "suite": r.suite,
                        "trial_id": r.trial_id,
                        "method": r.method,
                        "task": r.task,
                        "seed": r.seed,
                        "train_k": r.train_k,
                        "test_set": test_set,
                        "metric": metric,
                        "value": metric_value(returns, metric),
                    }
                )
    return pd.DataFrame(rows), planned, notes


def _returns_by_test_set(path: Path) -> dict[str, np.ndarray]:
    """A trial's test returns per test set (an eval.csv without ``test_set``: in-range), and
    the sets evaluated after training (``robench evaluate``) with the trial's own protocol."""
    ev = pd.read_csv(path)
    if "test_set" not in ev:
        out = {IN_RANGE: ev["return"].to_numpy()}
    else:
        out = {str(n): g["return"].to_numpy() for n, g in ev.groupby("test_set", sort=False)}
    from robench.study.scoring import later_test_sets

    for name, frame in later_test_sets(path.parent).items():
        out.setdefault(name, frame["return"].to_numpy())
    return out


def _select_k(available: list[float], wanted: float) -> float:
    return min(available, key=lambda k: (abs(k - wanted), k))


def trial_dirs(report: Report, method: str, task: str, train_k) -> list[Path]:
    """The folders of a method's finished trials on a task at ``train_k`` (None: no k)."""
    p = report.planned
    sel = p[(p.method == method) & (p.task == task) & (p.status == "done")]
    sel = sel[sel.train_k.isna()] if train_k is None else sel[sel.train_k == train_k]
    return [Path(r.path) for r in sel.itertuples()]


def nearest_k(report: Report, method: str, task: str, wanted: float):
    """The training k of a method's trials on a task nearest ``wanted`` (the smaller on a
    tie), or None where its trials have no k (the tables' matching rule)."""
    p = report.planned[(report.planned.method == method) & (report.planned.task == task)]
    ks = sorted(p.train_k.dropna().unique())
    if not ks:
        return None
    return _select_k(ks, wanted)


@dataclass
class Report:
    """Tidy results: ``table`` (task, method, train_k, metric, mean, std, n, planned, failed,
    test_set) and ``stats`` (task, method, metric, statistic, iqm, ci_low, ci_high, p_improve,
    test_set; ``iqm`` is the IQM over seeds, or their mean where ``statistic`` says so: below 4
    seeds).
    ``test_sets`` lists the sets reported, the paper's (``in-range``) first.

    The statistics across tasks: ``aggregate`` (test_set, metric and the columns of
    :func:`robench.stats.aggregate.aggregate_table` against DR-G), ``references`` (test_set, metric,
    task, low, low_source, high, high_source, used), ``normalised`` (one row per trial, test
    set and metric: its ``value`` and normalised ``score``), ``aggregate_info`` (the
    normalisation sentence, bootstrap reps and seed, the random policy's protocol) and
    ``aggregate_notes`` (what was left out of them, and why)."""

    table: pd.DataFrame
    stats: pd.DataFrame
    scores: pd.DataFrame
    planned: pd.DataFrame
    metrics: list[str]
    tasks: list[str]
    methods: list[str]
    notes: list[str] = field(default_factory=list)
    test_sets: list[str] = field(default_factory=lambda: [IN_RANGE])
    aggregate: pd.DataFrame = field(default_factory=pd.DataFrame)
    references: pd.DataFrame = field(default_factory=pd.DataFrame)
    normalized: pd.DataFrame = field(default_factory=pd.DataFrame)
    aggregate_info: dict[str, Any] = field(default_factory=dict)
    aggregate_notes: list[str] = field(default_factory=list)
    diagnostics: pd.DataFrame = field(default_factory=pd.DataFrame)
    """What each method did in training
    (:func:`~robench.report.diagnostics.training_diagnostics`)."""
    claims: pd.DataFrame = field(default_factory=pd.DataFrame)
    """The suite's ``report.claims`` tested across tasks
    (:func:`robench.report.claims.assess_claims`); empty when it declares none."""
    provenance: dict[str, Any] = field(default_factory=dict)
    """Which code computed the finished trials
    (:func:`~robench.study.provenance.trial_provenance`)."""

    def _in(self, frame: pd.DataFrame, test_set: str | None) -> pd.DataFrame:
        name = self.test_sets[0] if test_set is None else test_set
        return frame[frame["test_set"] == name] if "test_set" in frame else frame

    def cell(
        self, metric: str, method: str, task: str, test_set: str | None = None
    ) -> pd.Series | None:
        """One table cell's row; ``test_set`` None: the report's first set."""
        t = self._in(self.table, test_set)
        hit = t[(t.metric == metric) & (t.method == method) & (t.task == task)]
        return None if hit.empty else hit.iloc[0]

    def best(self, metric: str, task: str, test_set: str | None = None) -> str | None:
        """The method with the highest mean in a column (of the first test set by default)."""
        t = self._in(self.table, test_set)
        t = t[(t.metric == metric) & (t.task == task)]
        t = t[t["n"] > 0]
        return None if t.empty else str(t.loc[t["mean"].idxmax(), "method"])

    def best_methods(
        self, metric: str, task: str, same: Callable[[float], str] = repr
    ) -> list[str]:
        """Every method whose mean ties the highest in a column, in the report's order: ties
        as ``same`` writes a mean (a table passes its own format, so that two cells that read
        alike are both marked: of three methods at 1000.0, only the first once was)."""
        t = self._in(self.table, None)
        t = t[(t.metric == metric) & (t.task == task) & (t["n"] > 0)]
        if t.empty:
            return []
        top = same(float(t["mean"].max()))
        return [str(r.method) for r in t.itertuples() if same(float(r.mean)) == top]

    @property
    def has_uor(self) -> bool:
        """Whether any method of the report was trained at a preference degree k."""
        return bool(self.table["train_k"].notna().any()) if "train_k" in self.table else False

    def for_test_set(self, name: str) -> Report:
        """The same report restricted to one test set (what a renderer prints per set)."""
        return dataclasses.replace(
            self,
            table=self._in(self.table, name),
            stats=self._in(self.stats, name),
            scores=self._in(self.scores, name),
            aggregate=self._in(self.aggregate, name),
            references=self._in(self.references, name),
            normalized=self._in(self.normalized, name),
            test_sets=[name],
        )


def per_task_tables(
    scores: pd.DataFrame,
    planned: pd.DataFrame,
    specs: dict[str, tuple[float | None, float]],
    tasks: list[str],
    method_names: list[str],
    rng: np.random.Generator,
    n_resamples: int,
) -> tuple[list[dict], list[dict]]:
    """The table rows and statistics rows of one test set's scores."""
    rows, stat_rows = [], []
    for metric, (_, train_k) in specs.items():
        for task in tasks:
            per_method: dict[str, np.ndarray] = {}
            for method in method_names:
                plan = planned[(planned.method == method) & (planned.task == task)]
                if plan.empty:
                    continue
                sel_k = None
                if plan["train_k"].notna().any():
                    available = sorted(plan["train_k"].dropna().unique())
                    sel_k = _select_k(available, train_k)
                    plan = plan[plan["train_k"] == sel_k]
                s = scores[
                    (scores.method == method) & (scores.task == task) & (scores.metric == metric)
                ]
                s = s[s["train_k"].isna()] if sel_k is None else s[s["train_k"] == sel_k]
                values = s["value"].to_numpy()
                per_method[method] = values
                rows.append(
                    {
                        "task": task,
                        "method": method,
                        "train_k": sel_k,
                        "metric": metric,
                        "mean": float(values.mean()) if len(values) else np.nan,
                        "std": float(values.std(ddof=1)) if len(values) > 1 else np.nan,
                        "n": len(values),
                        "planned": len(plan),
                        "failed": int((plan["status"] == "failed").sum()),
                    }
                )
            base = per_method.get(BASELINE)
            for method, values in per_method.items():
                if len(values) == 0:
                    continue
                # the IQM trims whole runs: with fewer than 4 seeds it cuts none and is the
                # mean, so call it that
                name = "IQM" if len(values) >= 4 else "mean"
                point, lo, hi = metrics.bootstrap_ci(
                    values,
                    metrics.iqm if name == "IQM" else np.mean,
                    rng=rng,
                    n_resamples=n_resamples,
                )
                p = (
                    metrics.probability_of_improvement(values, base)
                    if base is not None and len(base) and method != BASELINE
                    else np.nan
                )
                stat_rows.append(
                    {
                        "task": task,
                        "method": method,
                        "metric": metric,
                        "statistic": name,
                        "n": len(values),
                        "iqm": point,
                        "ci_low": lo,
                        "ci_high": hi,
                        "p_improve": p,
                    }
                )
    return rows, stat_rows


def test_set_view(report: Report, name: str, folder: str | Path) -> Report:
    """``report`` with each finished trial's folder replaced, where its eval.csv holds other
    test sets too, by one under ``folder`` whose eval.csv holds only set ``name``: what a
    figure that reads eval.csv itself (:func:`robench.report.plots.plot_art`) draws one set from."""
    folder = Path(folder)
    planned = report.planned.copy()
    for i, r in planned.iterrows():
        path = Path(r["path"])
        if r["status"] != "done" or not (path / EVAL).exists():
            continue
        ev = pd.read_csv(path / EVAL)
        if "test_set" not in ev and name == IN_RANGE:
            continue
        kept = ev[ev["test_set"] == name] if "test_set" in ev else ev.iloc[0:0]
        if len(kept) == len(ev):
            continue
        if kept.empty:  # not evaluated on this set: nothing to draw
            planned.at[i, "status"] = "missing"
            continue
        view = folder / name / str(r["trial_id"])
        view.mkdir(parents=True, exist_ok=True)
        kept.to_csv(view / EVAL, index=False)
        planned.at[i, "path"] = str(view)
    return dataclasses.replace(report.for_test_set(name), planned=planned)


PAPER_METHODS = {
    "dr-u": "DR-U",
    "dr-g": "DR-G",
    "epopt": "EPOpt",
    "mrpo": "MRPO",
    "db-uor": "DB-UOR",
    "df-uor": "DF-UOR",
}
"""robench's name of each method of the paper → the name its tables use."""
PAPER_TASKS = {
    "reacher": "Reacher",
    "hopper": "Hopper",
    "half-cheetah": "HalfCheetah",
    "humanoid": "Humanoid",
    "ant": "Ant",
    "walker2d": "Walker2d",
}
"""robench's name of each task of the paper → the name its tables use."""


def paper_tables() -> pd.DataFrame:
    """The published values (``table, metric, method, task, mean, std``), with robench names."""
    path = files("robench") / "data" / "paper_tables.csv"
    df = pd.read_csv(path)
    df["method"] = df["method"].map({v: k for k, v in PAPER_METHODS.items()})
    df["task"] = df["task"].map({v: k for k, v in PAPER_TASKS.items()})
    return df


def rank_agreement(report: Report, metric: str) -> dict[str, float]:
    """Kendall τ between our method ordering and the paper's, per task column."""
    from scipy.stats import kendalltau

    paper = paper_tables()
    out = {}
    for task in report.tasks:
        ours = report.table[
            (report.table.metric == metric) & (report.table.task == task) & (report.table.n > 0)
        ].set_index("method")["mean"]
        theirs = paper[(paper.metric == metric) & (paper.task == task)].set_index("method")["mean"]
        common = [m for m in ours.index if m in theirs.index]
        if len(common) >= 2:
            tau = kendalltau(ours[common].to_numpy(), theirs[common].to_numpy()).statistic
            out[task] = float(tau)
    return out
