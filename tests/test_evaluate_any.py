"""`robench evaluate`: stored trials on any test set, policies of other libraries, the worst
case over the box, and an SB3 zip that loads without robench."""

from __future__ import annotations

import json
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import robench
from robench import numeric
from robench.cli import app
from robench.study.agents import AgentError, load_agent
from robench.study.executors import LocalExecutor
from robench.study.runner import run_suite
from robench.study.scoring import EVALUATIONS, EvaluateOptions, evaluate_trial_folder, trial_of
from robench.study.suite import build_suite
from robench.study.worst_case import crn_returns, mesh_worst, search_worst

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "results" / "reference" / "budget-8x"

TINY = {
    "name": "later",
    "tasks": ["inverted-pendulum"],
    "methods": {"dr-u": {"episodes_per_round": 4}},
    "seeds": [2, 4],
    "budget": {"env_steps": 3000},
    "ppo": {"defaults": {"steps_per_iteration": 500}},
    "evaluation": {"test_size": 6, "grid_cells": 0, "deterministic": False},
}


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """Two tiny trials, evaluated at the end of training on in-range alone."""
    root = tmp_path_factory.mktemp("later")
    suite = build_suite(TINY)
    run_suite(suite, root, LocalExecutor(1))
    return root, [root / "later" / t.id for t in suite.trials]


def _runs_of(trial: Path, test_set: str) -> list[Path]:
    """The evaluations stored beside ``trial`` of the set ``test_set``."""
    folder = trial / EVALUATIONS
    runs = sorted(folder.iterdir()) if folder.is_dir() else []
    defined = [(r, json.loads((r / "run.json").read_text())["definition"]) for r in runs]
    return [r for r, d in defined if d.get("test_set") == test_set]


def _invoke(*args: str):
    return CliRunner().invoke(app, ["evaluate", *args])


def test_a_reevaluation_of_a_trials_own_set_equals_its_eval_csv(store):
    _root, trials = store
    trial = trial_of(trials[0])
    agent = load_agent(trials[0]).bind(trial.task)
    from robench.study.scoring import trial_test_set

    frame = trial_test_set(trial, "in-range").run(agent.runner, trial.task)
    own = pd.read_csv(trials[0] / "eval.csv")
    pd.testing.assert_frame_equal(frame, own, check_exact=True)  # sampled actions, to the bit


def test_a_committed_reference_trial_reevaluates_to_its_bits():
    """A Half Cheetah trial of the eight-times-budget study, on its own platform."""
    folder = REFERENCE / "1a124678b944"
    if not (folder / "policy.npz").is_file():
        pytest.skip("the reference trial is not in this checkout")
    recorded = json.loads((folder / "trial.json").read_text())["provenance"]["numeric_platform"]
    if recorded["id"] != numeric.platform_id():
        pytest.skip(f"made on {recorded['id']}, this is {numeric.platform_id()}")
    trial = trial_of(folder)
    from robench.study.scoring import trial_test_set

    run = trial_test_set(trial, "in-range")
    frame = run.run(load_agent(folder).bind(trial.task).runner, trial.task)
    own = pd.read_csv(folder / "eval.csv")
    own = own[own.test_set == "in-range"].reset_index(drop=True)
    assert np.array_equal(frame["return"].to_numpy(), own["return"].to_numpy())


def test_a_set_declared_after_training_is_evaluated_stored_and_reported(store, tmp_path):
    root, trials = store
    before = {p: p.read_bytes() for t in trials for p in t.iterdir() if p.is_file()}
    result = _invoke(str(root), "--test-sets", "out-of-range", "--workers", "1", "--format", "csv")
    assert result.exit_code == 0, result.output
    rows = pd.read_csv(pd.io.common.StringIO(result.stdout))
    assert set(rows["test_set"]) == {"out-of-range"} and len(rows) == 2
    for t in trials:  # one stored run of the set each (whatever other tests stored there)
        runs = _runs_of(t, "out-of-range")
        assert len(runs) == 1 and (runs[0] / "eval.csv").is_file()
    after = {p: p.read_bytes() for t in trials for p in t.iterdir() if p.is_file()}
    assert after == before  # the trial's own files are untouched
    # a rerun reads the stored results back: the same numbers, nothing new written
    again = _invoke(str(root), "--test-sets", "out-of-range", "--workers", "1", "--format", "csv")
    assert again.stdout == result.stdout
    assert all(len(_runs_of(t, "out-of-range")) == 1 for t in trials)
    report = CliRunner().invoke(app, ["report", "--results", str(root), "--suite", "later"])
    assert report.exit_code == 0, report.output
    assert "out-of-range" in report.output


