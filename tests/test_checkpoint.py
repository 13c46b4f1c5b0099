"""Mid-trial checkpoints: a trial interrupted at an iteration boundary and resumed ends
bit-identical to the same trial run straight through."""

import json
import os

import numpy as np
import pandas as pd
import pytest

import robench
from robench.budget import Budget
from robench.evaluate import evaluate, test_params
from robench.method import make_method
from robench.ppo import checkpoint
from robench.ppo.config import PPOConfig
from robench.ppo.trainer import train

CONFIGS = {
    "dr-u": {"episodes_per_round": 4},
    "dr-g": {"episodes_per_round": 4},
    "epopt": {"episodes_per_round": 8, "warmup_fraction": 0.2},
    "mrpo": {"episodes_per_round": 8},
    "db-uor": {"blocks": 4, "k": 1},
    "df-uor": {"n1": 4, "n2": 2, "k": 1},
}


def _without_wall(curve: pd.DataFrame) -> pd.DataFrame:
    return curve.drop(columns=["wall_s"])


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_resumed_trial_equals_the_uninterrupted_one(name):
    task = robench.make_task("hopper")
    cfg = PPOConfig(steps_per_iteration=300, num_envs=4, minibatch_size=64)
    budget = Budget("iterations", 5)
    straight = train(task, make_method(name, CONFIGS[name]), cfg, budget, seed=7)
    saved = []

    class Killed(Exception):
        pass

    def save_then_die(state):
        saved.append(checkpoint.dumps(state))
        if len(saved) == 2:
            raise Killed  # the trial is interrupted after its second checkpoint

    with pytest.raises(Killed):
        train(task, make_method(name, CONFIGS[name]), cfg, budget, seed=7, checkpoint=save_then_die)
    state = checkpoint.loads(saved[-1])
    resumed = train(task, make_method(name, CONFIGS[name]), cfg, budget, seed=7, resume=state)
    pd.testing.assert_frame_equal(_without_wall(resumed.curve), _without_wall(straight.curve))
    np.testing.assert_array_equal(resumed.policy.net.flat, straight.policy.net.flat)
    np.testing.assert_array_equal(resumed.policy.obs_rms.var, straight.policy.obs_rms.var)
    test = test_params(task, 4, seed=0)
    pd.testing.assert_frame_equal(
        evaluate(resumed.policy, task, test), evaluate(straight.policy, task, test)
    )


