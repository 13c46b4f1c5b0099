"""benchmarks/land_store.sh lands a study's store by copying its finished trials and its
checkpoints, keeping what this checkout's trials carry beyond the worktree's (evaluations),
in one commit; on a throwaway repository."""

import shutil
import subprocess
from pathlib import Path

import pytest
from throwaway_git import commit_all, git

ROOT = Path(__file__).resolve().parent.parent
STORE = "results/reference/x"


def trial(store: Path, name: str, done: bool, policy: str = "p") -> None:
    (store / name).mkdir(parents=True)
    (store / name / "policy.npz").write_text(policy)
    if done:
        (store / name / "DONE").touch()


@pytest.fixture()
def repos(tmp_path: Path) -> tuple[Path, Path]:
    main, study = tmp_path / "main", tmp_path / "study"
    (main / "benchmarks").mkdir(parents=True)
    shutil.copy(ROOT / "benchmarks" / "land_store.sh", main / "benchmarks")
    ours = main / STORE
    trial(ours, "a", done=True, policy="ours")
    (ours / "a" / "evaluations").mkdir()
    (ours / "a" / "evaluations" / "e.json").write_text("{}")
    trial(ours, "b", done=False)  # unfinished here, finished in the worktree
    (ours / ".checkpoints").mkdir()
    (ours / ".checkpoints" / "b.npz").write_text("old")
    (ours / "suite.json").write_text("{}")
    theirs = study / STORE
    trial(theirs, "a", done=True, policy="theirs")
    trial(theirs, "b", done=True, policy="finished")
    trial(theirs, "c", done=True)
    trial(theirs, "d", done=False)
    (theirs / ".checkpoints").mkdir()
    (theirs / ".checkpoints" / "d.npz").write_text("new")
    (theirs / "suite.json").write_text('{"trials": {}}')
    (theirs / "optuna.db").write_text("db")
    commit_all(main, "main")
    return main, study


def land(main: Path, study: Path) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "benchmarks/land_store.sh", str(study), STORE], cwd=main,
                          capture_output=True, text=True, timeout=60)  # fmt: skip


def test_it_copies_finished_trials_and_the_checkpoints_and_keeps_ours(repos):
    main, study = repos
    out = land(main, study)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"landed 2 trials (3 done) in {STORE}"
    store = main / STORE
    assert (store / "a" / "policy.npz").read_text() == "ours"  # finished here: left as it is
    assert (store / "a" / "evaluations" / "e.json").exists()
    assert (store / "b" / "policy.npz").read_text() == "finished"
    assert (store / "b" / "DONE").exists()
    assert (store / "c" / "DONE").exists()
    assert not (store / "d").exists()  # unfinished there: only its checkpoint travels
    assert sorted(p.name for p in (store / ".checkpoints").iterdir()) == ["d.npz"]
    assert (store / "suite.json").read_text() == '{"trials": {}}'
    assert (store / "optuna.db").read_text() == "db"
    assert git(main, "status", "--porcelain") == ""
    assert git(main, "log", "-1", "--format=%s") == (
        "x: 2 finished trials landed from the study's worktree (3 done)"
    )
    again = land(main, study)
    assert again.returncode == 0
    assert again.stdout.startswith("nothing to land")
    assert git(main, "rev-list", "--count", "HEAD") == "2"


def test_a_missing_store_is_refused_in_one_line(repos, tmp_path):
    main, _ = repos
    out = land(main, tmp_path / "nowhere")
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "no store at" in out.stderr
