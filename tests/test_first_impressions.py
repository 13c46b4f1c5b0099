"""What a newcomer meets first: set-up on the wrong Python or without the torch wheel, and a
dry run that refuses what the real run would refuse (each failed before its fix)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

ROOT = Path(__file__).resolve().parent.parent

needs_make = pytest.mark.skipif(shutil.which("make") is None, reason="no make on PATH")


def _make(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if not k.startswith("MAKE")}
    return subprocess.run(
        ["make", "-C", str(ROOT), "--no-print-directory", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        check=False,
    )


@needs_make
@pytest.mark.parametrize("target", ["run", "test", "install"])
def test_make_on_another_python_stops_at_once_naming_3_11(tmp_path, target):
    fake = tmp_path / "python3.12"  # answers as Python 3.12 would
    fake.write_text("#!/bin/sh\necho 3.12\n")
    fake.chmod(0o755)
    done = _make(target, f"PYTHON={fake}", f"VENV={tmp_path / 'venv'}", timeout=30)
    assert done.returncode != 0
    lines = [line for line in (done.stdout + done.stderr).splitlines() if line.strip()]
    assert len(lines) == 1, lines
    assert "Python 3.11" in lines[0] and "is Python 3.12" in lines[0]
    assert f"make {target} PYTHON=python3.11" in lines[0]
    assert not (tmp_path / "venv").exists()  # nothing was installed
    missing = _make(target, "PYTHON=no-such-python3", f"VENV={tmp_path / 'v2'}", timeout=30)
    assert "no-such-python3 is not found" in missing.stderr


@needs_make
def test_a_lock_that_does_not_install_names_the_readme_fix(tmp_path):
    """Where the lock's torch wheel cannot be found (played here by an index with nothing),
    make says how to take the CPU build from PyTorch's index."""
    done = _make(
        "install",
        f"VENV={tmp_path / 'venv'}",
        "PIP_INDEX=--no-index --find-links " + str(tmp_path / "nothing"),
        timeout=300,
    )
    assert done.returncode != 0
    assert 'PIP_INDEX="--extra-index-url https://download.pytorch.org/whl/cpu"' in done.stderr
    assert "torch==2.13.0+cpu" in done.stderr


def test_a_dry_run_refuses_what_the_real_run_refuses(tmp_path):
    """A suite whose plan changed since its store was written: the real run refuses it with
    exit 2, and so does the dry run, with the same line (it listed every trial 'to run')."""
    from robench.cli import app

    results = tmp_path / "results"
    shutil.copytree(ROOT / "results" / "reference" / "reduced-budget", results / "reduced-budget")
    text = (ROOT / "suites" / "reduced-budget.yaml").read_text()
    suite = tmp_path / "reduced-budget.yaml"
    suite.write_text(text.replace("seeds: [2, 4]", "seeds: [2, 4, 6]"))
    args = ["run", str(suite), "--results", str(results)]
    dry = CliRunner().invoke(app, [*args, "--dry-run"], env={"COLUMNS": "200"})
    real = CliRunner().invoke(app, [*args, "--workers", "1"], env={"COLUMNS": "200"})
    assert dry.exit_code == real.exit_code == 2, dry.output
    said = [line for line in dry.output.splitlines() if line.startswith("error:")]
    assert len(said) == 1 and "holds another plan" in said[0] and "--replace" in said[0]
    assert said[0] in real.output
    assert "to run" not in dry.output
    again = CliRunner().invoke(app, [*args, "--dry-run", "--replace"], env={"COLUMNS": "200"})
    assert again.exit_code == 0 and "to run" in again.output
