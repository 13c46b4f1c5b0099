"""Held-out learning curves (``evaluation.curve``): measured on a validation set of their own at
fixed shares of the budget, with no effect on training, carried through checkpoints."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import robench
from robench.evaluate import ValidationCurve, test_set_params, validation_params
from robench.trial import CurveConfig, EvalConfig, TrialSpec, run_trial


def _spec(curve=None, method="df-uor") -> TrialSpec:
    config = {"n1": 3, "n2": 2, "k": 21} if method == "df-uor" else {"episodes_per_round": 6}
    return TrialSpec(
        method,
        "hopper",
        seed=5,
        budget={"iterations": 10},
        method_config=config,
        ppo={"steps_per_iteration": 0, "num_envs": 4, "minibatch_size": 64, "n_epochs": 2},
        evaluation=EvalConfig(test_size=3, grid_cells=0, curve=curve),
    )


def test_shares_of_the_budget():
    assert CurveConfig(every=0.25).shares == [0.25, 0.5, 0.75, 1.0]
    assert CurveConfig(every=0.3).shares == [0.3, 0.6, 0.9, 1.0]
    assert CurveConfig(every=1.0).shares == [1.0]
    with pytest.raises(ValueError, match=r"evaluation.curve.every: must be in \(0, 1\]"):
        CurveConfig(every=0.0)
    with pytest.raises(ValueError, match=r"evaluation\.curve: unknown key 'evry'; did you mean"):
        EvalConfig(curve={"evry": 0.1})
    with pytest.raises(ValueError, match=r"evaluation\.curve\.size: must be an integer"):
        EvalConfig(curve={"size": 2.5})


def test_a_curve_enters_the_id_only_when_asked_for():
    assert "curve" not in _spec().resolved["evaluation"]
    with_curve = _spec({"every": 0.5, "size": 4})
    assert with_curve.resolved["evaluation"]["curve"] == {"every": 0.5, "size": 4}
    assert with_curve.id != _spec().id
    assert TrialSpec.from_dict(with_curve.to_dict()).id == with_curve.id


def test_the_validation_set_is_none_of_the_test_sets():
    task = robench.make_task("hopper")
    val = {tuple(p.values()) for p in validation_params(task, 50, 0)}
    for name in ("in-range", "out-of-range"):
        assert not val & {tuple(p.values()) for p in test_set_params(task, name, 100, 0)}


def test_training_is_the_same_to_the_bit_with_a_curve_or_without():
    plain = run_trial(_spec())
    curved = run_trial(_spec({"every": 0.2, "size": 3}))
    pd.testing.assert_frame_equal(
        plain.curve.drop(columns="wall_s"), curved.curve.drop(columns="wall_s")
    )
    pd.testing.assert_frame_equal(plain.eval, curved.eval)
    np.testing.assert_array_equal(plain.policy.net.flat, curved.policy.net.flat)
    assert plain.validation is None
    v = curved.validation
    assert sorted(v["point"].unique()) == [0, 1, 2, 3, 4]
    assert v.groupby("point")["share"].first().tolist() == pytest.approx([0.2, 0.4, 0.6, 0.8, 1.0])
    assert v.groupby("point")["iteration"].first().tolist() == [2, 4, 6, 8, 10]
    assert (v.groupby("point").size() == 3).all()  # size 3, one episode each
    # the last point is the final policy on the validation set
    task = robench.make_task("hopper")
    curve = ValidationCurve(task, _spec({"every": 0.2, "size": 3}).evaluation, 4)
    curve.observe(curved.policy, 1.0, 0, 0)
    np.testing.assert_array_equal(
        curve.frame()["return"].to_numpy(), v[v.point == 4]["return"].to_numpy()
    )


def test_a_resumed_trial_has_the_straight_runs_curve():
    from robench.ppo import checkpoint

    spec = _spec({"every": 0.2, "size": 3})
    straight = run_trial(spec)
    saved = []

    class Killed(Exception):
        pass

    def save_then_die(data: bytes) -> None:
        saved.append(data)
        if len(saved) == 5:  # after iteration 5: the points at 2 and 4 are in the checkpoint
            raise Killed

    with pytest.raises(Killed):
        run_trial(spec, on_checkpoint=save_then_die, checkpoint_every_s=0)
    assert {r["point"] for r in checkpoint.loads(saved[-1])["meta"]["validation"]} == {0, 1}
    resumed = run_trial(spec, resume=saved[-1])
    pd.testing.assert_frame_equal(resumed.validation, straight.validation)
    pd.testing.assert_frame_equal(
        resumed.curve.drop(columns="wall_s"), straight.curve.drop(columns="wall_s")
    )


def test_a_report_of_a_tiny_suite_draws_the_curves(tmp_path):
    from robench import metrics
    from robench.report import build_report
    from robench.report.files import write_report_files
    from robench.report.learning_curves import points
    from robench.study.executors import LocalExecutor
    from robench.study.runner import run_suite
    from robench.study.suite import build_suite

    suite = build_suite(
        {
            "name": "curvy",
            "tasks": ["inverted-pendulum", "reacher"],
            "methods": {
                "dr-g": {"episodes_per_round": 4},
                "db-uor": {"k": [0, 1, 21], "blocks": 4},
            },
            "seeds": [2, 3],
            "budget": {"env_steps": 1200},
            "ppo": {"defaults": {"steps_per_iteration": 0, "num_envs": 4, "n_epochs": 2}},
            "evaluation": {"test_size": 4, "grid_cells": 0, "curve": {"every": 0.5, "size": 3}},
        }
    )
    summary = run_suite(suite, tmp_path, LocalExecutor(workers=1))
    assert summary.done == 16 and summary.failed == 0
    report = build_report(tmp_path, "curvy", n_resamples=200)
    written = {p.name for p in write_report_files(report, tmp_path / "out")}
    assert {"validation-reacher.png", "validation-inverted-pendulum.png"} <= written
    assert "validation-aggregate.png" in written
    # a point's value is the metric of that point's validation returns, by hand
    frame = points(report, "db-uor", "reacher", 21.0, "worst10")
    assert sorted(frame["point"].unique()) == [0, 1] and len(frame) == 4  # 2 seeds × 2 points
    row = frame.iloc[0]
    v = pd.read_csv(tmp_path / "curvy" / row.trial_id / "validation.csv")
    returns = v[v.point == row.point]["return"].to_numpy()
    assert row.value == metrics.worst_fraction(returns, 0.1) == returns.min()
    # DR-G's lead over DB-UOR k = 21 on E_1 at each point, by hand from the points
    from robench.report.learning_curves import gap_curves, plot_gap_curves

    gaps = gap_curves(report, "reacher", "dr-g")
    assert set(gaps.metric) == {"E0", "E1", "worst10"}
    assert set(gaps.method) == {"db-uor"} and set(gaps.train_k) == {0.0, 1.0, 21.0}
    mine = gaps[(gaps.metric == "E1") & (gaps.train_k == 21.0)].set_index("share")
    base, uor = (
        points(report, "dr-g", "reacher", None, "E1"),
        points(report, "db-uor", "reacher", 21.0, "E1"),
    )
    for share in (0.5, 1.0):
        want = base[base.share == share]["value"].mean() - uor[uor.share == share]["value"].mean()
        assert mine.loc[share, "gap"] == pytest.approx(want, abs=1e-12)
        assert mine.loc[share, "seeds"] == 2
    drawn = plot_gap_curves(report, "reacher", tmp_path / "gap.png", marks=((600.0, "half"),))
    assert (tmp_path / "gap.png").exists() and set(drawn) == {
        "DB-UOR (k=0)",
        "DB-UOR (k=1)",
        "DB-UOR (k=21)",
    }
    assert gap_curves(report, "reacher", "mrpo").empty  # no such baseline's points: no rows
    assert plot_gap_curves(report, "reacher", tmp_path / "none.png", baseline="mrpo") == {}
    assert not (tmp_path / "none.png").exists()
