"""Humanoid's advantage rule (benchmarks/humanoid_advantage.py), by hand on crafted stores:
the score reads only the held-out curve's last three points, the higher mean wins, a tie
keeps the core's rule, and the decision waits for six seeds a side. The two arms' suites
differ in nothing but the rule."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

import humanoid_advantage as ha  # noqa: E402


def _trial(root: Path, arm: str, seed: int, point_returns: list[float]) -> None:
    folder = root / f"humanoid-advantage-{arm}" / f"{arm}{seed:02d}"
    folder.mkdir(parents=True)
    (folder / "trial.json").write_text(json.dumps({"spec": {"seed": seed}}))
    rows = []
    for point, r in enumerate(point_returns):
        share = (point + 1) / len(point_returns)
        for i, offset in enumerate((-1.0, 1.0)):  # two environments around r: mean r
            rows.append([point, share, int(share * 1e6), 0, i, 0, r + offset])
    pd.DataFrame(
        rows,
        columns=["point", "share", "env_steps", "iteration", "param_index", "episode", "return"],
    ).to_csv(folder / "validation.csv", index=False)
    (folder / "DONE").write_text("")


def test_a_score_is_the_mean_of_the_last_three_points(tmp_path):
    _trial(tmp_path, "batch", 2, [0, 0, 0, 0, 0, 0, 0, 10, 20, 60])
    _trial(tmp_path, "batch", 4, [99, 99, 99, 99, 99, 99, 99, 1, 2, 3])  # early points ignored
    s = ha.scores(ha.arm_curves("batch", tmp_path))
    assert s.to_dict() == {2: 30.0, 4: 2.0}


def test_the_mean_curve_averages_seeds_point_by_point(tmp_path):
    """A point's env steps differ a little between seeds (an iteration runs whole): the mean
    curve still has one value per point, the mean of the seeds' returns and env steps."""
    _trial(tmp_path, "batch", 2, [10.0, 20.0])
    _trial(tmp_path, "batch", 4, [30.0, 60.0])
    curves = ha.arm_curves("batch", tmp_path)
    curves.loc[curves.seed == 4, "env_steps"] += 100  # seed 4 measured a little later
    mean = ha.mean_curve(curves)
    assert mean["return"].tolist() == [20.0, 40.0]
    assert mean["env_steps"].tolist() == [500_050.0, 1_000_050.0]


def test_the_higher_mean_wins_and_a_tie_keeps_batch():
    b = pd.Series([500.0, 520.0])
    assert ha.decide(b, pd.Series([530.0, 500.0])) == "minibatch"
    assert ha.decide(b, pd.Series([510.0, 510.0])) == "batch"  # a tie: the core's rule
    assert ha.decide(b, pd.Series([400.0, 600.0])) == "batch"


def test_the_decision_waits_for_six_seeds_a_side(tmp_path):
    for seed in ha.SEEDS:
        _trial(tmp_path, "batch", seed, [500.0] * 10)
    for seed in ha.SEEDS[:5]:
        _trial(tmp_path, "minibatch", seed, [600.0] * 10)
    curves = {arm: ha.arm_curves(arm, tmp_path) for arm in ha.ARMS}
    text = ha.report(curves)
    assert "decision withheld: batch 6 of 6 seeds, minibatch 5 of 6 seeds" in text
    _trial(tmp_path, "minibatch", 12, [600.0] * 10)
    curves = {arm: ha.arm_curves(arm, tmp_path) for arm in ha.ARMS}
    text = ha.report(curves)
    assert "minibatch − batch: +100.0" in text
    assert "decision (declared rule): minibatch." in text


def test_the_bootstrap_interval_of_a_constant_difference_is_that_difference():
    import numpy as np

    lo, hi = ha.difference_interval(np.full(6, 5.0), np.full(6, 7.5))
    assert lo == hi == 2.5


def test_the_two_arms_differ_only_in_the_rule():
    from robench.study.suite import load_suite

    suites = {
        arm: load_suite(ROOT / "suites" / f"humanoid-advantage-{arm}.yaml") for arm in ha.ARMS
    }
    specs = {}
    for arm, suite in suites.items():
        assert [t.seed for t in suite.trials] == list(ha.SEEDS)
        assert {t.ppo.advantage_norm for t in suite.trials} == {arm}
        specs[arm] = [t.resolved for t in suite.trials]
    for a, b in zip(specs["batch"], specs["minibatch"], strict=True):
        a, b = json.loads(json.dumps(a)), json.loads(json.dumps(b))
        for d in (a, b):
            d["ppo"] = {
                k: v for k, v in d["ppo"].items() if k not in ("advantage_norm", "advantage_scope")
            }
        assert a == b
