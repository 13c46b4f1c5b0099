"""A budget is passed by up to one iteration, and robench says so (issue 37, point 9):
`check` prints the env steps a trial takes in whole iterations, `report` how far the finished
trials went past their budgets."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from robench.cli import app
from robench.report import build_report
from robench.study.check import iteration_row
from robench.trial import TrialSpec
from tests.test_report import make_store


def test_a_trial_takes_whole_iterations():
    # DR-G plans 8 episodes of 1000 steps: 8,000 a round; 12,000 steps take two rounds
    spec = TrialSpec("dr-g", "hopper", 2, 12_000, method_config={"episodes_per_round": 8})
    row = iteration_row(spec)
    assert row.env_steps_per_iteration == 8_000 and row.trial_env_steps == 16_000
    by_iterations = TrialSpec("dr-g", "hopper", 2, {"iterations": 3})
    assert iteration_row(by_iterations).trial_env_steps == 3 * 8_000


def test_check_prints_what_a_trial_takes(tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text(
        "name: s\ntasks: [hopper]\nmethods: {dr-g: {episodes_per_round: 8}}\nseeds: [2]\n"
        "budget: {env_steps: 12000}\n"
    )
    result = CliRunner().invoke(app, ["check", str(suite)], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    (header,) = [ln for ln in result.output.splitlines() if ln.split()[:2] == ["task", "method"]]
    (row,) = [ln for ln in result.output.splitlines() if ln.split()[:2] == ["hopper", "dr-g"]]
    assert header.split()[-1] == "budget" and row.split()[-2:] == ["12k", "(16k)"]
    assert "a budget is passed by up to one iteration" in " ".join(result.output.split())


def test_the_report_says_how_far_trials_went_past_their_budgets(tmp_path):
    root = make_store(tmp_path / "r")  # every trial recorded 100 env steps
    manifest_path = root / "syn" / "suite.json"
    manifest = json.loads(manifest_path.read_text())
    for i, spec in enumerate(manifest["trials"].values()):
        spec["budget"] = {"env_steps": 80 if i == 0 else 100}
    manifest_path.write_text(json.dumps(manifest))
    notes = build_report(root, aggregate=False).notes
    first = next(iter(manifest["trials"]))
    assert (
        "the trials ran past their env-step budgets by 0% (median) and at most 25% "
        f"({first}: 100 env steps of 80): the last iteration always runs whole "
        "(docs/suites.md)."
    ) in notes
    for i, spec in enumerate(manifest["trials"].values()):  # 1.49% must not read as 1%
        spec["budget"] = {"env_steps": 100 if i else 98.53}
    manifest_path.write_text(json.dumps(manifest))
    (note,) = [n for n in build_report(root, aggregate=False).notes if "past their" in n]
    assert "by 0% (median) and at most 1.5% (" in note
    for spec in manifest["trials"].values():
        spec["budget"] = {"env_steps": 100}
    manifest_path.write_text(json.dumps(manifest))
    assert not any("past their" in n for n in build_report(root, aggregate=False).notes)
