"""A store you can trust: complete trials only, one writer, manifests that never shrink or mix,
declared versions, dead workers and a killed driver."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from robench.cli import app
from robench.report import ReportError, build_report
from robench.study.executors import LocalExecutor
from robench.study.runner import run_suite
from robench.study.store import StoreError, TrialStore, check_trial, load_trials
from robench.study.suite import build_suite

TINY = {
    "name": "tiny",
    "tasks": ["inverted-pendulum"],
    "methods": {"dr-g": {"episodes_per_round": 4}},
    "seeds": [2, 3, 4],
    "budget": {"env_steps": 400},
    "ppo": {"defaults": {"steps_per_iteration": 200}},
    "evaluation": {"test_size": 4, "grid_cells": 0},
}


class Spy:
    name = "spy"

    def __init__(self):
        self.asked = []

    def run(self, specs, progress=None, **kwargs):
        self.asked += specs
        from robench.study.executors import execute

        for s in specs:
            yield execute(s)


def _suite_file(tmp_path, data=TINY, name="tiny.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _cli(*args):
    return [sys.executable, "-m", "robench.cli", *args]


def test_a_trial_is_done_only_when_its_files_are_complete(tmp_path):
    suite = build_suite(TINY)
    run_suite(suite, tmp_path, LocalExecutor(1))
    store = TrialStore(tmp_path, "tiny")
    ids = [t.id for t in suite.trials]
    assert store.done_ids() == set(ids)
    a, b, c = (store.path(i) for i in ids)
    (a / "trial.json").write_text('{"spec": ')  # truncated
    (b / "eval.csv").unlink()
    lines = (c / "eval.csv").read_text().splitlines()
    (c / "eval.csv").write_text("\n".join(lines[:-1]) + "\n")  # a row short
    assert check_trial(a) == ("incomplete", "trial.json is missing or does not parse")
    assert check_trial(b)[0] == "incomplete" and "eval.csv" in check_trial(b)[1]
    assert check_trial(c) == ("incomplete", "eval.csv has 3 rows, expected 4")
    assert store.done_ids() == set()
    # report: no traceback, a note naming them; nothing finished, so a clear error
    with pytest.raises(ReportError, match="no finished trial"):
        build_report(tmp_path, "tiny")
    spy = Spy()
    summary = run_suite(suite, tmp_path, spy)
    assert len(spy.asked) == 3 and summary.retrained_incomplete == 3
    assert store.done_ids() == set(ids)
    # one corrupt among finished ones: reported with a note
    (a / "curve.csv").write_text("")
    report = build_report(tmp_path, "tiny")
    assert any("1 trial is incomplete or corrupt" in n for n in report.notes), report.notes


def test_only_never_shrinks_the_manifest_and_a_changed_plan_is_refused(tmp_path):
    suite = build_suite(TINY)
    from robench.study.suite import parse_only

    run_suite(suite, tmp_path, LocalExecutor(1), only=parse_only("seed=2"))
    manifest = json.loads((tmp_path / "tiny" / "suite.json").read_text())
    assert len(manifest["trials"]) == 3  # the whole plan, though one trial ran
    report = build_report(tmp_path, "tiny")
    assert (report.planned["status"] == "missing").sum() == 2
    changed = build_suite({**TINY, "budget": {"env_steps": 500}})
    refused = r"holds another plan of suite 'tiny' \(3 trials new, 3"
    with pytest.raises(StoreError, match=refused):
        run_suite(changed, tmp_path, LocalExecutor(1))
    run_suite(changed, tmp_path, LocalExecutor(1), only=parse_only("seed=3"), replace=True)
    report = build_report(tmp_path, "tiny")
    assert len(report.planned) == 3 and set(report.planned["status"]) == {"done", "missing"}
    assert any(
        "1 trial folder in" in n and "not in the suite's manifest" in n for n in report.notes
    )
    # the old trial is not in any cell
    assert report.table[report.table.metric == "E0"]["n"].sum() == 1


def test_report_never_pools_suites(tmp_path):
    run_suite(build_suite(TINY), tmp_path, LocalExecutor(1), only={"seed": ["2"]})
    run_suite(
        build_suite({**TINY, "name": "other"}), tmp_path, LocalExecutor(1), only={"seed": ["2"]}
    )
    result = CliRunner().invoke(app, ["report", "--results", str(tmp_path)])
    assert result.exit_code == 2
    assert "holds 2 suites (other, tiny); report one at a time with --suite" in result.output
    ok = CliRunner().invoke(app, ["report", "--results", str(tmp_path), "--suite", "tiny"])
    assert ok.exit_code == 0, ok.output
    bad = CliRunner().invoke(app, ["report", "--results", str(tmp_path), "--suite", "tiyn"])
    assert bad.exit_code == 2 and "did you mean 'tiny'" in bad.output


def test_stale_trials_are_warned_about_and_retrained_on_request(tmp_path):
    path = _suite_file(tmp_path, {**TINY, "seeds": [2, 3]})
    results = tmp_path / "r"
    runner = CliRunner()
    assert (
        runner.invoke(
            app, ["run", str(path), "--results", str(results), "--workers", "1"]
        ).exit_code
        == 0
    )
    info_path = next((results / "tiny").glob("*/trial.json"))
    info = json.loads(info_path.read_text())
    info["provenance"]["source_hash"] = "0123456789ab"  # other bytes: provenance only
    info_path.write_text(json.dumps(info))
    again = runner.invoke(app, ["run", str(path), "--results", str(results), "--workers", "1"])
    assert again.exit_code == 0 and "0 trained" in again.output and "warning" not in again.output
    info["versions"]["core"] = 7  # a core version this checkout does not have
    info_path.write_text(json.dumps(info))
    again = runner.invoke(app, ["run", str(path), "--results", str(results), "--workers", "1"])
    assert again.exit_code == 0 and "0 trained" in again.output
    assert "1 done trial ran under other or unknown declared versions" in " ".join(
        again.output.split()
    )
    report = build_report(results, "tiny")
    assert (
        "1 finished trial ran under other declared versions than this checkout's for its "
        "method and task (dr-g on inverted-pendulum: core v7, method v0, task v0, now core v0, "
        "method v0, task v0); `robench run --rerun-stale` retrains them."
    ) in report.notes, report.notes
    stale = runner.invoke(
        app, ["run", str(path), "--results", str(results), "--workers", "1", "--rerun-stale"]
    )
    assert stale.exit_code == 0 and "1 trained" in stale.output
    assert not any("declared versions" in n for n in build_report(results, "tiny").notes)


def test_a_fresh_store_of_methods_at_different_versions_is_not_stale(tmp_path):
    """DB-UOR is at method version 1, DR-G at 0: both current, so nothing is said (issue 37:
    the report said the trials "ran under 2 sets of declared versions")."""
    data = {**TINY, "methods": {**TINY["methods"], "db-uor": {"k": [1], "blocks": 4}}}
    suite = build_suite(data)
    run_suite(suite, tmp_path, LocalExecutor(1), only={"seed": ["2"]})
    recorded = set(load_trials(tmp_path, "tiny")["versions"])
    assert recorded == {"core v0, method v0, task v0", "core v0, method v1, task v0"}
    assert not any("declared versions" in n for n in build_report(tmp_path, "tiny").notes)


def test_second_run_of_a_suite_is_refused_and_readers_never_see_half_a_trial(tmp_path):
    path = _suite_file(tmp_path, {**TINY, "seeds": list(range(8)), "budget": {"env_steps": 800}})
    results = tmp_path / "r"
    first = subprocess.Popen(
        _cli("run", str(path), "--results", str(results), "--workers", "1"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.time() + 60
        while not (results / "tiny" / ".lock").exists() and time.time() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)
        t0 = time.time()
        second = subprocess.run(
            _cli("run", str(path), "--results", str(results)), capture_output=True, text=True
        )
        assert second.returncode == 2, second.stdout + second.stderr
        assert f"is being written by robench run (pid {first.pid})" in second.stderr
        refused_after = time.time() - t0
        assert refused_after < 15
        # a reader polling the store while the first run writes: every trial folder that says
        # DONE is complete, every time it looks
        looks, seen_done = 0, set()
        while first.poll() is None:
            for tdir in (results / "tiny").iterdir():
                if tdir.is_dir() and not tdir.name.startswith(".") and (tdir / "DONE").exists():
                    status = check_trial(tdir)
                    assert status == ("done", ""), (tdir, status)
                    seen_done.add(tdir.name)
                    looks += 1
        assert first.wait() == 0 and looks > 8 and len(seen_done) == 8
        print(f"race: second run refused in {refused_after:.1f} s; {looks} looks at done trials")
    finally:
        if first.poll() is None:
            first.kill()


def _children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    kids = []
    for c in out.split():
        cmdline = Path(f"/proc/{c}/cmdline").read_bytes().replace(b"\0", b" ")
        if b"resource_tracker" not in cmdline:
            kids.append(int(c))
    return kids


@pytest.mark.skipif(sys.platform != "linux", reason="uses /proc and pgrep")
def test_a_dead_worker_costs_one_trial_and_a_killed_driver_leaves_no_orphans(tmp_path):
    data = {**TINY, "seeds": [2, 3, 4, 5], "budget": {"env_steps": 3000}}
    path = _suite_file(tmp_path, data)
    results = tmp_path / "r"
    run = subprocess.Popen(  # --retries 0: no second chance, the trial stays failed
        _cli("run", str(path), "--results", str(results), "--workers", "2", "--retries", "0"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 60
    while len(_children(run.pid)) < 2 and time.time() < deadline:
        time.sleep(0.1)
    victim = _children(run.pid)[0]
    os.kill(victim, signal.SIGKILL)
    out, err = run.communicate(timeout=300)
    assert run.returncode == 1, out + err  # one failed trial, the rest finished
    assert "3 trained" in out and "1 failed" in out
    trials = load_trials(results, "tiny")
    failed = trials[trials.status == "failed"]
    assert len(failed) == 1 and (trials.status == "done").sum() == 3
    error = (Path(failed.iloc[0].path) / "error.txt").read_text()
    assert "killed by SIGKILL" in error
    summary_line = " ".join(out.split())
    print(f"dead worker: {summary_line[summary_line.index('suite tiny:') :]}")
    # kill -9 of the driver: its workers end by themselves within seconds
    fresh = _suite_file(tmp_path, {**data, "name": "orphans"}, "orphans.yaml")
    driver = subprocess.Popen(
        _cli("run", str(fresh), "--results", str(results), "--workers", "2"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 60
    while len(_children(driver.pid)) < 2 and time.time() < deadline:
        time.sleep(0.1)
    workers = _children(driver.pid)
    assert len(workers) == 2
    os.kill(driver.pid, signal.SIGKILL)
    driver.wait()
    t0 = time.time()
    while any(Path(f"/proc/{w}").exists() and _alive(w) for w in workers):
        assert time.time() - t0 < 10, "workers outlived the driver"
        time.sleep(0.1)
    print(f"driver kill: both workers gone {time.time() - t0:.1f} s after it")


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split()[2]
    except OSError:
        return False
    return state != "Z"


def _policy(tmp_path):
    import numpy as np

    from robench.ppo.config import PPOConfig
    from robench.ppo.policy import Policy

    pol = Policy.create(3, 2, -np.ones(2), np.ones(2), PPOConfig(), np.random.default_rng(0))
    pol.obs_rms.update(np.random.default_rng(1).normal(size=(10, 3)))
    pol.save(tmp_path / "good.npz")
    return pol


def _tampered(tmp_path, name, change):
    import numpy as np

    z = dict(np.load(tmp_path / "good.npz"))
    meta = json.loads(str(z["meta"]))
    change(meta, z)
    z["meta"] = np.array(json.dumps(meta))
    path = tmp_path / f"{name}.npz"
    np.savez(path, **z)
    return path


TAMPERED = {
    "huge_hidden": (lambda m, z: m["arch"].update(hidden_sizes=[10**6, 10**6]), "arch.hidden"),
    "deep": (lambda m, z: m["arch"].update(hidden_sizes=[4] * 50), "1 to 8 widths"),
    "string_arch": (lambda m, z: m.update(arch="big"), "arch is not a mapping"),
    "string_width": (lambda m, z: m["arch"].update(hidden_sizes=["64"]), "arch.hidden_sizes"),
    "activation": (lambda m, z: m["arch"].update(activation="gelu"), "arch.activation"),
    "short_flat": (lambda m, z: z.update(flat=z["flat"][:-1]), "flat must be"),
    "nan_flat": (lambda m, z: z["flat"].__setitem__(0, float("nan")), "flat must be"),
    "bounds": (lambda m, z: z.update(action_low=z["action_low"] + 5), "action_low exceeds"),
    "bound_shape": (lambda m, z: z.update(action_high=z["action_high"][:1]), "action_high"),
    "obs_clip": (lambda m, z: m.update(obs_clip="ten"), "obs_clip"),
    "var": (lambda m, z: z.update(obs_var=-z["obs_var"]), "obs_var has negative"),
    "format": (lambda m, z: m.update(format="other"), "is not a robench policy file"),
}


@pytest.mark.parametrize("name", sorted(TAMPERED))
def test_tampered_policy_files_are_one_line_and_exit_2(tmp_path, name):
    from robench.ppo.policy import Policy

    _policy(tmp_path)
    Policy.load(tmp_path / "good.npz")  # the untouched file loads
    change, message = TAMPERED[name]
    path = _tampered(tmp_path, name, change)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        Policy.load(path)
    assert time.perf_counter() - t0 < 1
    result = CliRunner().invoke(app, ["export", str(path), "--sb3", str(tmp_path / "x.zip")])
    assert result.exit_code == 2 and len(result.output.strip().splitlines()) == 1, result.output


def test_a_file_that_is_not_a_policy_is_one_line(tmp_path):
    (tmp_path / "junk.npz").write_bytes(b"not a zip at all")
    result = CliRunner().invoke(app, ["export", str(tmp_path / "junk.npz"), "--sb3", "x.zip"])
    assert result.exit_code == 2 and "not a robench policy file" in result.output
    assert "allow_pickle" not in result.output and "not an .npz archive" in result.output
    import numpy as np

    pickled = tmp_path / "pickled.npy"  # what numpy answers with its allow_pickle advice
    np.save(pickled, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    result = CliRunner().invoke(app, ["export", str(pickled), "--sb3", "x.zip"])
    assert result.exit_code == 2 and "allow_pickle" not in result.output, result.output


def test_source_hash_covers_what_computes_results_only():
    """The source hash (provenance, and the key of checkpoints) covers the core, every module
    of it, the methods and the tasks; a study, report or CLI change keeps every checkpoint."""
    from robench.trial import source_files

    names = {name for name, _ in source_files()}
    assert {"ppo/trainer.py", "stepping.py", "evaluate.py", "uor.py", "mujoco_batch.py"} <= names
    assert not {n for n in names if n.split("/")[0] in ("stats", "study", "report", "cli")}
    assert {"record.py", "testing.py", "folder.py", "spec.py"} <= names
    assert "aggregate.py" not in names  # the report's statistics void no checkpoint
