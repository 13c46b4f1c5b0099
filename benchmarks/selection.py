"""Run benchmarks/selection.yaml and print what EPOpt and MRPO kept, per quarter of the run.

    python benchmarks/selection.py [--results results]

The kept fraction is the share of each iteration's episodes with weight > 0; ESS is
(Σw)²/Σw² over the episode count; max share is the largest weight over Σw (robench.metrics).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import robench as _robench  # noqa: F401  first: it pins the numeric kernels before numpy loads

# isort: split

import pandas as pd

from robench.folder import CURVE
from robench.report import build_report

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default="results", type=Path)
    parser.add_argument("--workers", default="2")
    args = parser.parse_args()
    robench = Path(sys.executable).with_name("robench")
    suite = ROOT / "benchmarks" / "selection.yaml"
    cmd = [str(robench), "run", str(suite), "--results", str(args.results)]
    subprocess.run([*cmd, "--workers", args.workers], check=True)
    report = build_report(args.results, suite="selection")
    rows = []
    for r in report.planned[report.planned.status == "done"].itertuples():
        curve = pd.read_csv(Path(r.path) / CURVE)
        quarter = (curve["progress"] * 4).astype(int).clip(upper=3)
        for q, part in curve.groupby(quarter):
            rows.append(
                {
                    "method": r.method,
                    "seed": r.seed,
                    "budget share": f"{q * 25}-{q * 25 + 25}%",
                    "iterations": len(part),
                    "kept": part["kept_fraction"].mean(),
                    "ess": part["ess"].mean(),
                    "max share": part["max_weight_share"].mean(),
                    "mean return": part["mean_return"].mean(),
                }
            )
    table = pd.DataFrame(rows).sort_values(["method", "seed", "budget share"])
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))


if __name__ == "__main__":
    main()
