"""A Ray cluster of a head and two worker nodes on this machine (``ray.cluster_utils.Cluster``,
one CPU each), a suite of six trials with a checkpoint at every iteration, and one worker node
killed while its trial runs: the suite finishes, the lost trial resumes from its checkpoint on
the other node, and every eval.csv and curve.csv (wall clock aside) equals a local straight
run's. Slow (a minute or two): run with ``pytest -m slow tests/test_cluster_slow.py -s``."""

from __future__ import annotations

import json
import time

import pandas as pd
import pytest

ray = pytest.importorskip("ray", reason="the ray extra: pip install 'robench[ray]'")

from robench.study.executors import LocalExecutor, RayExecutor  # noqa: E402
from robench.study.runner import RunEvents, run_suite  # noqa: E402
from robench.study.suite import build_suite  # noqa: E402

pytestmark = pytest.mark.slow

SUITE = {
    "name": "cluster",
    "tasks": ["hopper"],
    "methods": {"dr-g": {"episodes_per_round": 4}, "db-uor": {"k": [1], "blocks": 4}},
    "seeds": [2, 3, 4],
    "budget": {"iterations": 12},
    "ppo": {"defaults": {"steps_per_iteration": 0, "num_envs": 4, "n_epochs": 2}},
    "evaluation": {"test_size": 3, "grid_cells": 0},
}


class KillANode(RunEvents):
    """Removes one worker node while both nodes run a trial in mid-course: two unfinished
    trials have each run between ``at`` and ``last`` iterations. With one CPU a node, those two
    are the trials on the two nodes, so the victim, whichever it is, has sent checkpoints and
    is not about to finish."""

    def __init__(self, cluster, node, at: int, last: int) -> None:
        self.cluster, self.node, self.at, self.last = cluster, node, at, last
        self.reached: dict[str, int] = {}
        self.killed_at: float | None = None

    def trial_progress(self, trial_id, row) -> None:
        self.reached[trial_id] = row["iteration"] + 1
        mid = [n for n in self.reached.values() if self.at <= n <= self.last]
        if self.killed_at is None and len(self.reached) == 2 and len(mid) == 2:
            self.cluster.remove_node(self.node, allow_graceful=False)
            self.killed_at = time.time()

    def finished(self, trial_id, status) -> None:
        self.reached.pop(trial_id, None)


def _files(folder):
    return (
        pd.read_csv(folder / "curve.csv").drop(columns="wall_s"),
        pd.read_csv(folder / "eval.csv"),
    )


def test_losing_a_node_costs_only_the_iterations_since_its_checkpoint(tmp_path):
    from ray.cluster_utils import Cluster

    # 30 iterations: progress reaches the driver once a second, so a trial must stay in
    # mid-course for a few seconds for the kill to see both nodes busy there
    suite = build_suite({**SUITE, "budget": {"iterations": 30}})
    straight = run_suite(suite, tmp_path / "local", LocalExecutor(workers=2))
    assert straight.done == 6
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 0})
    nodes = [cluster.add_node(num_cpus=1) for _ in range(2)]
    cluster.wait_for_nodes()
    ray.init(address=cluster.address, log_to_driver=False)
    try:
        events = KillANode(cluster, nodes[0], at=3, last=22)
        t0 = time.time()
        summary = run_suite(
            suite, tmp_path / "ray", RayExecutor(), events, checkpoint_every_s=1e-9, retries=2
        )
        seconds = time.time() - t0
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert events.killed_at is not None
    assert (summary.done, summary.failed) == (6, 0)
    lost = {}
    for t in suite.trials:
        tid = t.id
        info = json.loads((tmp_path / "ray" / "cluster" / tid / "trial.json").read_text())
        if info["attempts"] > 1:
            (attempt,) = info["lost_attempts"]
            lost[tid] = attempt
            print(
                f"{tid}: lost at iteration {attempt['reached_iteration']} "
                f"({attempt['reason'][:70]}), resumed from {attempt['resumed_from_iteration']}"
            )
    print(f"cluster run: {summary.done} trials, {summary.retried} retried, {seconds:.0f} s")
    assert summary.retried == len(lost) >= 1 and summary.retries_resumed >= 1
    for attempt in lost.values():
        # a checkpoint at every iteration: a retry loses at most the iterations whose
        # checkpoints were still on their way to the driver when the node died
        if attempt["reached_iteration"]:
            assert attempt["resumed_from_iteration"] >= attempt["reached_iteration"] - 2
    for t in suite.trials:
        tid = t.id
        for got, want in zip(
            _files(tmp_path / "ray" / "cluster" / tid), _files(tmp_path / "local" / "cluster" / tid)
        ):
            pd.testing.assert_frame_equal(got, want)


