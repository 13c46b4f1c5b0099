"""robench tune: a tiny study runs, prunes when told, resumes, shares a SQLite storage across
processes, and writes an overlay that a suite accepts and that changes its trials."""

import textwrap

import numpy as np
import optuna
import pytest
from typer.testing import CliRunner

from robench.cli import app
from robench.evaluate import test_params, validation_params
from robench.study.suite import load_suite
from robench.study.tune import TuneSpec, run_study, write_overlay

SUITE = """\
name: tunesuite
tasks: [inverted-pendulum]
methods:
  epopt: {episodes_per_round: 6, warmup_fraction: 0.2}
  db-uor: {k: [1], blocks: 4}
seeds: [2]
budget: {env_steps: 600}
ppo: {defaults: {steps_per_iteration: 300}}
evaluation: {test_size: 4, grid_cells: 0}
"""


@pytest.fixture
def suite(tmp_path):
    path = tmp_path / "suites" / "s.yaml"
    path.parent.mkdir()
    path.write_text(textwrap.dedent(SUITE))
    return load_suite(path)


def spec(suite, method="db-uor"):
    return TuneSpec(suite, method, "inverted-pendulum", seeds=1, validation_size=3)


def test_tiny_study_resumes_and_writes_an_overlay(suite, tmp_path):
    study = run_study(spec(suite), trials=3, results=tmp_path / "r", pruner="none")
    assert len(study.trials) == 3
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials)
    assert study.user_attrs["target"] == "E1 on the validation set"
    again = run_study(spec(suite), trials=2, results=tmp_path / "r", pruner="none")
    assert len(again.trials) == 5  # resumed from the SQLite file under results/tuning/
    overlay = write_overlay(again, spec(suite), suite.path.parent / "tuned" / "db.yaml")
    best = again.best_trial
    tuned = load_suite_with(suite.path, "tuned/db.yaml")
    t = next(t for t in tuned.trials if t.spec.method == "db-uor")
    assert t.spec.ppo["actor_lr"] == pytest.approx(best.params["ppo.actor_lr"])
    assert t.spec.method_config["blocks"] == best.params["blocks_per_parameter"] ** 2
    assert t.id != next(x for x in suite.trials if x.spec.method == "db-uor").id
    result = CliRunner().invoke(app, ["check", str(suite.path.parent / "with.yaml")])
    assert result.exit_code == 0, result.output
    assert overlay.read_text().startswith("# Tuned by `robench tune`")


def load_suite_with(path, include):
    text = path.read_text() + f"include: [{include}]\n"
    with_path = path.parent / "with.yaml"
    with_path.write_text(text)
    return load_suite(with_path)


def test_pruning_when_told(suite, tmp_path):
    always = optuna.pruners.ThresholdPruner(lower=float("inf"))  # every value is too low
    study = run_study(spec(suite, "epopt"), trials=2, results=tmp_path / "r", pruner=always)
    assert [t.state for t in study.trials] == [optuna.trial.TrialState.PRUNED] * 2
    assert all(len(t.intermediate_values) == 1 for t in study.trials)  # stopped at checkpoint 1
    never = run_study(spec(suite, "epopt"), trials=1, results=tmp_path / "r2", pruner="none")
    assert never.trials[0].state == optuna.trial.TrialState.COMPLETE
    assert len(never.trials[0].intermediate_values) == 4


def test_two_processes_share_one_sqlite_study(suite, tmp_path):
    study = run_study(
        spec(suite), trials=2, results=tmp_path / "r", workers=2, pruner="none", sampler="random"
    )
    assert len(study.trials) == 2
    assert len({t.user_attrs["pid"] for t in study.trials}) == 2


def test_validation_set_is_not_the_test_set(suite):
    from robench.api import make_task

    task = make_task("inverted-pendulum")
    assert validation_params(task, 20, 0) != test_params(task, 20, 0)


