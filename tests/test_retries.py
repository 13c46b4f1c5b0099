"""Retries: a trial whose worker is lost runs again from its last checkpoint and ends as a
straight run would; a trial whose own code raises is stored as failed at once."""

from __future__ import annotations

import json
import os
import signal
import textwrap

import pandas as pd

from robench.study.executors import LocalExecutor
from robench.study.runner import RunEvents, run_suite
from robench.study.suite import build_suite, load_suite

SUITE = {
    "name": "retry",
    "tasks": ["hopper"],
    "methods": {"dr-g": {"episodes_per_round": 4}},
    "seeds": [2, 3],
    "budget": {"iterations": 8},
    "ppo": {"defaults": {"steps_per_iteration": 0, "num_envs": 4, "n_epochs": 2}},
    "evaluation": {"test_size": 3, "grid_cells": 0, "curve": {"every": 0.25, "size": 2}},
}
EVERY_ITERATION = 1e-9  # seconds between checkpoints: one at every iteration boundary


class KillOnce(RunEvents):
    """SIGKILLs the worker of ``victim`` once it has reported ``at`` iterations and the driver
    has stored a checkpoint of it (``checkpoints``: the store's folder of them). Killed on the
    iteration count alone, a loaded machine sometimes lost the worker before its first
    checkpoint reached the driver, and the retry then started over."""

    def __init__(self, executor: LocalExecutor, victim: str, at: int, checkpoints) -> None:
        self.executor, self.victim, self.at, self.killed = executor, victim, at, False
        self.checkpoint = checkpoints / f"{victim}.npz"

    def trial_progress(self, trial_id, row) -> None:
        if trial_id != self.victim or self.killed or row["iteration"] + 1 < self.at:
            return
        if self.checkpoint.exists():
            os.kill(self.executor._running[trial_id].proc.pid, signal.SIGKILL)
            self.killed = True


def _files(folder):
    curve = pd.read_csv(folder / "curve.csv").drop(columns="wall_s")
    return curve, pd.read_csv(folder / "eval.csv"), pd.read_csv(folder / "validation.csv")


def test_a_lost_worker_is_retried_from_its_checkpoint_and_ends_as_a_straight_run(tmp_path):
    suite = build_suite(SUITE)
    straight = run_suite(suite, tmp_path / "straight", LocalExecutor(workers=1))
    assert straight.done == 2
    victim = suite.trials[0].id
    executor = LocalExecutor(workers=2)
    events = KillOnce(executor, victim, at=4, checkpoints=tmp_path / "r" / "retry" / ".checkpoints")
    summary = run_suite(suite, tmp_path / "r", executor, events, checkpoint_every_s=EVERY_ITERATION)
    assert events.killed
    assert (summary.done, summary.failed, summary.retried, summary.retries_resumed) == (2, 0, 1, 1)
    info = json.loads((tmp_path / "r" / "retry" / victim / "trial.json").read_text())
    assert info["attempts"] == 2
    (lost,) = info["lost_attempts"]
    assert "killed by SIGKILL" in lost["reason"]
    assert lost["reached_iteration"] >= 4 and 1 <= lost["resumed_from_iteration"] <= 8
    assert info["resumed_from_iteration"] == lost["resumed_from_iteration"]
    for t in suite.trials:
        tid = t.id
        for got, want in zip(
            _files(tmp_path / "r" / "retry" / tid), _files(tmp_path / "straight" / "retry" / tid)
        ):
            pd.testing.assert_frame_equal(got, want)
    other = json.loads((tmp_path / "r" / "retry" / suite.trials[1].id / "trial.json").read_text())
    assert other["attempts"] == 1 and "lost_attempts" not in other


def test_without_retries_a_lost_trial_is_stored_as_failed(tmp_path):
    suite = build_suite({**SUITE, "seeds": [2]})
    executor = LocalExecutor(workers=2)
    victim = suite.trials[0].id
    summary = run_suite(
        suite,
        tmp_path,
        executor,
        KillOnce(executor, victim, at=2, checkpoints=tmp_path / "retry" / ".checkpoints"),
        checkpoint_every_s=EVERY_ITERATION,
        retries=0,
    )
    assert (summary.done, summary.failed, summary.retried) == (0, 1, 0)
    info = json.loads((tmp_path / "retry" / victim / "trial.json").read_text())
    assert info["attempts"] == 1 and "killed by SIGKILL" in info["lost_attempts"][0]["reason"]


def test_a_trial_whose_own_code_raises_is_not_retried(tmp_path):
    (tmp_path / "boom.py").write_text(
        textwrap.dedent(
            """
            from robench.method import Method, SampledConfig
            from robench.registry import methods


            @methods.register("boom")
            class Boom(Method):
                Config = SampledConfig

                def weigh(self, episodes, iteration):
                    raise ValueError("boom: a bug in the method")
            """
        )
    )
    text = json.dumps({**SUITE, "methods": {"boom": {}}, "plugins": ["boom.py"], "seeds": [2]})
    (tmp_path / "s.yaml").write_text(text)
    suite = load_suite(tmp_path / "s.yaml")
    summary = run_suite(suite, tmp_path / "r", LocalExecutor(workers=2), retries=3)
    assert (summary.done, summary.failed, summary.retried) == (0, 1, 0)
    folder = tmp_path / "r" / "retry" / suite.trials[0].id
    assert json.loads((folder / "trial.json").read_text())["attempts"] == 1
    assert "boom: a bug in the method" in (folder / "error.txt").read_text()


def _tear(writer) -> None:
    """A worker killed in the middle of a message: one whole message, then a header that
    promises a megabyte and half of it."""
    import struct

    writer.send(("progress", ("t", {"iteration": 0})))
    writer._send(struct.pack("!i", 1 << 20) + b"x" * (1 << 19))
    os._exit(9)


def test_a_worker_killed_mid_message_ends_its_own_pipe_only():
    """The torn message reads as the end of that worker's pipe, neither a hang nor an error,
    and the worker's trial is reported lost with its exit code."""
    import multiprocessing as mp

    from robench.study.executors import _Worker

    ctx = mp.get_context("spawn")
    reader, writer = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_tear, args=(writer,))
    proc.start()
    writer.close()
    worker = _Worker(proc, reader, build_suite({**SUITE, "seeds": [2]}).trials[0].to_dict())
    assert worker.receive() == ("progress", ("t", {"iteration": 0}))
    assert worker.receive() is None
    payload = worker.finish()
    assert payload["status"] == "failed" and payload["lost"]
    assert "exited with code 9" in payload["error"]
