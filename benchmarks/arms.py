"""The reproduction page's arms and disclosures, beside ``update_reproduction.py``:

- :func:`test_set_block`: an arm's test-set results (E_0, E_1, E_21, the worst 10%) on both
  test sets, mean ± std over seeds, per method and k;
- :func:`round_block`: the round-size arm against the main study's 16-episode trials of the
  same seeds: the weights' effective sample size per update, k = 21 against k = 1 on E_21 and
  the worst 10% on both test sets, DR-G beside them, and a sentence that the counts carry;
- :func:`selection_block`: how the UOR advantage rule was chosen (on the in-range test set), the
  same choice made on the training curves, and how many of the trials it was chosen on are
  trials of the study itself.

Every figure these blocks print comes from the stores; none is typed.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import robench  # noqa: F401  first: it pins the numeric kernels before numpy loads

# isort: split

import numpy as np
import pandas as pd

from robench.folder import CURVE, EVAL
from robench.report import method_label
from robench.report.formats import md_table

ROOT = Path(__file__).resolve().parent.parent
METRICS = (("E0", "E_0"), ("E1", "E_1"), ("E21", "E_21"), ("worst10", "worst 10%"))
UOR = ("db-uor", "df-uor")


def num(x: float) -> str:
    """A return or score: 3 significant figures below 100, whole numbers above, − for minus."""
    if x is None or not np.isfinite(x):
        return "–"
    text = f"{x:.0f}" if abs(x) >= 99.95 else f"{x:#.3g}" if abs(x) >= 0.995 else f"{x:.2f}"
    return text.replace("-", "−")


def _pm(values: pd.Series) -> str:
    v = values.to_numpy(float)
    if v.size == 0:
        return "–"
    if v.size == 1:
        return num(v[0])
    return f"{num(v.mean())} ± {num(v.std(ddof=1))}"


def _label(method: str, k) -> str:
    return method_label(method) + ("" if pd.isna(k) else f" k={k:g}")


def _groups(scores: pd.DataFrame, order: list[str]) -> list[tuple[str, float]]:
    """``(method, k)`` of the scores, in the report's method order, then by k."""
    keys = scores[["method", "train_k"]].drop_duplicates()
    rank = {m: i for i, m in enumerate(order)}
    keys = keys.assign(r=keys.method.map(rank), k=keys.train_k.astype(float).fillna(-1.0))
    return [(r.method, r.train_k) for r in keys.sort_values(["r", "k"]).itertuples()]


def _cell(scores: pd.DataFrame, method: str, k) -> pd.DataFrame:
    mine = scores[scores.method == method]
    return mine[mine.train_k.isna()] if pd.isna(k) else mine[mine.train_k == k]


def test_set_block(report, task: str, level: str = "####") -> str:
    """Per test set, one row per method and k: each metric's mean ± std over the seeds of the
    arm's finished trials on ``task`` (every metric of every trial, whatever its k)."""
    if report is None or report.scores.empty:
        return "No trial has finished yet."
    scores = report.scores[report.scores.task == task]
    parts = []
    for test_set in report.test_sets:
        here = scores[scores.test_set == test_set]
        body = []
        for method, k in _groups(here, list(report.methods)):
            cell = _cell(here, method, k)
            row = [_label(method, k)]
            row += [_pm(cell[cell.metric == m]["value"]) for m, _ in METRICS]
            row.append(f"{cell.seed.nunique()}")
            body.append(row)
        if body:
            header = ["method", *(t for _, t in METRICS), "seeds"]
            parts += [f"{level} {test_set}", "", md_table(header, body), ""]
    return "\n".join(parts).strip()