def test_cli_tune(suite, tmp_path):
    out = tmp_path / "tuned.yaml"
    result = CliRunner().invoke(
        app,
        [
            "tune",
            str(suite.path),
            "--method",
            "epopt",
            "--task",
            "inverted-pendulum",
            "--trials",
            "2",
            "--seeds",
            "1",
            "--results",
            str(tmp_path / "r"),
            "--overlay",
            str(out),
            "--pruner",
            "none",
        ],
        env={"COLUMNS": "200"},
    )
    assert result.exit_code == 0, result.output
    assert "2 trials in the study" in result.output and out.exists()
    bad = CliRunner().invoke(
        app,
        [
            "tune",
            str(suite.path),
            "--method",
            "mrpo",
            "--task",
            "inverted-pendulum",
            "--results",
            str(tmp_path / "r"),
        ],
    )
    assert bad.exit_code == 2 and "no trial of method 'mrpo'" in bad.output


def test_the_objective_is_the_validation_curve_final_or_area(suite, tmp_path):
    """Each intermediate value is a point of the held-out curve (never the training
    episodes); ``final`` returns the last point, ``area`` the mean of the points."""
    with pytest.raises(ValueError, match="objective: must be final or area"):
        TuneSpec(suite, "epopt", "inverted-pendulum", objective="best")
    final = run_study(spec(suite, "epopt"), trials=1, results=tmp_path / "f", pruner="none")
    values = list(final.trials[0].intermediate_values.values())
    assert len(values) == 4 and final.trials[0].value == pytest.approx(values[-1])
    area_spec = TuneSpec(
        suite, "epopt", "inverted-pendulum", seeds=1, validation_size=3, objective="area"
    )
    area = run_study(area_spec, trials=1, results=tmp_path / "a", pruner="none")
    t = area.trials[0]
    assert t.user_attrs["objective"] == "area"
    # the same trial (same sampler seed) measured the same curve; its value is the mean
    assert t.params == final.trials[0].params
    assert t.value == pytest.approx(np.mean(values))


# --- a study you can trust: resumes that continue, budgets that never mix, one-line errors ---


def _params(study) -> list[tuple]:
    return [tuple(sorted(t.params.items())) for t in study.trials]


def test_a_resumed_study_draws_new_parameters(suite, tmp_path):
    """Before, the sampler was rebuilt with the same seed on every run, so a resume's trials
    repeated the first ones exactly. Now its draws are seeded per trial number."""
    first = run_study(spec(suite), trials=2, results=tmp_path / "r", pruner="none",
                      sampler="random")  # fmt: skip
    again = run_study(spec(suite), trials=2, results=tmp_path / "r", pruner="none",
                      sampler="random")  # fmt: skip
    old, new = _params(first)[:2], _params(again)[2:]
    assert len(new) == 2 and not set(old) & set(new)
    fresh = run_study(spec(suite), trials=2, results=tmp_path / "r2", pruner="none",
                      sampler="random")  # fmt: skip
    assert _params(fresh) == old  # the same study made afresh draws the same


@pytest.mark.parametrize("name", ["random", "tpe"])
def test_two_processes_with_one_seed_on_one_storage_do_not_duplicate(tmp_path, name):
    from robench.study.tune import _sampler

    url = f"sqlite:///{tmp_path / 'shared.db'}"
    a = optuna.create_study(study_name="s", storage=url, sampler=_sampler(name, 7))
    b = optuna.load_study(study_name="s", storage=url, sampler=_sampler(name, 7))
    xa = a.ask().suggest_float("x", 0.0, 1.0)  # trial 0, in one process
    xb = b.ask().suggest_float("x", 0.0, 1.0)  # trial 1, in another, started alike
    assert xa != xb


def test_a_resume_that_measures_otherwise_is_refused_in_one_line(suite, tmp_path):
    run_study(spec(suite), trials=1, results=tmp_path / "r", pruner="none")
    for change, said in (
        ({"budget_env_steps": 1200}, "budget 600 env steps there, 1,200 env steps here"),
        ({"seeds": 2}, "--seeds 1 there, 2 here"),
        ({"objective": "area"}, "--objective final there, area here"),
        ({"validation_size": 5}, "validation set {'size': 3, 'seed': 0} there"),
    ):
        other = TuneSpec(suite, "db-uor", "inverted-pendulum",
                         **{"seeds": 1, "validation_size": 3, **change})  # fmt: skip
        with pytest.raises(ValueError, match="measured something else") as err:
            run_study(other, trials=1, results=tmp_path / "r", pruner="none")
        assert said in str(err.value) and "another --study name" in str(err.value)
        assert "\n" not in str(err.value)


