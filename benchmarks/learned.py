"""Did the policies learn? Each method's final training return beside plain PPO's on the plain
v5 env (the anchors of ``benchmarks/learning.py``), per task: a block both editions of the
reproduction page print (``update_reproduction.py``, ``first_edition.py``)."""

from __future__ import annotations

import json

import robench  # noqa: F401  first: it pins the numeric kernels before numpy loads

# isort: split

import numpy as np
from arms import ROOT, num

from robench.report import method_label, task_label
from robench.report.formats import md_table

# plain PPO on each plain v5 env, 200k steps, six seeds (benchmarks/learning.py, robench side)
ANCHORS = {
    "hopper": "learning-float32-2026-12-13.json",
    "half-cheetah": "learning-float32-2026-12-13.json",
    "walker2d": "learning-walker2d-2026-12-14.json",
    "reacher": "learning-reacher-2026-12-13.json",
}


def anchors() -> dict[str, tuple[float, float, int]]:
    """Per task: (mean, std, seeds) of the plain-PPO anchor's returns."""
    out = {}
    for task, name in ANCHORS.items():
        path = ROOT / "benchmarks" / "results" / name
        if not path.exists():
            continue
        runs = [r for r in json.loads(path.read_text()) if r["side"] == "robench"]
        returns = np.array([r["return"] for r in runs if r["task"] == task])
        if returns.size:
            out[task] = (float(returns.mean()), float(returns.std(ddof=1)), int(returns.size))
    return out


def learned_markdown(report, level: str = "###") -> str:
    """Each method's final training return beside the plain-PPO anchor, per task."""
    d = report.diagnostics
    if d.empty:
        return ""
    anchor = anchors()
    tasks = [t for t in report.tasks if t in set(d["task"])]
    header = ["method", *(task_label(t) for t in tasks)]
    body = [
        [
            "plain PPO, 200k steps (anchor)",
            *(f"{num(anchor[t][0])} ± {num(anchor[t][1])}" if t in anchor else "–" for t in tasks),
        ]
    ]
    d = d.assign(k=d["train_k"].astype(float).fillna(-1.0))
    for (method, k), rows in d.groupby(["method", "k"], sort=False):
        label = method_label(method) + ("" if k == -1.0 else f" k={k:g}")
        cells = []
        for t in tasks:
            hit = rows[rows.task == t]
            if hit.empty:
                cells.append("–")
                continue
            value = float(hit["final_return"].iloc[0])
            ratio = f" ({value / anchor[t][0]:.2f}×)" if t in anchor and anchor[t][0] > 0 else ""
            cells.append(f"{num(value)}{ratio}")
        body.append([label, *cells])
    return "\n".join(
        [
            f"{level} Did the policies learn?",
            "",
            "Final training return (the last 10% of iterations, mean over seeds; sampled actions "
            "on the training distribution) beside plain PPO on the plain v5 env after 200k "
            "steps (`benchmarks/learning.py`, mean action, six seeds, ± sample std); in brackets "
            "the ratio (not for Reacher, whose returns are negative).",
            "",
            md_table(header, body),
            "",
        ]
    )
