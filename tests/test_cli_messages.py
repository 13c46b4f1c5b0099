"""Messages that once said too little or the wrong thing (issue 37, point 8): a filter that
matches nothing, a quoted k, a budget of 0 by flag and by key, and train's seed default."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from robench.cli import app

SUITE = """\
name: two
tasks: [inverted-pendulum, hopper]
methods:
  dr-u: {}
  db-uor: {k: [0, 1]}
seeds: [2, 4]
budget: {env_steps: 500}
"""


def invoke(*args: str):
    return CliRunner().invoke(app, list(args), env={"COLUMNS": "300"})


@pytest.mark.parametrize(
    "only,message",
    [
        ("method=dr-h", "suite 'two' has no method 'dr-h'; did you mean 'dr-u'?"),
        ("task=hoper", "suite 'two' has no task 'hoper'; did you mean 'hopper'?"),
        ("seed=3", "suite 'two' has no seed '3'; it has 2, 4"),
        ("k=5", "suite 'two' has no k '5'; it has 0, 1"),
        # one of two values a typo: still an error, or the typo would pass unseen
        ("method=dr-u,method=dr-g", "suite 'two' has no method 'dr-g'; did you mean 'dr-u'?"),
        (
            "method=dr-u,k=1",
            "every value is in suite 'two', but no trial has them together; `robench check` "
            "lists its trials",
        ),
    ],
)
def test_an_only_filter_that_matches_nothing_is_an_error(tmp_path, only, message):
    suite, results = tmp_path / "two.yaml", tmp_path / "r"
    suite.write_text(SUITE)
    for command in (["run", str(suite), "--results", str(results)], ["check", str(suite)]):
        result = invoke(*command, "--only", only)
        assert result.exit_code == 2, result.output
        prefix = f"{suite}: " if command[0] == "check" else ""
        assert result.output == f"error: {prefix}--only {only}: {message}\n"
    assert not results.exists()
    dry = invoke("run", str(suite), "--results", str(results), "--only", only, "--dry-run")
    assert dry.exit_code == 2 and message in dry.output


def test_an_only_filter_that_matches_runs_as_before(tmp_path):
    suite = tmp_path / "two.yaml"
    suite.write_text(SUITE)
    result = invoke(
        "run", str(suite), "--results", str(tmp_path / "r"), "--only", "k=1", "--dry-run"
    )
    rows = [line for line in result.output.splitlines() if line.rstrip().endswith("to run")]
    assert result.exit_code == 0 and len(rows) == 4, result.output
    assert result.output.strip().endswith("0 of 4 done, 4 to run.")


def test_a_k_filter_on_a_suite_without_k_says_so(tmp_path):
    suite = tmp_path / "two.yaml"
    suite.write_text(SUITE.replace("  db-uor: {k: [0, 1]}\n", ""))
    result = invoke("check", str(suite), "--only", "k=1")
    assert result.exit_code == 2
    assert result.output.endswith(
        "--only k=1: no trial of suite 'two' has a k (only UOR methods take k); drop that field\n"
    )


@pytest.mark.parametrize(
    "k,got",
    [('"1"', "'1'"), ('["1"]', "['1']"), ("[0, '21']", "[0, '21']")],
)
def test_a_quoted_k_says_it_is_a_string(tmp_path, k, got):
    suite = tmp_path / "two.yaml"
    suite.write_text(SUITE.replace("k: [0, 1]", f"k: {k}"))
    result = invoke("check", str(suite))
    assert result.exit_code == 2
    number = "21" if "21" in k else "1"
    assert result.output == (
        f"error: {suite}: methods.db-uor.k: must be a number or a list of numbers, got {got} "
        f"(a quoted number is a string: write {number} without quotes)\n"
    )


def test_a_budget_of_zero_reads_the_same_by_key_and_by_flag(tmp_path):
    suite = tmp_path / "two.yaml"
    suite.write_text(SUITE.replace("env_steps: 500", "env_steps: 0"))
    result = invoke("check", str(suite))
    assert result.exit_code == 2
    assert result.output == f"error: {suite}: budget.env_steps: must be a whole number > 0, got 0\n"
    args = ["train", "-m", "dr-u", "-t", "inverted-pendulum", "-n", "0", "--out", str(tmp_path)]
    result = invoke(*args)
    assert result.exit_code == 2
    assert result.output == "error: --steps: must be a whole number > 0, got 0\n"


def test_train_defaults_its_seed(monkeypatch, tmp_path):
    seen = {}

    def run_trial(spec, callback=None):
        seen["seed"] = spec.seed
        raise SystemExit(0)  # the seed is all this test needs; train nothing

    monkeypatch.setattr("robench.trial.run_trial", run_trial)
    args = ["train", "-m", "dr-u", "-t", "inverted-pendulum", "-n", "500", "--out", str(tmp_path)]
    result = invoke(*args)
    assert seen == {"seed": 2}, result.output
    assert "[default: 2]" in invoke("train", "--help").output
