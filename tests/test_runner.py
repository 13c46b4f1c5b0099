"""Running suites: resume, failure isolation, crash safety (SIGKILL) and executor parity."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from robench.method import Method
from robench.registry import methods
from robench.study.executors import LocalExecutor
from robench.study.runner import run_suite
from robench.study.store import load_eval, load_trials
from robench.study.suite import build_suite

TINY = {
    "name": "tiny",
    "tasks": ["inverted-pendulum"],
    "methods": {"dr-g": {"episodes_per_round": 4}, "db-uor": {"k": [1], "blocks": 4}},
    "seeds": [2, 3],
    "budget": {"env_steps": 600},
    "ppo": {"defaults": {"steps_per_iteration": 300}},
    "evaluation": {"test_size": 4, "grid_cells": 2, "grid_per_cell": 1},
}


class Spy:
    """An executor that must not be asked to run anything."""

    name = "spy"

    def run(self, specs, progress=None, **kwargs):
        raise AssertionError(f"asked to run {len(specs)} trials")


def test_run_then_rerun_trains_nothing(tmp_path):
    suite = build_suite(TINY)
    summary = run_suite(suite, tmp_path, LocalExecutor(1))
    assert (summary.done, summary.failed, summary.skipped) == (4, 0, 0)
    trials = load_trials(tmp_path, "tiny")
    assert (trials["status"] == "done").all() and len(trials) == 4
    for path in trials["path"]:
        for name in ("trial.json", "curve.csv", "eval.csv", "grid.csv", "policy.npz", "DONE"):
            assert (Path(path) / name).exists()
    t0 = time.perf_counter()
    again = run_suite(suite, tmp_path, Spy())
    assert again.skipped == 4 and again.done == 0
    assert time.perf_counter() - t0 < 5
    ev = load_eval(tmp_path, "tiny")
    assert len(ev) == 4 * 4 and set(ev["method"]) == {"dr-g", "db-uor"}


class Exploding(Method):
    """Raises in its plan."""

    def plan(self, rng, iteration):
        raise RuntimeError("boom in plan")


def test_a_failing_trial_is_stored_and_the_rest_finish(tmp_path):
    methods.register("exploding")(Exploding)
    try:
        data = {**TINY, "methods": {"exploding": {}, "dr-g": {"episodes_per_round": 4}}}
        summary = run_suite(build_suite(data), tmp_path, LocalExecutor(1))
    finally:
        methods.unregister("exploding")
    assert summary.done == 2 and summary.failed == 2
    trials = load_trials(tmp_path, "tiny")
    failed = trials[trials["status"] == "failed"]
    assert set(failed["method"]) == {"exploding"}
    for path in failed["path"]:
        assert "boom in plan" in (Path(path) / "error.txt").read_text()
        assert not (Path(path) / "DONE").exists()
    assert (trials[trials["method"] == "dr-g"]["status"] == "done").all()


def _write_suite(tmp_path, n_seeds):
    import yaml

    data = {
        **TINY,
        "seeds": list(range(n_seeds)),
        "methods": {"dr-g": {"episodes_per_round": 4}},
        "evaluation": {"test_size": 3, "grid_cells": 0},
    }
    path = tmp_path / "kill.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _check_store(root: Path) -> int:
    """Every trial folder is either complete with DONE, or has no DONE at all."""
    done = 0
    for tdir in (root / "tiny").iterdir():
        if not tdir.is_dir():
            continue
        if (tdir / "DONE").exists():
            done += 1
            for name in ("trial.json", "curve.csv", "eval.csv", "policy.npz"):
                assert (tdir / name).stat().st_size > 0, (tdir, name)
            pd.read_csv(tdir / "eval.csv")
    return done


def test_sigkill_mid_suite_loses_no_done_trial(tmp_path):
    suite = _write_suite(tmp_path, 6)
    results = tmp_path / "results"
    cmd = [
        sys.executable,
        "-m",
        "robench.cli",
        "run",
        str(suite),
        "--results",
        str(results),
        "--workers",
        "1",
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    deadline = time.time() + 120
    while time.time() < deadline:
        if results.exists() and len(list(results.glob("tiny/*/DONE"))) >= 2:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_at_kill = _check_store(results)
    assert 2 <= done_at_kill < 6, "the kill should land mid-suite"
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{6 - done_at_kill} trained, {done_at_kill} already done" in rerun.stdout
    assert _check_store(results) == 6


def test_local_and_ray_give_identical_results(tmp_path):
    ray = pytest.importorskip("ray")
    from robench.study.executors import RayExecutor

    suite = build_suite({**TINY, "seeds": [2]})
    run_suite(suite, tmp_path / "local", LocalExecutor(1))
    ray.init(address="local", num_cpus=2, log_to_driver=False, include_dashboard=False)
    try:
        run_suite(suite, tmp_path / "ray", RayExecutor(workers=2))
        # progress rows and checkpoints come back through Ray, and a Ray worker resumes
        spec = next(t for t in suite.trials if t.spec.method == "db-uor")
        rows, ckpts = [], []
        (straight,) = RayExecutor().run(
            [spec],
            progress=lambda tid, row: rows.append(row),
            on_checkpoint=lambda tid, data: ckpts.append(data),
            checkpoint_every_s=1e-9,
        )
        assert rows and ckpts and straight["status"] == "done"
        (resumed,) = RayExecutor().run([spec], resume={spec.id: ckpts[0]})
        assert resumed["info"]["resumed_from_iteration"] == 1
        assert resumed["eval_csv"] == straight["eval_csv"]
    finally:
        if ray.is_initialized():
            ray.shutdown()
    local, remote = load_trials(tmp_path / "local", "tiny"), load_trials(tmp_path / "ray", "tiny")
    assert sorted(local["trial_id"]) == sorted(remote["trial_id"]) and len(local) == 2
    for tid in local["trial_id"]:
        a = (tmp_path / "local" / "tiny" / tid / "eval.csv").read_text()
        b = (tmp_path / "ray" / "tiny" / tid / "eval.csv").read_text()
        assert a == b


def _session_processes(sid: int) -> list[int]:
    """The live processes of session ``sid`` (Linux /proc), zombies excluded."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            pids.append(int(stat.parent.name))
    return pids


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize(
    "sig, code, word", [("SIGINT", 130, "interrupted"), ("SIGTERM", 143, "terminated")]
)
def test_a_signal_stops_the_run_and_its_workers(tmp_path, sig, code, word):
    """Ctrl-C (SIGINT) and ``kill`` (SIGTERM) to the driver alone stop a run whose trials are
    in worker processes: it says so, exits 130 / 143, and leaves no worker computing."""
    import yaml

    data = {
        **TINY,
        "seeds": [0, 1],
        "methods": {"dr-g": {"episodes_per_round": 4}},
        "budget": {"env_steps": 10_000_000},  # far more than the test waits for
        "evaluation": {"test_size": 3, "grid_cells": 0},
    }
    suite = tmp_path / "long.yaml"
    suite.write_text(yaml.safe_dump(data))
    cmd = [sys.executable, "-m", "robench.cli", "run", str(suite), "--results", str(tmp_path)]
    proc = subprocess.Popen(
        [*cmd, "--workers", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        # a shell's background job may hand down an ignored SIGINT; Ctrl-C is not ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 120
    while time.time() < deadline and len(_session_processes(proc.pid)) < 3:
        time.sleep(0.1)  # the driver and its two workers
    assert len(_session_processes(proc.pid)) >= 3, "the workers never started"
    time.sleep(2.0)  # inside the trials
    os.kill(proc.pid, getattr(signal, sig))
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, (out, err)
    assert word in err and "rerun to resume" in err
    deadline = time.time() + 10  # workers also end themselves when the driver is gone
    while time.time() < deadline and _session_processes(proc.pid):
        time.sleep(0.1)
    assert _session_processes(proc.pid) == []
    assert not list(tmp_path.glob("tiny/*/DONE"))