def _ess_per_update(report, task: str, seeds: set[int] | None = None) -> dict[tuple, float]:
    """``(method, k) → the mean over iterations and seeds of the weights' effective sample size
    per update, in episodes (the curve's ESS fraction times the round's episodes)."""
    planned = report.planned
    done = planned[(planned.status == "done") & (planned.task == task)]
    if seeds is not None:
        done = done[done.seed.isin(seeds)]
    out: dict[tuple, list[float]] = {}
    for r in done.itertuples():
        curve = pd.read_csv(Path(r.path) / CURVE)
        if "ess" not in curve or "episodes" not in curve:
            continue
        rounds = curve["episodes"].to_numpy(float)  # the iteration's own episodes
        out.setdefault((r.method, r.train_k), []).append(float(np.mean(curve["ess"] * rounds)))
    return {key: float(np.mean(v)) for key, v in out.items()}


def _means(report, task: str, seeds: set[int] | None = None) -> pd.DataFrame:
    s = report.scores[report.scores.task == task]
    if seeds is not None:
        s = s[s.seed.isin(seeds)]
    s = s.assign(k=s.train_k.astype(float).fillna(-1.0))
    return s.groupby(["test_set", "method", "k", "metric"])["value"].mean()


def round_block(round_report, main_report, task: str = "half-cheetah") -> tuple[str, dict]:
    """The round-size arm beside the main study's trials of the same task and seeds."""
    facts: dict[str, str] = {}
    # what the larger round carries besides its episodes per update, at the same updates: the
    # ratio of the two rounds' episodes per iteration (the arm's 100 to the study's 16)
    facts["round_ratio"] = f"{ROUND_SIZES[1] / ROUND_SIZES[0]:g}"
    if round_report is None or not (round_report.planned.status == "done").any():
        facts["round_sentence"] = "No trial of the round-size arm has finished yet."
        return "No trial of the round-size arm has finished yet.", facts
    seeds = set(round_report.planned.seed)
    arms = {"100": round_report, "16": main_report}
    ess = {name: _ess_per_update(r, task, seeds) for name, r in arms.items()}
    means = {name: _means(r, task, seeds) for name, r in arms.items()}
    parts = []
    # the effective round
    body = []
    for method in UOR:
        for k in (1.0, 21.0):
            cells = [ess[a].get((method, k)) for a in ("16", "100")]
            if any(c is not None for c in cells):
                body.append([_label(method, k), *("–" if c is None else f"{c:.1f}" for c in cells)])
    if body:
        header = ["method", "16 episodes per iteration", "100 episodes per iteration"]
        parts += ["#### The weights' effective sample size per update, in episodes", "",
                  md_table(header, body), ""]  # fmt: skip
    # k = 21 against k = 1, on its own target, at both round sizes
    wins = {a: {"E21": 0, "worst10": 0} for a in arms}
    rel: dict[str, list[float]] = {a: [] for a in arms}
    pairs = 0
    for test_set in round_report.test_sets:
        body = []
        for method in UOR:
            row, both = [method_label(method)], True
            cells = {}
            for metric in ("E21", "worst10"):
                for a in ("16", "100"):
                    m = means[a]
                    lo = m.get((test_set, method, 1.0, metric), np.nan)
                    hi = m.get((test_set, method, 21.0, metric), np.nan)
                    cells[(metric, a)] = (lo, hi)
                    both &= bool(np.isfinite(lo) and np.isfinite(hi))
                    row.append(f"{num(lo)} → {num(hi)}")
            if both:  # a pair counts only where both round sizes have both k
                pairs += 1
                for (metric, a), (lo, hi) in cells.items():
                    wins[a][metric] += int(hi > lo)
                    rel[a].append((hi - lo) / abs(lo))
            base = [
                means[a].get((test_set, "dr-g", -1.0, "worst10"), np.nan) for a in ("16", "100")
            ]
            row.append(" / ".join(num(b) for b in base))
            body.append(row)
        header = ["method", "E_21 at 16: k=1 → 21", "E_21 at 100: k=1 → 21",
                  "worst 10% at 16: k=1 → 21", "worst 10% at 100: k=1 → 21",
                  "DR-G worst 10% at 16 / 100"]  # fmt: skip
        parts += [f"#### k = 21 against k = 1, {test_set}", "", md_table(header, body), ""]
    shortfall = {a: float(np.mean(v)) if v else float("nan") for a, v in rel.items()}
    facts.update(
        {
            "round_seeds": ", ".join(str(s) for s in sorted(seeds)),
            "round_pairs": f"{pairs}",
            "round_wins_e21_100": f"{wins['100']['E21']}",
            "round_wins_worst10_100": f"{wins['100']['worst10']}",
            "round_wins_e21_16": f"{wins['16']['E21']}",
            "round_wins_worst10_16": f"{wins['16']['worst10']}",
        }
    )
    absolute = {
        m: tuple(means[a].get(("in-range", m, 21.0, "worst10"), np.nan) for a in ("16", "100"))
        for m in UOR
    }
    facts["round_sentence"] = round_sentence(wins, pairs, shortfall, ess, absolute)
    return "\n".join(parts).strip(), facts


