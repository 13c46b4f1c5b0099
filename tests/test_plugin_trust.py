"""A suite's plugins are code: announced before they run, checkable without running them,
pinnable, verified on every worker, and recorded (robench/plugins.py)."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from robench.cli import app
from robench.plugins import PluginError, ensure_loaded

CANARY = """
from pathlib import Path

Path({canary!r}).write_text("this plugin ran")

from robench.method import Method, SampledConfig
from robench.registry import methods


@methods.register("canary-{tag}")
class Canary(Method):
    Config = SampledConfig
"""


def _suite(tmp_path, tag: str, entry) -> tuple:
    plugin = tmp_path / f"canary_{tag}.py"
    canary = tmp_path / f"ran-{tag}"
    plugin.write_text(CANARY.format(tag=tag, canary=str(canary)))
    if entry == "pinned":
        entry = {"path": plugin.name, "sha256": hashlib.sha256(plugin.read_bytes()).hexdigest()}
    elif entry == "plain":
        entry = plugin.name
    suite = {
        "name": f"trust-{tag}",
        "plugins": [entry],
        "tasks": ["inverted-pendulum"],
        "methods": {f"canary-{tag}": {"episodes_per_round": 2}, "dr-g": {"episodes_per_round": 2}},
        "seeds": [2],
        "budget": {"env_steps": 400},
        "ppo": {"defaults": {"steps_per_iteration": 0, "num_envs": 2, "n_epochs": 1}},
        "evaluation": {"test_size": 2, "grid_cells": 0},
    }
    path = tmp_path / f"{tag}.yaml"
    path.write_text(json.dumps(suite))
    return path, plugin, canary


def _robench(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "robench.cli", *args], capture_output=True, text=True, timeout=300
    )


def test_a_plugin_is_announced_on_stderr_with_its_hash_before_it_runs(tmp_path):
    path, plugin, ran = _suite(tmp_path, "a", "plain")
    sha = hashlib.sha256(plugin.read_bytes()).hexdigest()
    result = _robench("check", str(path), "--no-trials")
    assert result.returncode == 0, result.stderr
    line = f"plugin canary_a.py (sha256 {sha[:12]}): Python code from the suite, runs now"
    assert line in result.stderr.splitlines() and line not in result.stdout
    assert ran.exists()


def test_check_without_plugins_runs_none_and_checks_the_rest(tmp_path):
    path, _, ran = _suite(tmp_path, "b", "plain")
    result = _robench("check", str(path), "--no-plugins", "--no-trials")
    assert result.returncode == 0, result.stderr
    assert not ran.exists()
    assert "method canary-b: provided by a plugin, not checked" in result.stdout
    assert "dr-g" in result.stdout  # the registered method is checked as ever
    assert "not run (--no-plugins)" in result.stderr
    # what it still refuses: a missing file, one outside the suite's folder, a directory,
    # and a mistake in the part it checks
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (outside / "x.yaml").write_text(path.read_text().replace("canary_b.py", "../canary_b.py"))
    (tmp_path / "dir.py").mkdir()
    for text, message in (
        (path.read_text().replace("canary_b.py", "gone.py"), "gone.py: no such file"),
        (path.read_text().replace("canary_b.py", "dir.py"), "dir.py: not a regular file"),
        (path.read_text().replace('"seeds": [2]', '"seeds": "x"'), "seeds"),
    ):
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        out = CliRunner().invoke(app, ["check", str(bad), "--no-plugins"])
        assert out.exit_code == 2 and message in out.output, out.output
    out = CliRunner().invoke(app, ["check", str(outside / "x.yaml"), "--no-plugins"])
    assert out.exit_code == 2 and "outside the suite's folder" in out.output
    assert not ran.exists()


def test_a_pinned_plugin_edited_after_check_is_refused_by_run_locally_and_on_ray(tmp_path):
    pytest.importorskip("ray")
    path, plugin, ran = _suite(tmp_path, "c", "pinned")
    ok = CliRunner().invoke(app, ["check", str(path), "--no-plugins"])
    assert ok.exit_code == 0, ok.output
    plugin.write_text(plugin.read_text() + "\nprint('something new')\n")
    for executor in ("local", "ray"):
        result = _robench(
            "run", str(path), "--results", str(tmp_path / "r"), "--executor", executor
        )
        assert result.returncode == 2, result.stdout + result.stderr
        assert "the file changed since it was pinned; it was not run" in result.stderr
        assert not ran.exists() and not (tmp_path / "r").exists()


def test_a_bad_pin_is_one_line(tmp_path):
    path, _, ran = _suite(tmp_path, "d", {"path": "canary_d.py", "sha256": "xyz"})
    result = CliRunner().invoke(app, ["check", str(path)])
    assert result.exit_code == 2 and "12 to 64 lowercase hex digits" in result.output
    assert not ran.exists()


def test_a_worker_runs_only_the_source_the_driver_hashed(tmp_path):
    canary = tmp_path / "ran-worker"
    source = f"from pathlib import Path\nPath({str(canary)!r}).write_text('ran')\n"
    sha = hashlib.sha256(source.encode()).hexdigest()
    with pytest.raises(PluginError, match="does not match its sha256"):
        ensure_loaded([{"name": "w.py", "sha256": sha, "source": source + "# edited\n"}])
    assert not canary.exists()


def test_a_worker_with_another_version_of_a_module_plugin_does_not_import_it(tmp_path, monkeypatch):
    canary = tmp_path / "ran-module"
    (tmp_path / "lab_plugin_x.py").write_text(
        f"from pathlib import Path\nPath({str(canary)!r}).write_text('ran')\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(PluginError, match="differs from the driver's"):
        ensure_loaded([{"name": "lab_plugin_x", "sha256": "0" * 64, "module": "lab_plugin_x"}])
    assert not canary.exists() and "lab_plugin_x" not in sys.modules


def test_trial_json_and_the_report_name_the_plugins(tmp_path):
    path, plugin, _ = _suite(tmp_path, "e", "pinned")
    sha = hashlib.sha256(plugin.read_bytes()).hexdigest()
    results = tmp_path / "r"
    run = _robench("run", str(path), "--results", str(results), "--only", "method=canary-e")
    assert run.returncode == 0, run.stdout + run.stderr
    (info,) = [json.loads(p.read_text()) for p in results.glob("trust-e/*/trial.json")]
    assert info["plugins"] == [{"path": "canary_e.py", "sha256": sha}]
    report = _robench("report", "--results", str(results), "--suite", "trust-e")
    assert report.returncode == 0, report.stderr
    assert f"with plugins canary_e.py (sha256 {sha[:12]})" in " ".join(report.stdout.split())


def test_trial_ids_are_the_same_whether_the_plugins_ran_or_not(tmp_path):
    from robench.study.suite import load_suite

    path, _, ran = _suite(tmp_path, "f", "pinned")
    unrun = load_suite(path, run_plugins=False)
    assert not ran.exists() and unrun.unchecked == {"methods": ["canary-f"]}
    loaded = load_suite(path)
    assert ran.exists() and loaded.unchecked == {}
    same = [t.id for t in loaded.trials if t.spec.method == "dr-g"]
    assert same == [t.id for t in unrun.trials]
