"""benchmarks/run_study.sh commits a study's store as it runs: every finished trial once, in
commits that stay, and only the newest mid-trial checkpoints, in one commit on top that the
next round replaces, unless another branch already holds it. Run on a throwaway repository
with a stand-in for `robench run` that writes a store over a few seconds."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from throwaway_git import commit_all, git

ROOT = Path(__file__).resolve().parent.parent

# `robench run SUITE --results STORE --workers N`, as the script calls it: trial t1 finishes
# early, t2 writes a new checkpoint every 0.4 s; FINISH=1 lets t2 finish (its checkpoint goes)
FAKE = """#!/usr/bin/env bash
store=$4/x
mkdir -p "$store/.checkpoints"
for i in 1 2 3 4 5 6 7 8; do
  head -c 4000 /dev/urandom > "$store/.checkpoints/t2.npz"
  if [ "$i" = 2 ]; then
    mkdir -p "$store/t1" && echo "$i" > "$store/t1/policy.npz" && touch "$store/t1/DONE"
  fi
  sleep 0.4
done
if [ -n "${FINISH:-}" ]; then
  mkdir -p "$store/t2" && echo done > "$store/t2/policy.npz" && touch "$store/t2/DONE"
  rm "$store/.checkpoints/t2.npz"
fi
"""

CKPT = "results/reference/x/.checkpoints/t2.npz"


@pytest.fixture()
def repo(tmp_path: Path) -> Path:
    repo = tmp_path / "repo"
    (repo / "benchmarks").mkdir(parents=True)
    shutil.copy(ROOT / "benchmarks" / "run_study.sh", repo / "benchmarks")
    (repo / "fake-robench").write_text(FAKE)
    (repo / "fake-robench").chmod(0o755)
    commit_all(repo, "study")
    return repo


def run_study(repo: Path, **env: str) -> subprocess.CompletedProcess:
    full = {**os.environ, "EVERY": "1", "ROBENCH": "./fake-robench", **env}
    return subprocess.run(["bash", "benchmarks/run_study.sh", "suites/x.yaml", "x"], cwd=repo,
                          env=full, capture_output=True, text=True, timeout=120)  # fmt: skip


def commits_touching(repo: Path, path: str) -> list[str]:
    return git(repo, "rev-list", "--all", "--", path).split()


def test_finished_trials_are_kept_and_only_the_newest_checkpoint_is_committed(repo):
    out = run_study(repo)
    assert out.returncode == 0, out.stderr
    subjects = git(repo, "log", "--format=%s").splitlines()
    assert subjects[0] == "x: the mid-trial checkpoints"  # the study stopped mid-trial
    assert "x reproduction: 1 trials done (committed as the run goes)" in subjects
    # every round rewrote the checkpoint, and one version of it is in the history: the newest
    assert len(commits_touching(repo, CKPT)) == 1
    committed = subprocess.run(["git", "show", f"HEAD:{CKPT}"], cwd=repo, check=True,
                               capture_output=True).stdout  # fmt: skip
    assert committed == (repo / CKPT).read_bytes()
    # the finished trial sits in a commit that is not the checkpoints' one, below it
    (kept,) = commits_touching(repo, "results/reference/x/t1/DONE")
    assert git(repo, "log", "-1", "--format=%s", kept).endswith("(committed as the run goes)")
    assert git(repo, "status", "--porcelain") == ""


def test_a_checkpoint_commit_another_branch_holds_is_not_replaced(repo):
    assert run_study(repo).returncode == 0
    held = git(repo, "rev-parse", "HEAD")
    git(repo, "branch", "main", held)  # as when the study branch was merged into main
    out = run_study(repo, FINISH="1")
    assert out.returncode == 0, out.stderr
    ancestors = git(repo, "rev-list", "HEAD").split()
    assert held in ancestors
    # t2 finished: its trial is committed and its checkpoint gone from the tree
    tree = git(repo, "ls-tree", "-r", "--name-only", "HEAD").splitlines()
    assert "results/reference/x/t2/DONE" in tree and CKPT not in tree
    assert git(repo, "status", "--porcelain") == ""


def test_a_finished_study_leaves_no_checkpoint_in_its_history(repo):
    out = run_study(repo, FINISH="1")
    assert out.returncode == 0, out.stderr
    assert commits_touching(repo, CKPT) == []  # each version was replaced, the last by none
    tree = git(repo, "ls-tree", "-r", "--name-only", "HEAD").splitlines()
    assert {"results/reference/x/t1/DONE", "results/reference/x/t2/DONE"} <= set(tree)


def test_it_runs_and_commits_in_the_checkout_study_root_names(repo, tmp_path):
    """The resume scripts run today's commit rule on a worktree at a study's fixed commit: the
    script elsewhere, the trials and commits in STUDY_ROOT."""
    elsewhere = tmp_path / "main" / "benchmarks"
    elsewhere.mkdir(parents=True)
    shutil.copy(ROOT / "benchmarks" / "run_study.sh", elsewhere)
    (repo / "benchmarks" / "run_study.sh").unlink()  # not the study's own copy
    git(repo, "commit", "-q", "-am", "no script of its own")
    full = {**os.environ, "EVERY": "1", "ROBENCH": "./fake-robench", "STUDY_ROOT": str(repo),
            "FINISH": "1"}  # fmt: skip
    cmd = ["bash", str(elsewhere / "run_study.sh"), "suites/x.yaml", "x"]
    out = subprocess.run(cmd, cwd=tmp_path, env=full, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    tree = git(repo, "ls-tree", "-r", "--name-only", "HEAD").splitlines()
    assert "results/reference/x/t2/DONE" in tree