def test_after_the_driver_dies_a_rerun_resumes_on_the_cluster(tmp_path):
    """The driver is the single point of failure: ``robench run`` against the cluster is
    SIGKILLed once checkpoints have reached its disk; the cluster drops its tasks, and the
    same command again skips the finished trials, resumes the others from their checkpoints
    and ends as a local straight run."""
    import os
    import signal
    import subprocess
    import sys

    from ray.cluster_utils import Cluster

    spec = {**SUITE, "name": "driver", "seeds": [2, 3], "budget": {"iterations": 16}}
    suite = build_suite(spec)
    straight = run_suite(suite, tmp_path / "local", LocalExecutor(workers=2))
    assert straight.done == 4
    (tmp_path / "s.yaml").write_text(json.dumps(spec))
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 0})
    for _ in range(2):
        cluster.add_node(num_cpus=1)
    cluster.wait_for_nodes()
    robench = [sys.executable, "-m", "robench.cli", "run", str(tmp_path / "s.yaml")]
    args = ["--results", str(tmp_path / "r"), "--executor", "ray", "--address", cluster.address]
    args += ["--checkpoint-every", "0.001"]  # a checkpoint at every iteration
    store = tmp_path / "r" / "driver"
    try:
        log = (tmp_path / "driver.log").open("w")
        driver = subprocess.Popen([*robench, *args], stdout=log, stderr=subprocess.STDOUT)
        deadline = time.time() + 120
        while time.time() < deadline and not (
            list(store.glob("*/DONE")) and list(store.glob(".checkpoints/*"))
        ):
            if driver.poll() is not None:
                raise AssertionError((tmp_path / "driver.log").read_text())
            time.sleep(0.2)
        os.kill(driver.pid, signal.SIGKILL)
        driver.wait()
        left = sorted(p.name for p in store.glob(".checkpoints/*"))
        done_before = len(list(store.glob("*/DONE")))
        print(f"driver killed: {done_before} trials done, checkpoints {left}")
        assert done_before >= 1 and left
        rerun = subprocess.run([*robench, *args], capture_output=True, text=True, timeout=300)
    finally:
        cluster.shutdown()
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    summary = " ".join(rerun.stdout.split())
    print(summary[-300:])
    assert "resumed from a checkpoint" in summary
    for t in suite.trials:
        tid = t.id
        info = json.loads((store / tid / "trial.json").read_text())
        if info.get("resumed_from_iteration"):
            print(f"{tid}: resumed from iteration {info['resumed_from_iteration']}")
        for got, want in zip(_files(store / tid), _files(tmp_path / "local" / "driver" / tid)):
            pd.testing.assert_frame_equal(got, want)


def test_a_run_on_a_cluster_with_token_authentication_equals_a_local_run(tmp_path, monkeypatch):
    """Issue 39: a head and one worker node started with ``RAY_AUTH_MODE=token`` and a token
    (in a file ``RAY_AUTH_TOKEN_PATH`` names, as docs/cluster.md shows), and ``robench run
    --address`` as its own process with the same token: it joins without a warning, and both
    trials end as a local run's. Every Ray process is ended by its PID afterwards."""
    import os
    import secrets
    import subprocess
    import sys

    from ray.cluster_utils import Cluster
    from ray_processes import descendants, end

    spec = {**SUITE, "name": "token", "seeds": [2], "budget": {"iterations": 6}}
    suite = build_suite(spec)
    assert len(suite.trials) == 2
    straight = run_suite(suite, tmp_path / "local", LocalExecutor(workers=2))
    assert straight.done == 2
    (tmp_path / "s.yaml").write_text(json.dumps(spec))
    token = tmp_path / "auth_token"
    token.write_text(secrets.token_hex(32))
    token.chmod(0o600)
    monkeypatch.setenv("RAY_AUTH_MODE", "token")  # the nodes started below inherit both
    monkeypatch.setenv("RAY_AUTH_TOKEN_PATH", str(token))
    monkeypatch.delenv("RAY_AUTH_TOKEN", raising=False)
    home = tmp_path / "home"  # no ~/.ray/auth_token: the driver has the file above only
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "RAY_AUTH_TOKEN"}
    env["HOME"] = str(home)
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 0})
    pids: dict[int, str] = {}
    try:
        cluster.add_node(num_cpus=2)
        cluster.wait_for_nodes()
        robench = [sys.executable, "-m", "robench.cli", "run", str(tmp_path / "s.yaml")]
        args = ["--results", str(tmp_path / "r"), "--executor", "ray"]
        args += ["--address", cluster.address]
        t0 = time.time()
        run = subprocess.run(
            [*robench, *args], capture_output=True, text=True, env=env, timeout=600
        )
        seconds = time.time() - t0
        pids |= descendants(os.getpid())
    finally:
        pids |= descendants(os.getpid())
        cluster.shutdown()
        end(pids)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "without token authentication" not in run.stderr, run.stderr
    print(f"authenticated run: {' '.join(run.stdout.split())[-160:]} ({seconds:.0f} s)")
    assert "2 trained" in run.stdout
    for t in suite.trials:
        tid = t.id
        for got, want in zip(
            _files(tmp_path / "r" / "token" / tid), _files(tmp_path / "local" / "token" / tid)
        ):
            pd.testing.assert_frame_equal(got, want)
        assert (tmp_path / "r" / "token" / tid / "eval.csv").read_text() == (
            tmp_path / "local" / "token" / tid / "eval.csv"
        ).read_text()
