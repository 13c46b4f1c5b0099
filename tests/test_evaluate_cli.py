"""The test protocol and the `robench train` / `robench export` commands."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import robench
from robench.cli import app
from robench.evaluate import grid_params, test_params, validation_params


def test_test_set_is_fixed_and_drawn_from_d():
    task = robench.make_task("hopper")
    a, b = test_params(task, 100, seed=0), test_params(task, 100, seed=0)
    assert a == b and len(a) == 100
    x = np.array([task.space.to_array(p) for p in a])
    assert task.space.contains(x).all()
    assert x[:, 0].mean() == pytest.approx(1000, abs=30)
    assert test_params(task, 100, seed=1) != a


def test_validation_set_differs_from_the_test_set():
    task = robench.make_task("hopper")
    val, test = validation_params(task, 100, 0), test_params(task, 100, 0)
    assert not set(map(tuple, (p.values() for p in val))) & set(
        map(tuple, (p.values() for p in test))
    )


def test_grid_cells_hold_their_params():
    task = robench.make_task("half-cheetah")
    g = grid_params(task, cells=10, per_cell=3, seed=1)
    assert len(g) == 300 and g["cell"].nunique() == 100
    for name in task.space.names:
        p = task.space[name]
        edges = np.linspace(p.low, p.high, 11)
        lo, hi = edges[g[f"cell_{name}"]], edges[g[f"cell_{name}"] + 1]
        assert ((g[name] >= lo) & (g[name] <= hi)).all()


def test_cli_train_writes_the_trial_and_export_matches(tmp_path):
    out = tmp_path / "t"
    args = [
        "train",
        "--method",
        "db-uor",
        "--task",
        "inverted-pendulum",
        "--k",
        "1",
        "--seed",
        "2",
        "--steps",
        "1500",
        "--out",
        str(out),
        "--test-size",
        "5",
        "--grid-cells",
        "2",
        "--grid-per-cell",
        "1",
    ]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    for name in ("trial.json", "curve.csv", "eval.csv", "grid.csv", "policy.npz"):
        assert (out / name).exists(), name
    info = json.loads((out / "trial.json").read_text())
    assert info["spec"]["method_config"]["k"] == 1.0 and info["env_steps"] >= 1500
    assert {"E0", "E1", "E21", "worst10"} <= set(info["test"])
    assert info["provenance"]["versions"]["numpy"]
    ev = pd.read_csv(out / "eval.csv")
    assert info["test"]["E1"] == pytest.approx(robench.metrics.uor(ev["return"].to_numpy(), 1))
    curve = pd.read_csv(out / "curve.csv")
    assert {"env_steps", "mean_return", "e_k", "worst10", "kept_fraction", "wall_s"} <= set(curve)

    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from robench.ppo.policy import Policy

    zip_path = tmp_path / "p.zip"
    result = CliRunner().invoke(app, ["export", str(out / "policy.npz"), "--sb3", str(zip_path)])
    assert result.exit_code == 0, result.output
    obs = np.random.default_rng(0).normal(size=(6, 4))
    ours = Policy.load(out / "policy.npz").act(obs)
    theirs, _ = PPO.load(zip_path, device="cpu").predict(obs.astype(np.float32), deterministic=True)
    np.testing.assert_allclose(theirs, ours, rtol=1e-4, atol=1e-4)


@pytest.mark.parametrize(
    "args,message",
    [
        (["--method", "db-uoor"], "did you mean 'db-uor'"),
        (["--method", "dr-u", "--k", "1"], "has no preference degree"),
        (["--task", "hoper"], "did you mean 'hopper'"),
        (["--steps", "0"], "--steps: must be a whole number > 0, got 0"),
    ],
)
def test_cli_train_rejects_bad_input(tmp_path, args, message):
    base = {
        "--method": "db-uor",
        "--task": "inverted-pendulum",
        "--seed": "0",
        "--steps": "100",
        "--out": str(tmp_path / "x"),
    }
    for flag, value in zip(args[::2], args[1::2]):
        base[flag] = value
    argv = ["train", *[t for kv in base.items() for t in kv]]
    result = CliRunner().invoke(app, argv)
    assert result.exit_code == 2
    assert message in result.output
    assert not (tmp_path / "x").exists()  # nothing written


def test_cli_export_missing_file(tmp_path):
    result = CliRunner().invoke(app, ["export", str(tmp_path / "none.npz"), "--sb3", "o.zip"])
    assert result.exit_code == 2 and "no such file" in result.output


def test_repeated_only_options_add_up(tmp_path):
    """`--only task=a --only task=b` keeps both tasks (a repeated option once dropped all but
    the last), in `run --dry-run` and in `check`."""
    smoke = Path(__file__).resolve().parent.parent / "suites" / "smoke.yaml"
    args = ["--only", "task=hopper", "--only", "task=inverted-pendulum,method=dr-g"]
    for argv in (
        ["run", str(smoke), "--results", str(tmp_path), "--dry-run", *args],
        ["check", str(smoke), *args],
    ):
        result = CliRunner(env={"COLUMNS": "200"}).invoke(app, argv)
        assert result.exit_code == 0, result.output
        assert "hopper" in result.output and "inverted-pendulum" in result.output
        assert "dr-u" not in result.output  # the method filter applies to both
    assert not any(tmp_path.iterdir())  # a dry run writes nothing


def test_cli_train_sets_any_typed_knob_and_records_it(tmp_path):
    out = tmp_path / "t"
    args = ["train", "-m", "dr-u", "-t", "inverted-pendulum", "--steps", "400", "--out",
            str(out), "--test-size", "3", "--grid-cells", "0", "--set", "ppo.ent_coef=0.01",
            "--set", "ppo.steps_per_iteration=200",
            "--set", "method.episodes_per_round=2"]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    spec = json.loads((out / "trial.json").read_text())["spec"]
    assert spec["ppo"]["ent_coef"] == 0.01 and spec["ppo"]["steps_per_iteration"] == 200
    assert spec["method_config"]["episodes_per_round"] == 2


@pytest.mark.parametrize(
    "setting,message",
    [
        ("ppo.ent_cof=0.01", "did you mean 'ent_coef'"),
        ("ppo.ent_coef=abc", "--set ppo.ent_coef: must be a number, got 'abc'"),
        ("foo.x=1", "'foo' is not a config; set ppo.KEY or method.KEY"),
        ("ppo.ent_coef", "write SCOPE.KEY=VALUE"),
        ("method.episodes_per_rond=3", "did you mean 'episodes_per_round'"),
    ],
)
def test_cli_train_refuses_a_bad_setting_in_one_line(tmp_path, setting, message):
    args = ["train", "-m", "dr-u", "-t", "inverted-pendulum", "--steps", "100", "--out",
            str(tmp_path / "x"), "--set", setting]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2 and message in result.output, result.output
    assert len(result.output.strip().splitlines()) == 1 and not (tmp_path / "x").exists()
