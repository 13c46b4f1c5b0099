"""``robench check --workers``: a suite's wall time from cached per-task rates (exact
arithmetic on crafted rates, the cache's rules, and one real calibration through the CLI)."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from robench.cli import app
from robench.study import estimate as est
from robench.study.suite import build_suite
from robench.trial import CurveConfig, EvalConfig, TrialSpec


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBENCH_CACHE_DIR", str(tmp_path / "cache"))


def _fixed(train: float, evaluation: float, calls: list):
    def measure(task, ppo):
        calls.append((task, dict(ppo)))
        return est.Calibration(task, train, evaluation, "2026-12-15T00:00:00Z", 1.0)

    return measure


def test_makespan_places_the_longest_first_on_the_worker_free_first():
    # 2 workers: 5 | 4, then 3 → (5, 7), 3 → (8, 7), 2 → (8, 9), 1 → (9, 9)
    assert est.makespan([1, 3, 5, 2, 4, 3], 2) == 9
    assert est.makespan([1, 3, 5, 2, 4, 3], 1) == 18
    assert est.makespan([1, 3, 5, 2, 4, 3], 64) == 5
    assert est.makespan([], 4) == 0
    with pytest.raises(ValueError, match="workers must be >= 1"):
        est.makespan([1.0], 0)


def test_a_trial_counts_its_training_and_every_evaluation_at_the_step_limit():
    ev = EvalConfig(
        test_size=5,
        episodes=2,
        grid_cells=3,
        grid_per_cell=2,
        test_sets=("in-range", "out-of-range"),
        curve=CurveConfig(every=0.5, size=4),
    )
    spec = TrialSpec(method="dr-g", task="hopper", seed=2, budget=10_000, evaluation=ev)
    # test sets 2·5·2 = 20, grid 3² cells · 2 = 18, curve 2 points · 4 · 2 = 16; 1000 steps each
    assert est.trial_steps(spec) == (10_000, (20 + 18 + 16) * 1000)


def test_the_estimate_is_steps_over_rates_and_the_cache_is_used_once_measured():
    suite = build_suite(
        {
            "name": "e",
            "tasks": ["hopper"],
            "methods": {"dr-g": {}, "dr-u": {}},
            "seeds": [2, 3, 4],
            "budget": {"env_steps": 20_000},
            "evaluation": {"test_size": 10, "grid_cells": 0, "test_sets": ["in-range"]},
        }
    )
    calls: list = []
    e = est.estimate_suite(suite.trials, measure=_fixed(1000.0, 5000.0, calls))
    # each trial: 20,000 / 1000 + 10 · 1000 / 5000 = 22 s; six trials, one calibration
    assert e.trial_seconds == [22.0] * 6 and e.measured_now == 1 and len(calls) == 1
    assert e.total_seconds == 132.0
    assert e.wall_seconds(4, here=False) == 44.0  # 6 trials on 4 workers: two rounds
    assert e.wall_seconds(4, here=True) == 22.0 * -(-6 // min(4, e.cores))
    again = est.estimate_suite(suite.trials, measure=_fixed(1.0, 1.0, calls))
    assert again.trial_seconds == e.trial_seconds and again.measured_now == 0 and len(calls) == 1
    fresh = est.estimate_suite(suite.trials, refresh=True, measure=_fixed(2000.0, 5000.0, calls))
    assert fresh.trial_seconds == [12.0] * 6 and len(calls) == 2


def test_other_ppo_settings_are_measured_apart_and_a_damaged_cache_is_measured_again():
    calls: list = []
    est.calibrate("hopper", {"n_epochs": 10}, measure=_fixed(1.0, 1.0, calls))
    est.calibrate("hopper", {"n_epochs": 2}, measure=_fixed(1.0, 1.0, calls))
    est.calibrate("hopper", {"n_epochs": 10}, measure=_fixed(1.0, 1.0, calls))
    assert [c[1] for c in calls] == [{"n_epochs": 10}, {"n_epochs": 2}]
    est.cache_path().write_text("{not json")
    cal, now = est.calibrate("hopper", {"n_epochs": 10}, measure=_fixed(3.0, 1.0, calls))
    assert now and cal.train_steps_per_s == 3.0
    assert len(json.loads(est.cache_path().read_text())) == 1


def test_durations_read_as_people_say_them():
    assert [est.format_duration(s) for s in (45, 720, 3600 * 3.4, 3600 * 65, 3600 * 100)] == [
        "45 s",
        "12 min",
        "3.4 h",
        "65 h",
        "4.2 days",
    ]


def test_check_with_workers_calibrates_once_then_reads_the_cache(tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text(
        json.dumps(
            {
                "name": "tiny",
                "tasks": ["inverted-pendulum"],
                "methods": {"dr-g": {}},
                "seeds": [2, 3, 4],
                "budget": {"env_steps": 50_000},
                "evaluation": {"test_size": 5, "grid_cells": 0},
            }
        )
    )
    runner = CliRunner()
    first = runner.invoke(app, ["check", str(suite), "--no-trials", "-w", "2", "-w", "64"])
    assert first.exit_code == 0, first.output
    assert "calibrating inverted-pendulum (a short trial" in first.output
    text = " ".join(first.output.split())
    assert "estimated wall time: ≈" in text and "on 2 workers here" in text
    assert "on 64 workers" in text and "calibration measured now" in text
    second = runner.invoke(app, ["check", str(suite), "--no-trials", "-w", "2"])
    again = " ".join(second.output.split())
    assert "(a short trial" not in again and "calibration from" in again
    (cal,) = json.loads(est.cache_path().read_text()).values()
    assert cal["task"] == "inverted-pendulum" and cal["train_steps_per_s"] > 100


def test_calibrations_are_shared_across_learning_rates_but_not_minibatch_sizes():
    def spec(**ppo):
        return TrialSpec(method="dr-g", task="hopper", seed=2, budget=10_000, ppo=ppo)

    plain = est.cost_settings(spec(steps_per_iteration=0))
    assert plain == est.cost_settings(spec(steps_per_iteration=0, actor_lr=5e-4, gamma=0.9))
    # dr-g plans 8 episodes: an iteration of 8,000 steps at the limit
    assert plain["minibatch_size"] == 64 and plain["steps_per_iteration"] == 4096
    split = est.cost_settings(spec(steps_per_iteration=0, n_minibatches=128))
    assert split["minibatch_size"] == 63  # ⌈8,000 / 128⌉
    full = est.cost_settings(spec(steps_per_iteration=0, minibatch_size=0))
    assert full["minibatch_size"] == 4096  # a full batch, capped at the calibration's
    assert est.cost_settings(spec(n_epochs=3))["n_epochs"] == 3


def _big_suite(tmp_path, seeds: int):
    suite = tmp_path / "big.yaml"
    suite.write_text(
        json.dumps(
            {
                "name": "big",
                "tasks": ["hopper"],
                "methods": {"dr-g": {}, "mrpo": {}},
                "seeds": list(range(seeds)),
                "budget": {"env_steps": 50_000},
                "ppo": {"defaults": {"n_minibatches": 4}},
                "overrides": [{"method": "mrpo", "ppo": {"n_minibatches": 32}}],
                "evaluation": {"test_size": 5, "grid_cells": 0},
            }
        )
    )
    return suite


def _fake_calibrate(monkeypatch):
    def calibrate(task, ppo, *, refresh=False, measure=None, on_measure=None):
        if on_measure is not None:
            on_measure(task)
        return est.Calibration(task, 1000.0, 5000.0, "2026-12-15T00:00:00Z", 1.0), True

    monkeypatch.setattr(est, "calibrate", calibrate)
    monkeypatch.setattr("os.cpu_count", lambda: 2)


def test_check_of_a_large_suite_leads_with_the_summary_and_the_estimate(tmp_path, monkeypatch):
    """Issue 37: `check suites/paper.yaml -w 2 -w 64` printed 360 trial rows before the
    estimate, said "calibrating …" twice for a task at two PPO settings, and its figure twice."""
    _fake_calibrate(monkeypatch)
    result = CliRunner().invoke(
        app,
        ["check", str(_big_suite(tmp_path, 30)), "-w", "2", "-w", "64"],
        env={"COLUMNS": "300"},
    )
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    calibrating = [ln for ln in lines if ln.startswith("calibrating")]
    assert len(calibrating) == len(set(calibrating)) == 2, calibrating
    assert all("at minibatch_size" in ln for ln in calibrating)
    rest = [ln for ln in lines if not ln.startswith("calibrating")]
    assert rest[0].startswith("60 trials; budget in all: 3,000,000 env steps")
    assert rest[0].endswith("; `--trials` lists them")
    # each trial 50,000 / 1000 + 5 · 1000 / 5000 = 51 s; 30 rounds of two here: 26 min
    assert rest[1] == (
        "estimated wall time: ≈ 26 min on 2 workers here, ≈ 51 s on 64 workers of a cluster "
        "(this machine has 2 cores)"
    )
    assert not any(ln.split()[1:3] == ["dr-g", "hopper"] for ln in rest if ln.split())
    alone = CliRunner().invoke(
        app, ["check", str(_big_suite(tmp_path, 30)), "-w", "64"], env={"COLUMNS": "300"}
    )
    assert "≈ 51 s on 64 workers of a cluster (≈ 26 min here, on 2 cores)" in alone.output
    listed = CliRunner().invoke(
        app, ["check", str(_big_suite(tmp_path, 30)), "--trials"], env={"COLUMNS": "300"}
    )
    assert listed.output.startswith("suite big: 60 trials")


def test_check_of_a_small_suite_still_lists_its_trials(tmp_path):
    result = CliRunner().invoke(
        app, ["check", str(_big_suite(tmp_path, 3))], env={"COLUMNS": "300"}
    )
    assert result.output.startswith("suite big: 6 trials")
    assert "--trials` lists them" not in result.output


def test_the_training_rate_leaves_out_the_first_iteration():
    """Issue 37: set-up and the first iteration, counted in a calibration of two, made the
    rate 1.4–1.8 times too slow for a long trial."""
    import pandas as pd

    curve = pd.DataFrame({"env_steps": [8000, 16000, 24000], "wall_s": [1.5, 2.3, 3.1]})
    assert est.steady_rate(curve) == pytest.approx(16000 / 1.6)  # 10,000/s, not 24000/3.1
    one = pd.DataFrame({"env_steps": [8000], "wall_s": [2.0]})
    assert est.steady_rate(one) == 4000.0
    spec = est._calibration_spec("hopper", est.cost_settings(TrialSpec("dr-g", "hopper", 2, 1)))
    assert spec.budget.unit == "iterations" and spec.budget.amount == 3
