"""TensorBoard logging: the driver writes one run per trial from the rows it receives, read back
here with TensorBoard's own reader; a resumed trial writes no step twice."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from robench.cli import app

pytest.importorskip("tensorboardX", reason="the tracking extra: pip install 'robench[tracking]'")
from tensorboard.backend.event_processing.event_accumulator import (
    EventAccumulator,
)

SUITE = """\
name: tb
tasks: [inverted-pendulum]
methods:
  dr-g: {episodes_per_round: 4}
  db-uor: {k: [21], blocks: 4}
seeds: [2]
budget: {env_steps: 1200}
ppo: {defaults: {steps_per_iteration: 0, num_envs: 4, n_epochs: 2}}
evaluation: {test_size: 3, grid_cells: 0, curve: {every: 0.5, size: 3}}
"""


def _scalars(run: Path) -> dict[str, list[tuple[int, float]]]:
    acc = EventAccumulator(str(run))
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


def _runs(logdir: Path) -> dict[str, Path]:
    return {
        str(p.parent.relative_to(logdir)): p.parent for p in logdir.rglob("events.out.tfevents*")
    }


def test_a_run_with_tensorboard_writes_every_scalar_at_its_step(tmp_path):
    suite = tmp_path / "tb.yaml"
    suite.write_text(textwrap.dedent(SUITE))
    logdir, results = tmp_path / "runs", tmp_path / "r"
    args = ["run", str(suite), "--results", str(results), "--workers", "1"]
    result = CliRunner().invoke(app, [*args, "--tensorboard", str(logdir)])
    assert result.exit_code == 0, result.output
    runs = _runs(logdir)
    assert len(runs) == 2
    for name, run in runs.items():
        task, method, seed_id = name.split("/")
        trial_id = seed_id.split("-")[-1]
        assert task == "inverted-pendulum" and method in ("dr-g", "db-uor-k21")
        assert seed_id == f"seed2-{trial_id}"
        scalars = _scalars(run)
        curve = pd.read_csv(results / "tb" / trial_id / "curve.csv")
        for column, tag in (("mean_return", "train/mean_return"), ("entropy", "ppo/entropy")):
            got = scalars[tag]
            assert [s for s, _ in got] == curve["env_steps"].tolist()  # each step once
            assert [v for _, v in got] == pytest.approx(curve[column].tolist(), rel=1e-6)
        assert {"weights/ess", "ppo/approx_kl", "train/worst10"} <= set(scalars)
        validation = pd.read_csv(results / "tb" / trial_id / "validation.csv")
        assert [s for s, _ in scalars["validation/E0"]] == sorted(
            validation.groupby("point")["env_steps"].first().tolist()
        )
        ((test_step, test_e0),) = scalars["test/in-range/E0"]
        assert test_step == curve["env_steps"].iloc[-1]
        ev = pd.read_csv(results / "tb" / trial_id / "eval.csv")
        assert test_e0 == pytest.approx(ev["return"].mean(), rel=1e-6)
        acc = EventAccumulator(str(run))
        acc.Reload()
        assert "test/summary/text_summary" in acc.Tags()["tensors"]  # the Text tab's table


def test_a_suite_can_ask_for_tensorboard_itself(tmp_path):
    suite = tmp_path / "tb.yaml"
    text = textwrap.dedent(SUITE).replace("seeds: [2]", "seeds: [2]\ntensorboard: tb-runs")
    suite.write_text(text.replace("  db-uor: {k: [21], blocks: 4}\n", ""))
    results = tmp_path / "r"
    args = ["run", str(suite), "--results", str(results), "--workers", "1"]
    assert CliRunner().invoke(app, args).exit_code == 0
    (run,) = _runs(results / "tb-runs").values()
    assert "train/mean_return" in _scalars(run)


def test_a_resumed_trial_writes_no_step_twice(tmp_path):
    from robench.study.tracking import TensorBoardSink

    spec = {"task": "hopper", "method": "dr-g", "seed": 3, "method_config": {}}
    first = TensorBoardSink(tmp_path, {"abc": spec})
    for step in (100, 200, 300, 400):  # the interrupted run got to 400; its checkpoint: 200
        first.trial_progress("abc", {"env_steps": step, "mean_return": float(step)})
    first.close()
    resumed = TensorBoardSink(tmp_path, {"abc": spec})
    for step in (300, 400, 500):  # resumed from iteration 2 (200 steps): 300 comes again
        resumed.trial_progress("abc", {"env_steps": step, "mean_return": step + 0.5})
    resumed.finished("abc", None)
    (run,) = _runs(tmp_path).values()
    assert _scalars(run)["train/mean_return"] == [
        (100, 100.0),
        (200, 200.0),
        (300, 300.5),
        (400, 400.5),
        (500, 500.5),
    ]


def test_an_existing_store_turns_into_event_files(tmp_path):
    from robench.study.tracking import export_store

    root = Path(__file__).resolve().parent.parent / "results" / "reference" / "mini"
    n = export_store(root, tmp_path / "mini")
    assert n == 90
    runs = _runs(tmp_path / "mini")
    assert len(runs) == 90
    name = next(iter(sorted(runs)))
    scalars = _scalars(runs[name])
    trial_id = name.rsplit("-", 1)[-1]
    curve = pd.read_csv(root / trial_id / "curve.csv")
    assert [s for s, _ in scalars["train/mean_return"]] == curve["env_steps"].tolist()
    again = CliRunner().invoke(app, ["tensorboard", str(root), "--out", str(tmp_path / "mini")])
    assert again.exit_code == 0 and "wrote 90 trials of mini" in again.output
    # written twice, stored once per step, in one event file per run (TensorBoard warns of
    # out-of-order steps when a run has two)
    assert [s for s, _ in _scalars(runs[name])["train/mean_return"]] == curve["env_steps"].tolist()
    files = {run: list(run.glob("events.out.tfevents.*")) for run in runs.values()}
    assert all(len(f) == 1 for f in files.values()), {r.name: len(f) for r, f in files.items()}


def test_held_out_points_reach_the_driver_as_training_measures_them():
    """TensorBoard once got the held-out curve at the end only. Each curve row whose
    iteration measured a point carries the point's returns, exactly those of validation.csv."""
    from robench.trial import CurveConfig, EvalConfig, TrialSpec, run_trial

    ev = EvalConfig(test_size=2, grid_cells=0, curve=CurveConfig(every=0.5, size=3))
    spec = TrialSpec(
        "dr-g",
        "inverted-pendulum",
        2,
        1200,
        method_config={"episodes_per_round": 4},
        ppo={"steps_per_iteration": 0, "num_envs": 4, "n_epochs": 2},
        evaluation=ev,
    )
    rows: list[dict] = []
    result = run_trial(spec, callback=rows.append)
    assert len(rows) == len(result.curve)  # every iteration's row, once
    measured = [r for r in rows if "validation_env_steps" in r]
    by_point = result.validation.groupby("point", sort=True)
    assert len(measured) == by_point.ngroups == 2
    for row, (_, group) in zip(measured, by_point):
        returns = group["return"].to_numpy()
        assert row["validation_env_steps"] == group["env_steps"].iloc[0] == row["env_steps"]
        assert row["validation_returns"] == returns.tolist()