def _percent(x: float) -> str:
    return f"{x:+.0%}".replace("-", "−") if np.isfinite(x) else "–"


ROUND_SIZES = (16, 100)
"""Episodes per iteration of the main study and of the round-size arm."""


def round_sentence(
    wins: dict, pairs: int, shortfall: dict, ess: dict, absolute: dict | None = None
) -> str:
    """The round-size arm's answer, in words the counts and the mean relative gap carry:
    ``wins[a][metric]``, k = 21 above k = 1 at round size ``a`` (``"16"``, ``"100"``) over
    the ``pairs`` (method, test set) trained at both sizes; ``shortfall[a]``, the mean of
    (k=21 − k=1) / |k=1| over those pairs and both metrics; ``absolute[method]``, k = 21's
    in-range worst 10% at 16 and at 100 episodes (a reading relative to k = 1 says nothing of
    whether k = 21's own number moved)."""
    if not pairs:
        return (
            "No UOR method has both k = 1 and k = 21 at both round sizes yet: the arm "
            "answers nothing so far."
        )
    per_method = [
        f"{method_label(m)} {ess['16'][(m, 21.0)]:.1f} → {ess['100'][(m, 21.0)]:.1f}"
        for m in UOR
        if (m, 21.0) in ess["16"] and (m, 21.0) in ess["100"]
    ]
    where = (
        f"The k = 21 weights rested on more effective episodes per update at the paper's round "
        f"({', '.join(per_method)}, from 16 to 100 episodes per iteration). "
        if per_method
        else ""
    )
    big = wins["100"]["E21"] + wins["100"]["worst10"]
    small = wins["16"]["E21"] + wins["16"]["worst10"]
    s100, s16 = shortfall["100"], shortfall["16"]
    if big == 2 * pairs:
        reading = "at the paper's round k = 21 reached its own target in every pair"
    elif big > small:
        reading = "the larger round moved k = 21 toward its own target"
    elif s100 > s16:
        reading = (
            "the larger round narrowed k = 21's shortfall on its own target, but did not reverse it"
        )
    else:
        reading = "the larger round did not move k = 21 toward its own target, relative to k = 1"
    moved = [
        (method_label(m), a, b)
        for m, (a, b) in (absolute or {}).items()
        if np.isfinite(a) and np.isfinite(b)
    ]
    if moved:
        verb = ("rose" if all(b > a for _, a, b in moved)
                else "fell" if all(b < a for _, a, b in moved) else "moved")  # fmt: skip
        reading += (
            f"; in its own terms its in-range worst 10% {verb} at the larger round ("
            + ", ".join(f"{name} {a:.0f} → {b:.0f}" for name, a, b in moved)
            + ")"
        )
    return (
        f"{where}On the {pairs} (method, test set) pairs trained at both round sizes, the k = 21 "
        f"policy beat the k = 1 policy on E_21 in {wins['100']['E21']} and on the worst 10% in "
        f"{wins['100']['worst10']} at the paper's round, against {wins['16']['E21']} and "
        f"{wins['16']['worst10']} at 16 episodes with the same seeds and number of updates; "
        f"its mean gap to k = 1 on its own target was {_percent(s100)} at 100 episodes against "
        f"{_percent(s16)} at 16. So {reading}. Three seeds: this describes the arm; it tests "
        "nothing."
    )


