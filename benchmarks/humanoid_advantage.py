"""Humanoid's advantage rule, chosen on held-out data: ``batch`` (the core's) against
``minibatch`` (SB3's), six seeds a side, from the stores of suites/humanoid-advantage-batch.yaml
and suites/humanoid-advantage-minibatch.yaml (their header states the design and the rule,
declared before the first trial).

The decision reads each trial's held-out curve (``validation.csv``: 20 environments from D
with a stream of their own, never a test set) and nothing else. A trial's score is its mean
held-out return averaged over the curve's last three points (80%, 90% and 100% of the
budget); the arm whose mean score over its seeds is higher wins, and a tie keeps ``batch``.
Beside it: Welch's t-test and a bootstrap interval of the difference, so that the file says
how firmly six seeds a side separate the two.

    python benchmarks/humanoid_advantage.py [--out benchmarks/results/humanoid-advantage-DATE]

writes ``OUT.txt`` (the decision and every seed's score) and ``OUT.png`` (both arms' mean
held-out curves, one line per seed beneath). Arms with unfinished trials are reported as they
stand, and the decision is withheld until both arms have all six seeds.
"""

from __future__ import annotations

import argparse
import json
from datetime import date
from pathlib import Path

import robench  # noqa: F401  first: it pins the numeric kernels before numpy loads

# isort: split

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
STORES = ROOT / "results" / "reference"
ARMS = ("batch", "minibatch")
SEEDS = (2, 4, 6, 8, 10, 12)
LAST_POINTS = 3
"""Points at the end of the held-out curve a trial's score averages (80%, 90%, 100%)."""
DEFAULT = "batch"
"""The core's rule: what a tie keeps."""


def arm_curves(arm: str, root: Path = STORES) -> pd.DataFrame:
    """One row per finished trial and curve point of ``arm``: ``seed``, ``share``,
    ``env_steps`` and ``return`` (the mean over the point's held-out episodes)."""
    rows = []
    for done in sorted((root / f"humanoid-advantage-{arm}").glob("*/DONE")):
        folder = done.parent
        seed = int(json.loads((folder / "trial.json").read_text())["spec"]["seed"])
        curve = pd.read_csv(folder / "validation.csv")
        points = curve.groupby(["point", "share", "env_steps"], as_index=False)["return"].mean()
        rows += [{"seed": seed, **r} for r in points.to_dict(orient="records")]
    return pd.DataFrame(rows, columns=["seed", "point", "share", "env_steps", "return"])


def scores(curves: pd.DataFrame) -> pd.Series:
    """Each seed's score: its mean held-out return over the curve's last :data:`LAST_POINTS`
    points."""
    last = curves.sort_values("point").groupby("seed").tail(LAST_POINTS)
    return last.groupby("seed")["return"].mean()


def decide(batch: pd.Series, minibatch: pd.Series) -> str:
    """The declared rule: the higher mean score wins; a tie keeps :data:`DEFAULT`."""
    return "minibatch" if minibatch.mean() > batch.mean() else DEFAULT


def difference_interval(a: np.ndarray, b: np.ndarray, draws: int = 20_000) -> tuple[float, float]:
    """95% percentile-bootstrap interval of ``mean(b) - mean(a)``, each side resampled apart
    (seed 0)."""
    rng = np.random.default_rng(0)
    ia = rng.integers(0, len(a), size=(draws, len(a)))
    ib = rng.integers(0, len(b), size=(draws, len(b)))
    diff = b[ib].mean(axis=1) - a[ia].mean(axis=1)
    lo, hi = np.percentile(diff, [2.5, 97.5])
    return float(lo), float(hi)


def report(curves: dict[str, pd.DataFrame]) -> str:
    from scipy import stats

    lines = [
        "# Humanoid's advantage rule on held-out data (suites/humanoid-advantage-*.yaml)",
        f"# score: a trial's mean held-out return over the curve's last {LAST_POINTS} points "
        "(80%, 90%, 100% of 10^6 env steps); 20 environments from D a point, never a test set",
        "",
    ]
    per_arm = {arm: scores(c) for arm, c in curves.items()}
    for arm, s in per_arm.items():
        listed = ", ".join(f"seed {seed}: {v:.1f}" for seed, v in s.items())
        spread = f" ± {s.std(ddof=1):.1f}" if len(s) > 1 else ""
        mean = f"{s.mean():.1f}{spread}" if len(s) else "no trial yet"
        lines.append(f"{arm:9s} {mean} (n = {len(s)}); {listed}")
    b, m = per_arm["batch"], per_arm["minibatch"]
    complete = all(set(SEEDS) <= set(s.index) for s in per_arm.values())
    if len(b) > 1 and len(m) > 1:
        t = stats.ttest_ind(m.to_numpy(), b.to_numpy(), equal_var=False)
        lo, hi = difference_interval(b.to_numpy(), m.to_numpy())
        lines.append(
            f"minibatch − batch: {m.mean() - b.mean():+.1f} (95% bootstrap interval "
            f"{lo:+.1f} to {hi:+.1f}; Welch p = {t.pvalue:.2g}, {len(m)} + {len(b)} seeds)"
        )
    if complete:
        choice = decide(b, m)
        firm = (  # complete: six seeds a side, so the test above ran
            " Six seeds a side separate them (Welch p < 0.05)."
            if t.pvalue < 0.05
            else " Six seeds a side do not separate them beyond noise (Welch p ≥ 0.05): the "
            "rule picks the higher mean, as declared, and the difference is within noise."
        )
        lines.append(f"decision (declared rule): {choice}.{firm}")
    else:
        lines.append(
            "decision withheld: "
            + ", ".join(f"{arm} {len(s)} of {len(SEEDS)} seeds" for arm, s in per_arm.items())
        )
    return "\n".join(lines) + "\n"


def mean_curve(curves: pd.DataFrame) -> pd.DataFrame:
    """The mean over seeds at each point of the curve: ``point``, ``env_steps`` (the seeds'
    mean: a point's env steps differ a little from seed to seed, since an iteration runs
    whole) and ``return``."""
    return curves.groupby("point", as_index=False).agg(
        env_steps=("env_steps", "mean"), **{"return": ("return", "mean")}
    )


def figure(curves: dict[str, pd.DataFrame], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    for (arm, c), colour in zip(curves.items(), ("tab:blue", "tab:orange"), strict=True):
        if c.empty:
            continue
        for _, one in c.groupby("seed"):
            ax.plot(one["env_steps"], one["return"], color=colour, alpha=0.25, lw=0.8)
        mean = mean_curve(c)
        n = c["seed"].nunique()
        ax.plot(mean["env_steps"], mean["return"], color=colour, lw=2.2,
                label=f"{arm} (mean of {n})")  # fmt: skip
    ax.axvspan(0.75e6, 1.02e6, color="0.9", zorder=0, label="scored points")
    ax.set_xlabel("env steps")
    ax.set_ylabel("held-out return (20 environments from D)")
    ax.set_title("Humanoid, DR-G: batch against minibatch advantage standardisation")
    ax.legend(frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=ROOT / "benchmarks" / "results" / f"humanoid-advantage-{date.today()}",
        help="Path stem of the .txt and .png to write.",
    )
    args = parser.parse_args(argv)
    curves = {arm: arm_curves(arm) for arm in ARMS}
    text = report(curves)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".txt").write_text(text)
    figure(curves, args.out.with_suffix(".png"))
    print(text, end="")


if __name__ == "__main__":
    main()
