"""A throwaway git repository for the tests of the study scripts (run_study.sh, land_store.sh),
which commit as they go."""

import shutil
import subprocess
from pathlib import Path

import pytest


def git(repo: Path, *args: str) -> str:
    """``git ARGS`` in ``repo``; its output, stripped."""
    return subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True,
                          text=True).stdout.strip()  # fmt: skip


def commit_all(repo: Path, branch: str) -> None:
    """Make ``repo`` (a folder with files) a repository on ``branch`` with one commit of all."""
    if shutil.which("git") is None:
        pytest.fail("git is needed to test the study scripts")
    git(repo, "init", "-q", "-b", branch)
    git(repo, "config", "user.email", "t@example.invalid")
    git(repo, "config", "user.name", "t")
    git(repo, "add", "-A")
    git(repo, "commit", "-q", "-m", "start")