def test_a_new_test_set_of_a_task_scores_the_stored_policies(store, monkeypatch):
    """A set the task declares only after the study (a plugin's, say)."""
    import dataclasses

    from robench.params import Box, Uniform

    _root, trials = store
    task_cls = type(robench.make_task("inverted-pendulum"))
    declared = task_cls.test_sets

    def test_sets(self):
        space = self.space
        heavy = Uniform(Box(tuple(dataclasses.replace(p, low=p.low + 0.9 * p.width)
                                  for p in space.params)))  # fmt: skip
        return {**declared(self), "heavy-end": heavy}

    monkeypatch.setattr(task_cls, "test_sets", test_sets)
    options = EvaluateOptions(test_sets=("heavy-end",))
    out = evaluate_trial_folder(trials[1], options)
    assert set(out["sets"]) == {"heavy-end"} and np.isfinite(out["sets"]["heavy-end"]["E1"])
    # stored beside the trial, and drawn from the new set: every parameter in its top tenth
    frame = pd.read_csv(trials[1] / EVALUATIONS / out["sets"]["heavy-end"]["key"] / "eval.csv")
    assert set(frame["test_set"]) == {"heavy-end"}
    for p in robench.make_task("inverted-pendulum").space.params:
        assert (frame[p.name] >= p.low + 0.9 * p.width - 1e-9).all(), p.name


def test_an_exported_policy_scores_as_the_trial(store, tmp_path):
    _root, trials = store
    a = _invoke(str(trials[0] / "policy.npz"), "-t", "inverted-pendulum", "--format", "json",
                "--stochastic", "--size", "6")  # fmt: skip
    assert a.exit_code == 0, a.output
    got = json.loads(a.stdout)[0]["sets"]["in-range"]
    info = json.loads((trials[0] / "trial.json").read_text())
    assert got["E1"] == pytest.approx(info["test"]["E1"], abs=0)


def test_a_callable_and_an_sb3_zip_trained_by_sb3(tmp_path):
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    from stable_baselines3 import PPO

    env = gym.make("robench/InvertedPendulum-v0")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(128)
    model.save(tmp_path / "sb3.zip")
    zipped = _invoke(str(tmp_path / "sb3.zip"), "-t", "inverted-pendulum", "--size", "4",
                     "--format", "json")  # fmt: skip
    assert zipped.exit_code == 0, zipped.output
    (tmp_path / "mine.py").write_text(
        "import numpy as np\n"
        "def one(obs):\n    return np.array([-0.5 * obs[1]])\n"
        "def batch(obs):\n    return -0.5 * obs[:, 1:2]\n"
    )
    one = _invoke(f"{tmp_path / 'mine.py'}:one", "-t", "inverted-pendulum", "--size", "4",
                  "--format", "json")  # fmt: skip
    batch = _invoke(f"{tmp_path / 'mine.py'}:batch", "-t", "inverted-pendulum", "--size", "4",
                    "--format", "json")  # fmt: skip
    assert one.exit_code == 0 and batch.exit_code == 0, one.output + batch.output
    assert json.loads(one.stdout)[0]["sets"] == json.loads(batch.stdout)[0]["sets"]


@pytest.mark.parametrize(
    "args,message",
    [
        (["-t", "hopper"], "takes observations of size 4, task 'hopper' gives 11"),
        (["-t", "hoper"], "did you mean 'hopper'"),
        ([], "name its task with --task"),
        (["-t", "inverted-pendulum", "--mesh", "1"], "at least 2 points"),
        (["-t", "inverted-pendulum", "--format", "xml"], "--format xml"),
    ],
)
def test_a_policy_that_does_not_fit_is_refused_in_one_line(store, args, message):
    _root, trials = store
    result = _invoke(str(trials[0] / "policy.npz"), *args)
    assert result.exit_code == 2, result.output
    assert message in result.output and len(result.output.strip().splitlines()) == 1


