"""The first edition's record, ``docs/reproduction-first-edition.md`` (store
``results/reference/reduced``, ``suites/reduced-first.yaml``): the blocks that
``benchmarks/update_reproduction.py`` regenerates there, its tables and the corrections a review
of its prose against its store found. Its prose and figures (``docs/reproduction-first/``) are
a record and are not redrawn.
"""

from __future__ import annotations

import functools

import robench  # noqa: F401  first: it pins the numeric kernels before numpy loads

# isort: split

import numpy as np
import pandas as pd
from arms import ROOT, UOR, num
from learned import learned_markdown

from robench.folder import CURVE, TRIAL_JSON
from robench.record import TrialRecord
from robench.report import build_report
from robench.report.render import aggregate_markdown, diagnostics_markdown, tables_markdown

FIRST_STORE = ROOT / "results" / "reference" / "reduced"  # the first edition, a record
FIRST_DOC = ROOT / "docs" / "reproduction-first-edition.md"
BEGIN, END = "<!-- robench-tables:begin -->", "<!-- robench-tables:end -->"
ERRATA_BEGIN, ERRATA_END = "<!-- robench-errata:begin -->", "<!-- robench-errata:end -->"


@functools.lru_cache(maxsize=1)
def first_report():
    """The first edition's report (built once: its store is a record and does not change)."""
    return build_report(FIRST_STORE)


def tables_block() -> str:
    """Everything the first edition's page embeds from its store."""
    report = first_report()
    notes = "".join(f"> {n}\n\n" for n in report.notes)
    parts = [
        notes + tables_markdown(report, with_paper=True, level="###").strip(),
        aggregate_markdown(report, level="###").strip(),
        diagnostics_markdown(report, level="###").strip(),
        learned_markdown(report).strip(),
    ]
    return "\n\n".join(p for p in parts if p)


def errata_values() -> dict[str, float]:
    """The first edition's store, on the points where its prose overstated it."""
    report = first_report()
    d = report.diagnostics
    uor21 = d[d.method.isin(UOR) & (d.train_k == 21.0) & d.task.isin(["hopper", "half-cheetah"])]
    db21 = uor21[uor21.method == "db-uor"]
    curves = [
        pd.read_csv(p.parent / CURVE)
        for p in sorted(FIRST_STORE.glob(f"*/{TRIAL_JSON}"))
        if (record := TrialRecord.read(p.parent)).method == "epopt" and record.task == "reacher"
    ]
    w = np.mean([c["worst10"].to_numpy() for c in curves], axis=0)
    progress = curves[0]["progress"].to_numpy()
    end = int(np.argmax(progress >= 0.3 - 1e-9))  # the first iteration after the warm-up
    agg = report.aggregate
    oor = agg[(agg.test_set == "out-of-range") & (agg.metric == "worst10")].set_index("method")
    t = report.table
    t = t[(t.test_set == "out-of-range") & (t.metric == "worst10")]
    lead = {
        task: float(
            t[(t.task == task) & (t.method == "mrpo")]["mean"].iloc[0]
            - t[(t.task == task) & (t.method == "dr-g")]["mean"].iloc[0]
        )
        for task in report.tasks
    }
    ins = agg[(agg.test_set == "in-range") & agg.method.isin(UOR) & agg.metric.isin(["E0", "E1"])]
    ins = ins[ins["p_hi"] > 0.5]  # the comparisons whose interval reaches past a coin flip
    return {
        "kept_min": float(db21["kept"].min()),
        "kept_max": float(db21["kept"].max()),
        "ess_min": float(db21["ess_last"].min()),
        "ess_max": float(db21["ess_last"].max()),
        "warmup_end": end,
        "warmup_last100": float(w[end - 100 : end].mean()),
        "warmup_all": float(w[:end].mean()),
        "next50": float(w[end : end + 50].mean()),
        "mrpo_lo": float(oor.loc["mrpo", "iqm_lo"]),
        "drg_hi": float(oor.loc["dr-g", "iqm_hi"]),
        "mrpo_lead_hc": lead["half-cheetah"],
        "mrpo_lead_hopper": lead["hopper"],
        "mrpo_lead_reacher": lead["reacher"],
        "p_hi_min": float(ins["p_hi"].min()),
        "p_hi_max": float(ins["p_hi"].max()),
        "seeds": int(report.table["n"].max()),
    }


def span(low: float, high: float) -> str:
    """``0.13–0.15``, or one value when the two agree to the digits shown."""
    a, b = f"{low:.2f}", f"{high:.2f}"
    return a if a == b else f"{a}–{b}"


def errata_block() -> str:
    v = errata_values()
    return "\n".join(
        [
            "> **Corrections (2026-12-15).** A review of this page's prose against its store "
            "found these overstatements; the second edition, [REPRODUCTION.md](REPRODUCTION.md), "
            "avoids them and generates every figure it states.",
            ">",
            '> - "at k = 21 it keeps 0.13–0.15 of 16 episodes": DB-UOR kept every episode '
            f"(kept fraction {span(v['kept_min'], v['kept_max'])}); "
            f"{v['ess_min']:.2f}–{v['ess_max']:.2f} is its effective sample size as a fraction "
            "of the 16.",
            '> - EPOpt on Reacher: "−7.1 over the iterations before its warm-up ends" is the '
            f"mean worst-10% training return of the last 100 warm-up iterations "
            f"({num(v['warmup_last100'])}; all {v['warmup_end']} warm-up iterations: "
            f"{num(v['warmup_all'])}), and the next 50 iterations average "
            f"{num(v['next50'])}, not −13.2.",
            "> - The k = 0 gap on Hopper and Half Cheetah was put down to round size, but DR-G "
            "ran the same 16 episodes per iteration: round size does not explain it.",
            '> - MRPO "most robust" out of range: its worst-10% IQM interval starts at '
            f"{v['mrpo_lo']:.3f}, inside DR-G's own interval (which ends at {v['drg_hi']:.3f}), "
            "and its lead over DR-G comes from Half Cheetah alone (worst 10% "
            f"{num(v['mrpo_lead_hc'])} above DR-G there, {num(v['mrpo_lead_hopper'])} on "
            f"Hopper, {num(v['mrpo_lead_reacher'])} on Reacher).",
            '> - "None of the three holds" / "does not hold" for E_0 and E_1, where the '
            "intervals of P(UOR > DR-G) reach past one half, to "
            f"{span(v['p_hi_min'], v['p_hi_max'])}: those differences are not supported at "
            "this budget, not refuted.",
            f'> - The per-task "IQM" over {v["seeds"]} seeds trims no seed: it is the mean. '
            "The tables below now call it that.",
            '> - The diagnostics\' "± std" used ddof 0 beside tables with ddof 1; they now use '
            "ddof 1 too.",
            "> - The list of what differs from the paper left out the per-block advantage "
            "standardisation and per-block loss averaging of the authors' code, the paper's "
            "per-task UOR learning rates and that the authors' policy saw the parameters. The "
            "second edition's list has them.",
        ]
    )