def test_a_study_made_before_protocols_were_recorded_is_refused(suite, tmp_path):
    from robench.study.tune import make_storage

    name = "tunesuite-db-uor-inverted-pendulum"
    old = optuna.create_study(study_name=name, storage=make_storage(None, tmp_path / "r", name))
    old.add_trial(optuna.trial.create_trial(params={}, distributions={}, value=1.0))
    with pytest.raises(ValueError, match="made before robench recorded what a study measures"):
        run_study(spec(suite), trials=1, results=tmp_path / "r", pruner="none")


def _tune(suite, tmp_path, *extra, trials="2"):
    args = ["tune", str(suite.path), "-m", "epopt", "-t", "inverted-pendulum", "--trials",
            trials, "--seeds", "1", "--pruner", "none", *extra]  # fmt: skip
    return CliRunner().invoke(app, args, env={"COLUMNS": "200"})


def test_every_path_and_storage_mistake_is_one_line_before_any_trial(suite, tmp_path, monkeypatch):
    import errno
    import tempfile

    afile = tmp_path / "afile"
    afile.write_text("")
    cases = [
        (["--results", str(afile)], "--results"),
        (["--results", str(tmp_path / "r"), "--storage", "foo://bar"], "--storage foo://bar"),
        (["--results", str(tmp_path / "r"), "--storage", "sqlite:////proc/nope/x.db"],
         "--storage sqlite:////proc/nope/x.db"),
        (["--results", str(tmp_path / "r"), "--overlay", "/proc/nope/o.yaml"], "--overlay"),
    ]  # fmt: skip
    for extra, flag in cases:
        result = _tune(suite, tmp_path, *extra)
        assert result.exit_code == 2, result.output
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"error: {flag}"), result.output
        assert "Traceback" not in result.output and "trial 0" not in result.output

    def denied(*args, **kwargs):  # what a read-only folder does (root may write anywhere)
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "mkstemp", denied)
    result = _tune(suite, tmp_path, "--results", str(tmp_path / "ro"))
    assert result.exit_code == 2 and "Read-only file system" in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_export_to_a_folder_that_cannot_be_written_is_one_line(tmp_path):
    import numpy as np_

    from robench.ppo.config import PPOConfig
    from robench.ppo.policy import Policy

    path = tmp_path / "policy.npz"
    Policy.create(3, 2, -np_.ones(2), np_.ones(2), PPOConfig(), np_.random.default_rng(0)).save(
        path
    )
    result = CliRunner().invoke(app, ["export", str(path), "--sb3", "/proc/nope/p.zip"])
    assert result.exit_code == 2 and result.output.startswith("error: --sb3 /proc/nope/p.zip")
    assert len(result.output.strip().splitlines()) == 1


def test_in_a_pipe_a_tune_prints_its_estimate_then_a_line_per_trial(suite, tmp_path):
    result = _tune(suite, tmp_path, "--results", str(tmp_path / "r"))
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0].startswith("tuning epopt on inverted-pendulum: 2 trials × 1 seed of 600")
    assert "at most ≈" in result.output.split("trial 0")[0]
    per_trial = [ln for ln in lines if ln.startswith("trial ")]
    assert [ln.split()[1] for ln in per_trial] == ["0", "1"]
    assert all("value" in ln and "best" in ln and "complete" in ln for ln in per_trial)
    # the hint names the overlay literally (rich took "[tuned/…]" for markup before)
    overlay = tmp_path / "r" / "tuning" / "epopt-inverted-pendulum.yaml"
    assert overlay.exists()
    assert "include: [" in result.output and "epopt-inverted-pendulum.yaml]`" in result.output


def test_a_space_tunes_those_knobs_alone_and_a_wrong_name_is_one_line(suite, tmp_path):
    only = TuneSpec(suite, "db-uor", "inverted-pendulum", seeds=1, validation_size=3,
                    space=("actor_lr", "ent_coef"))  # fmt: skip
    study = run_study(only, trials=1, results=tmp_path / "r", pruner="none")
    assert set(study.trials[0].params) == {"ppo.actor_lr", "ppo.ent_coef"}  # no blocks
    assert set(study.user_attrs["protocol"]["search_space"]) == {"ppo.actor_lr", "ppo.ent_coef"}
    with pytest.raises(ValueError, match="'lr' is not a PPO knob robench tunes"):
        TuneSpec(suite, "db-uor", "inverted-pendulum", space=("lr",))