def test_a_callable_that_returns_the_wrong_shape_is_refused(tmp_path):
    (tmp_path / "bad.py").write_text("import numpy as np\ndef act(obs):\n    return np.zeros(3)\n")
    result = _invoke(f"{tmp_path / 'bad.py'}:act", "-t", "inverted-pendulum")
    assert result.exit_code == 2 and "returned an action of shape (3,)" in result.output
    with pytest.raises(AgentError, match="has no nothing"):
        load_agent(f"{tmp_path / 'bad.py'}:nothing")


def test_candidates_share_their_episodes(store):
    _root, trials = store
    trial = trial_of(trials[0])
    agent = load_agent(trials[0]).bind(trial.task)
    p = trial.task.space.center()
    q = dict(p, **{trial.task.space.names[0]: trial.task.space.high[0]})
    both = crn_returns(agent, trial.task, [p, q, p], 3, 5, deterministic=False)
    assert np.array_equal(both[0], both[2])  # the same parameters: the same returns
    fresh = crn_returns(agent, trial.task, [p], 3, 5, deterministic=False, fresh=True)
    assert not np.array_equal(fresh[0], both[0])  # fresh episodes are others


def test_the_search_finds_no_better_than_the_test_sets_worst(store):
    _root, trials = store
    trial = trial_of(trials[1])
    task = trial.task
    agent = load_agent(trials[1]).bind(task)
    own = pd.read_csv(trials[1] / "eval.csv")
    prior = own.groupby("param_index").agg({**{n: "first" for n in task.space.names},
                                            "return": "mean"})  # fmt: skip
    for sampler in ("cmaes", "tpe"):
        found = search_worst(agent, task, 16, 1, 0, sampler=sampler, prior=prior,
                             deterministic=False, num_envs=4, fresh=3)  # fmt: skip
        # at most the test set's worst: its rows are candidates too, marked as such
        assert found.value <= prior["return"].min()
        assert (found.frame["source"] == "test set").sum() == len(prior)
        x = np.array([[found.params[n] for n in task.space.names]])
        assert task.space.contains(x).all()
        assert len(found.fresh) == 3 and found.candidates == 16
        # the search's own 16 candidates, inside the box, each its mean on the same episodes
        searched = found.frame[found.frame["source"] == "search"]
        assert len(searched) == 16
        assert task.space.contains(searched[list(task.space.names)].to_numpy(float)).all()
        if sampler == "cmaes":  # CMA-ES starts from the test set's worst environment
            start = prior.loc[prior["return"].idxmin(), list(task.space.names)]
            assert searched.iloc[0][list(task.space.names)].tolist() == start.tolist()
        first = {n: float(searched.iloc[0][n]) for n in task.space.names}
        again = crn_returns(agent, task, [first], 1, 0, deterministic=False, num_envs=4)
        assert float(again.mean()) == float(searched.iloc[0]["value"])
    mesh = mesh_worst(agent, task, 3, 1, 0, deterministic=False, fresh=2)
    assert mesh.candidates == 9 and mesh.value == mesh.frame["value"].min()
    lows = set(mesh.frame[task.space.names[0]])
    assert lows == {task.space.low[0], task.space.center()[task.space.names[0]],
                    task.space.high[0]}  # fmt: skip


def test_the_cli_reports_the_worst_case_and_draws_it(store, tmp_path):
    _root, trials = store
    png = tmp_path / "w.png"
    result = _invoke(str(trials[0]), "--mesh", "3", "--search", "8", "--fresh", "2",
                     "--figure", str(png))  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "worst case over the box" in result.output and png.stat().st_size > 10_000
    assert all(len(line) <= 80 for line in result.output.splitlines())
    kinds = [json.loads((d / "run.json").read_text())["kind"]
             for d in (trials[0] / EVALUATIONS).iterdir()]  # fmt: skip
    assert kinds.count("worst case") == 2