def test_a_foreign_or_corrupt_checkpoint_is_refused():
    state = {"meta": {"trial_id": "abc", "source_hash": "v1"}, "arrays": {}}
    with pytest.raises(checkpoint.CheckpointError, match="no flat"):
        checkpoint.loads(checkpoint.dumps(state))
    full = {
        "meta": {"trial_id": "abc", "source_hash": "v1"},
        "arrays": {"flat": np.zeros(3), "adam_m": np.zeros(3), "adam_v": np.zeros(3)},
    }
    data = checkpoint.dumps(full)
    assert checkpoint.loads(data, "abc", "v1")["meta"]["trial_id"] == "abc"
    with pytest.raises(checkpoint.CheckpointError, match="for trial abc, not xyz"):
        checkpoint.loads(data, "xyz", "v1")
    with pytest.raises(checkpoint.CheckpointError, match="other robench source"):
        checkpoint.loads(data, "abc", "v2")
    with pytest.raises(checkpoint.CheckpointError, match="not a robench checkpoint"):
        checkpoint.loads(data[: len(data) // 2])


def _older_dumps(state) -> bytes:
    """A checkpoint as the first format wrote it: uncompressed, the JSON a numpy string."""
    import io

    buf = io.BytesIO()
    meta = json.dumps({"format": checkpoint.FORMAT, **state["meta"]})
    np.savez(buf, meta=np.array(meta), **state["arrays"])
    return buf.getvalue()


def _a_state(rows: int) -> dict:
    rng = np.random.default_rng(0)
    curve = [{"iteration": i, "env_steps": 16_000 * i, "return_mean": float(rng.normal()),
              "entropy": float(rng.normal()), "kl": float(rng.random())}
             for i in range(rows)]  # fmt: skip
    flat = rng.normal(size=10_000)
    return {
        "meta": {"trial_id": "abc", "source_hash": "v1", "rows": curve},
        "arrays": {"flat": flat, "adam_m": flat / 7, "adam_v": flat**2},
    }


def test_an_older_checkpoint_loads_the_same_and_the_new_one_is_smaller():
    """The JSON as UTF-8 bytes in a deflated archive: the same state back, bit for bit, from
    either encoding, in a file of at most half the old size once the curve dominates."""
    state = _a_state(rows=2000)
    new, old = checkpoint.dumps(state), _older_dumps(state)
    a, b = checkpoint.loads(new, "abc", "v1"), checkpoint.loads(old, "abc", "v1")
    assert a["meta"] == b["meta"] and a["meta"]["rows"] == state["meta"]["rows"]
    for name, value in state["arrays"].items():
        assert a["arrays"][name].tobytes() == value.tobytes() == b["arrays"][name].tobytes()
    assert len(new) < len(old) / 2, (len(new), len(old))


def test_a_non_ascii_meta_round_trips():
    state = _a_state(rows=1)
    state["meta"]["note"] = "k = 21 · 10⁶ env steps"
    assert checkpoint.loads(checkpoint.dumps(state))["meta"]["note"] == "k = 21 · 10⁶ env steps"


SUITE = {
    "name": "ckpt",
    "tasks": ["hopper"],
    "methods": {"df-uor": {"k": [1], "n1": 4, "n2": 2}},
    "seeds": [2],
    "budget": {"env_steps": 12000},
    "ppo": {"defaults": {"steps_per_iteration": 400, "num_envs": 4}},
    "evaluation": {"test_size": 5, "grid_cells": 0},
}


def _run(suite_path, results, *extra):
    import sys

    cmd = [sys.executable, "-m", "robench.cli", "run", str(suite_path), "--results", str(results)]
    return [*cmd, "--workers", "1", *extra]


def _trial_files(results):
    (trial,) = [p for p in (results / "ckpt").iterdir() if p.is_dir() and p.name[0] != "."]
    return (trial / "eval.csv").read_text(), pd.read_csv(trial / "curve.csv").drop(
        columns=["wall_s"]
    )


def test_kill_9_mid_trial_then_rerun_resumes_and_ends_identical(tmp_path):
    import signal
    import subprocess
    import time

    import yaml

    path = tmp_path / "ckpt.yaml"
    path.write_text(yaml.safe_dump(SUITE))
    straight = tmp_path / "straight"
    subprocess.run(_run(path, straight, "--checkpoint-every", "0"), check=True, capture_output=True)
    killed = tmp_path / "killed"
    proc = subprocess.Popen(
        _run(path, killed, "--checkpoint-every", "0.01"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    ckpts = killed / "ckpt" / ".checkpoints"
    deadline = time.time() + 120
    while time.time() < deadline and not (ckpts.exists() and any(ckpts.glob("*.npz"))):
        time.sleep(0.05)
    time.sleep(0.3)  # an iteration or two in
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert any(ckpts.glob("*.npz")), "no checkpoint before the kill"
    rerun = subprocess.run(_run(path, killed), capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    assert "1 trained, 1 resumed from a checkpoint" in " ".join(rerun.stdout.split())
    assert not any(ckpts.glob("*.npz"))  # a finished trial drops its checkpoint
    (a_eval, a_curve), (b_eval, b_curve) = _trial_files(straight), _trial_files(killed)
    assert a_eval == b_eval
    pd.testing.assert_frame_equal(a_curve, b_curve)
    info = json.loads(next((killed / "ckpt").glob("*/trial.json")).read_text())
    assert info["resumed_from_iteration"] > 0


def test_a_corrupt_checkpoint_is_discarded_with_a_note_and_the_trial_restarts(tmp_path):
    import subprocess

    import yaml

    path = tmp_path / "ckpt.yaml"
    path.write_text(yaml.safe_dump(SUITE))
    straight = tmp_path / "straight"
    subprocess.run(_run(path, straight), check=True, capture_output=True)
    from robench.study.suite import load_suite

    tid = load_suite(path).trials[0].id
    ckpts = tmp_path / "bad" / "ckpt" / ".checkpoints"
    ckpts.mkdir(parents=True)
    (ckpts / f"{tid}.npz").write_bytes(b"PK\x03\x04 not really a zip")
    run = subprocess.run(_run(path, tmp_path / "bad"), capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "checkpoint discarded (not a robench checkpoint" in run.stderr
    assert "the trial started over" in run.stderr and "resumed" not in run.stdout
    assert _trial_files(straight)[0] == _trial_files(tmp_path / "bad")[0]
