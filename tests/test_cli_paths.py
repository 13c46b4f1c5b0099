"""Output paths that cannot be written are one line and exit code 2, said before anything
trains (issue 37, point 5: they were tracebacks, ``train``'s after the trial had trained)."""

from __future__ import annotations

import errno
import tempfile

import pytest
from typer.testing import CliRunner

from robench.cli import app
from robench.trial import folder_problem

SUITE = """\
name: ok
tasks: [inverted-pendulum]
methods:
  dr-u: {}
seeds: [2]
budget: {env_steps: 500}
evaluation: {test_size: 2, grid_cells: 0}
"""

FIX = "; name a folder you can write to (created if missing)\n"


@pytest.fixture
def no_training(monkeypatch):
    """Any trial that starts fails the test: the path must be refused first."""

    def trained(*args, **kwargs):
        raise AssertionError("a trial started before the path was checked")

    monkeypatch.setattr("robench.trial.run_trial", trained)
    monkeypatch.setattr("robench.study.runner.run_suite", trained)


def invoke(*args: str):
    return CliRunner().invoke(app, list(args), env={"COLUMNS": "300"})


def test_a_results_file_is_one_line(tmp_path, no_training):
    suite, afile = tmp_path / "ok.yaml", tmp_path / "afile"
    suite.write_text(SUITE)
    afile.write_text("")
    result = invoke("run", str(suite), "--results", str(afile))
    assert result.exit_code == 2
    assert result.output == f"error: --results {afile}: {afile} is a file, not a folder{FIX}"
    # a file above the folder is named too
    result = invoke("run", str(suite), "--results", str(afile / "sub"))
    sub = afile / "sub"
    assert result.output == f"error: --results {sub}: {afile} is a file, not a folder{FIX}"


def test_a_results_folder_that_cannot_be_created_is_one_line(tmp_path, no_training):
    suite = tmp_path / "ok.yaml"
    suite.write_text(SUITE)
    result = invoke("run", str(suite), "--results", "/proc/robench-x")
    assert result.exit_code == 2
    assert result.output == (
        f"error: --results /proc/robench-x: cannot create /proc/robench-x (No such file or "
        f"directory){FIX}"
    )


def test_a_results_folder_that_cannot_be_written_is_one_line(tmp_path, monkeypatch, no_training):
    suite, results = tmp_path / "ok.yaml", tmp_path / "results"
    suite.write_text(SUITE)
    (results / "ok").mkdir(parents=True)

    def denied(*args, **kwargs):  # what a read-only folder does (root may write anywhere)
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", denied)
    result = invoke("run", str(suite), "--results", str(results))
    assert result.exit_code == 2
    assert result.output == (
        f"error: --results {results}: cannot write in {results / 'ok'} (Permission denied){FIX}"
    )


def test_a_tensorboard_file_is_one_line(tmp_path, no_training):
    suite, afile = tmp_path / "ok.yaml", tmp_path / "afile"
    suite.write_text(SUITE)
    afile.write_text("")
    results = str(tmp_path / "r")
    result = invoke("run", str(suite), "--results", results, "--tensorboard", str(afile))
    assert result.exit_code == 2
    assert result.output == f"error: --tensorboard {afile}: {afile} is a file, not a folder{FIX}"


def test_train_out_a_file_is_refused_before_training(tmp_path, no_training):
    afile = tmp_path / "afile"
    afile.write_text("")
    args = ["train", "-m", "dr-u", "-t", "inverted-pendulum", "-n", "500", "--out", str(afile)]
    result = invoke(*args)
    assert result.exit_code == 2
    assert result.output == f"error: --out {afile}: {afile} is a file, not a folder{FIX}"


def test_report_out_a_file_is_one_line(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("")
    result = invoke("report", "--results", str(tmp_path), "--out", str(afile))
    assert result.exit_code == 2
    assert result.output == f"error: --out {afile}: {afile} is a file, not a folder{FIX}"
    result = invoke("report", "--results", str(tmp_path), "--html", str(tmp_path))
    assert result.exit_code == 2 and "a folder, not a file; name the page" in result.output


def test_the_check_leaves_nothing_behind(tmp_path):
    target = tmp_path / "a" / "b"
    assert folder_problem(target) is None
    assert not (tmp_path / "a").exists()
    (tmp_path / "c").mkdir()
    assert folder_problem(tmp_path / "c") is None
    assert list((tmp_path / "c").iterdir()) == []