# ---------------------------------------------------------------------------------------------
# the rule selection, disclosed


def _training_target(path: Path) -> float:
    """The trial's own target on its training curve: E_k of its training episodes, the mean
    over the last 10% of iterations."""
    curve = pd.read_csv(path / CURVE)
    tail = curve.tail(max(1, len(curve) // 10))
    return float(tail["e_k"].mean())


def _eval_hash(path: Path) -> str:
    return hashlib.sha256((path / EVAL).read_bytes()).hexdigest()


def selection_block(study_store: Path) -> tuple[str, dict]:
    """How the advantage rule was chosen (``benchmarks/uor_ablation.py``: on the in-range test
    set), the same choice made on the training curves, and the overlap with the study."""
    import uor_ablation as ab

    trials = pd.concat([ab.per_trial(rule, store) for rule, store in ab.STORES.items()])
    if trials.empty:
        return "The ablation's stores are not here.", {}
    test_choice = ab.choice(ab.summary(trials))
    # the same rule on the training curves: the target column read off each trial's curve
    rows = []
    for rule, store in ab.STORES.items():
        for path in sorted(store.glob("*/DONE")):
            from robench.record import TrialRecord

            record = TrialRecord.read(path.parent)
            if record.method not in ab.METHODS or record.k not in ab.KS:
                continue
            task = str(record.spec.get("task", "")).split("-v")[0]
            if task not in ab.TASKS:
                continue
            rows.append({"rule": rule, "trial": path.parent.name, "task": task,
                         "method": record.method, "k": record.k, "seed": record.spec["seed"],
                         "target": _training_target(path.parent)})  # fmt: skip
    curve_trials = pd.DataFrame(rows)
    train = curve_trials.assign(E0=np.nan, worst10=np.nan, entropy_start=np.nan,
                                entropy_last=np.nan)  # fmt: skip
    curve_choice = ab.choice(ab.summary(train))
    body = []
    chosen = {}
    for method in ab.METHODS:
        t = test_choice[(test_choice.method == method) & test_choice.chosen]
        c = curve_choice[(curve_choice.method == method) & curve_choice.chosen]
        chosen[method] = (list(t.rule), list(c.rule))
        scores = {
            r.rule: f"{r.score:.2f} / {s:.2f}"
            for r in test_choice[test_choice.method == method].itertuples()
            for s in curve_choice[
                (curve_choice.method == method) & (curve_choice.rule == r.rule)
            ].score
        }
        body.append([method_label(method), ", ".join(t.rule), ", ".join(c.rule),
                     "; ".join(f"{k} {v}" for k, v in scores.items())])  # fmt: skip
    header = ["method", "chosen on the in-range test set", "chosen on the training curves",
              "score per rule (test / training curves)"]  # fmt: skip
    study = {_eval_hash(p.parent) for p in study_store.glob("*/DONE")}
    weighted = ab.STORES["weighted"]
    mine = [p.parent for p in weighted.glob("*/DONE")]
    same = sum(_eval_hash(p) in study for p in mine)
    agree = all(t == c for t, c in chosen.values())
    facts = {
        "selection_same": f"{same}",
        "selection_trials": f"{len(mine)}",
        "selection_agree": "picks the same rule for both methods" if agree else (
            "picks another rule for " + ", ".join(
                method_label(m) for m, (t, c) in chosen.items() if t != c
            )
        ),
    }  # fmt: skip
    return md_table(header, body), facts