def test_the_sink_writes_held_out_points_live_and_the_end_adds_a_text_summary(tmp_path):
    from robench.study.tracking import TensorBoardSink, test_summary_markdown

    spec = {"task": "hopper", "method": "dr-g", "seed": 3, "method_config": {}}
    sink = TensorBoardSink(tmp_path, {"abc": spec})
    sink.trial_progress("abc", {"env_steps": 100, "mean_return": 1.0})
    sink.trial_progress(
        "abc",
        {
            "env_steps": 200,
            "mean_return": 2.0,
            "validation_env_steps": 200,
            "validation_returns": [1.0, 3.0, 5.0, 7.0],
        },
    )
    sink.close()  # no finished(): the point came with the training row alone
    (run,) = _runs(tmp_path).values()
    scalars = _scalars(run)
    # by hand: E_0 the mean 4; E_1 the expected worse of two draws, (7·1 + 5·3 + 3·5 + 1·7)/16
    # = 44/16 = 2.75; the worst 10% of four returns is the worst one, 1
    assert scalars["validation/E0"] == [(200, 4.0)]
    assert scalars["validation/E1"] == [(200, 2.75)]
    assert scalars["validation/worst10"] == [(200, 1.0)]
    table = test_summary_markdown({"in-range": {"E0": 10.0, "E1": 9.04}, "out-of-range": {}})
    assert table.splitlines() == [
        "| test set | E0 | E1 |",
        "|---|---:|---:|",
        "| in-range | 10.0 | 9.0 |",
        "| out-of-range |  |  |",
    ]