def test_the_exported_zip_loads_where_robench_is_not(store, tmp_path):
    """A Python that sees SB3 and torch but no robench (its site-packages, none of the .pth
    files that put robench on the path) loads the zip and acts as robench does."""
    pytest.importorskip("stable_baselines3")
    from robench.ppo.policy import Policy

    _root, trials = store
    zip_path = tmp_path / "p.zip"
    result = CliRunner().invoke(app, ["export", str(trials[0] / "policy.npz"), "--sb3",
                                      str(zip_path)])  # fmt: skip
    assert result.exit_code == 0, result.output
    obs = np.random.default_rng(0).normal(size=(5, 4))
    np.save(tmp_path / "obs.npy", obs)
    code = (
        "import sys; sys.path.append(sys.argv[1])\n"
        "try:\n    import robench\n    raise SystemExit('robench importable')\n"
        "except ModuleNotFoundError:\n    pass\n"
        "import numpy as np\nfrom stable_baselines3 import PPO\n"
        "a, _ = PPO.load(sys.argv[2], device='cpu').predict("
        "np.load(sys.argv[3]).astype(np.float32), deterministic=True)\n"
        "np.save(sys.argv[4], a)\n"
        "assert not [m for m in sys.modules if m.startswith('robench')]\n"
    )
    done = subprocess.run(
        [sys.executable, "-I", "-S", "-c", code, sysconfig.get_paths()["purelib"],
         str(zip_path), str(tmp_path / "obs.npy"), str(tmp_path / "act.npy")],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    ours = Policy.load(trials[0] / "policy.npz").act(obs)
    np.testing.assert_allclose(np.load(tmp_path / "act.npy"), ours, rtol=1e-4, atol=1e-4)


def test_a_store_on_two_processes_and_the_reports_worst_case_table(store):
    root, trials = store
    result = _invoke(str(root), "--mesh", "3", "--fresh", "2", "--workers", "2")
    assert result.exit_code == 0, result.output
    assert "2/2" in result.output  # a line per trial in a pipe, on stderr
    report = CliRunner().invoke(app, ["report", "--results", str(root), "--suite", "later"])
    assert report.exit_code == 0, report.output
    assert "Worst case found" in report.output
    from robench.report.build import build_report
    from robench.report.worst_cases import worst_case_table

    table = worst_case_table(build_report(root, "later"))
    mesh = table[table.how == "mesh"].iloc[0]
    fresh = [json.loads((d / "run.json").read_text())["result"]["fresh_mean"]
             for t in trials for d in (t / EVALUATIONS).iterdir()
             if json.loads((d / "run.json").read_text()).get("definition", {}).get("how")
             == "mesh"]  # fmt: skip
    assert mesh.n == 2 and mesh.fresh == pytest.approx(np.mean(fresh))
    assert mesh.lo <= mesh.fresh <= mesh.hi


def test_a_video_of_the_worst_parameters_or_what_to_install(store, tmp_path, monkeypatch):
    import os

    _root, trials = store
    monkeypatch.delenv("MUJOCO_GL", raising=False)

    class Failed:
        returncode = 1

    with monkeypatch.context() as m:  # a machine with neither EGL nor OSMesa
        m.setattr(subprocess, "run", lambda *a, **k: Failed())
        result = _invoke(str(trials[0]), "--mesh", "2", "--video", str(tmp_path / "v.gif"))
    assert result.exit_code == 2 and "apt install libegl1" in result.output
    # a fresh process, as a user runs it: MuJoCo not imported before the back end is chosen
    path = tmp_path / "v.gif"
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    done = subprocess.run(
        [str(Path(sys.executable).with_name("robench")), "evaluate", str(trials[0]), "--mesh",
         "2", "--fresh", "1", "--video", str(path)],
        capture_output=True, text=True, timeout=300, env=env,
    )  # fmt: skip
    if done.returncode == 2 and "no offscreen OpenGL" in done.stderr:
        pytest.skip("no offscreen OpenGL on this machine")
    assert done.returncode == 0, done.stderr[-2000:]
    from PIL import Image

    assert Image.open(path).n_frames > 1 and "one episode at" in done.stderr
