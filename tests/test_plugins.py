"""Plugins: the guide's code blocks run, a suite's plugins reach every worker (local pool and
Ray), a broken or clashing plugin is one clear error, and a changed plugin is a new trial."""

import re
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from robench.cli import app
from robench.study.suite import SuiteError, load_suite

ROOT = Path(__file__).resolve().parent.parent
GUIDE = ROOT / "docs" / "plugins.md"


def guide_files() -> dict[str, str]:
    """Every fenced block of docs/plugins.md whose first line is ``# file: NAME``."""
    blocks = re.findall(r"```(?:python|yaml)\n(.*?)```", GUIDE.read_text(), re.S)
    out = {}
    for block in blocks:
        first, _, rest = block.partition("\n")
        if first.startswith("# file: "):
            out[first.removeprefix("# file: ").strip()] = rest
    return out


@pytest.fixture
def guide(tmp_path):
    files = guide_files()
    assert {"worst_half.py", "gravity_hopper.py", "plugins-demo.yaml", "test_my_plugins.py"} <= set(
        files
    )
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    return tmp_path


def _robench(*args, cwd=None):
    cmd = [sys.executable, "-m", "robench.cli", *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, timeout=600)


def test_the_guide_runs_from_a_suite_locally_and_on_ray(guide):
    suite = guide / "plugins-demo.yaml"
    listed = _robench("list", "--suite", suite)
    assert listed.returncode == 0, listed.stderr
    assert "worst-half" in listed.stdout and "gravity-hopper-v0" in listed.stdout
    assert _robench("check", suite, "--no-trials").returncode == 0
    run = _robench("run", suite, "--results", guide / "r", "--workers", "2")
    assert run.returncode == 0, run.stderr
    assert "4 trained" in run.stdout  # plugin method on a built-in task, built-in on plugin task
    pytest.importorskip("ray")
    ray_run = _robench(
        "run", suite, "--results", guide / "ray", "--executor", "ray", "--workers", "2"
    )
    assert ray_run.returncode == 0, ray_run.stderr
    assert "4 trained" in ray_run.stdout
    for trial in (guide / "r" / "plugins-demo").glob("*/eval.csv"):
        assert (
            trial.read_text()
            == (guide / "ray" / "plugins-demo" / trial.parent.name / "eval.csv").read_text()
        )
    report = _robench(
        "report", "--results", guide / "r", "--suite", "plugins-demo", "--format", "md"
    )
    assert report.returncode == 0, report.stderr
    assert "Worst half" in report.stdout  # the plugin's label, as DR-G is dr-g's


def test_the_guides_contract_tests_pass(guide):
    sys.path.insert(0, str(guide))
    try:
        import gravity_hopper  # noqa: F401 - registers the task
        import worst_half  # noqa: F401 - registers the method
        from test_my_plugins import (
            test_gravity_hopper_keeps_the_contract,
            test_worst_half_keeps_the_contract,
        )

        test_worst_half_keeps_the_contract()
        test_gravity_hopper_keeps_the_contract()
        import robench

        task = robench.make_task("gravity-hopper")
        env = task.make_unwrapped()
        env.reset(seed=0, options={"params": {"gravity": 12.0}})
        assert env.unwrapped.model.opt.gravity[2] == -12.0  # the physics, by magnitude
        env.reset(seed=0)
        assert env.unwrapped.model.opt.gravity[2] == pytest.approx(-9.81)
    finally:
        sys.path.remove(str(guide))
        from robench.registry import methods, tasks

        methods.unregister("worst-half")
        tasks.unregister("gravity-hopper")


def test_the_guides_contract_test_file_runs_as_written(guide):
    """Followed literally, the kit's example once failed with "unknown method 'worst-half'":
    it never imported the plugin (issue 37)."""
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_my_plugins.py"],
        capture_output=True,
        text=True,
        cwd=guide,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "3 passed" in result.stdout


def test_the_guides_custom_setting_is_read_and_checked(guide):
    import numpy as np

    sys.path.insert(0, str(guide))
    sys.modules.pop("worst_half", None)  # another test may have imported (and unregistered) it
    try:
        import worst_half

        from robench.method import make_method

        method = make_method("worst-half", {"keep": 0.25})
        episodes = [type("E", (), {"ret": float(r)})() for r in range(8)]
        assert list(method.weigh(episodes, 0)) == [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        assert np.quantile(np.arange(8.0), 0.25) == 1.75  # returns 0 and 1 are at or below
        assert worst_half.WorstHalf.label == "Worst half"
    finally:
        sys.path.remove(str(guide))
        sys.modules.pop("worst_half", None)
        from robench.registry import methods

        methods.unregister("worst-half")
    suite = guide / "plugins-demo.yaml"
    suite.write_text(suite.read_text().replace("keep: 0.5", "keep: 1.5"))
    result = _robench("check", suite)  # a process of its own: it loads the plugin itself
    assert result.returncode == 2
    assert result.stderr.endswith(
        "plugins-demo.yaml: methods.worst-half.keep: must be in (0, 1], got 1.5\n"
    ), result.stderr


def test_a_broken_plugin_is_one_error_naming_the_file(tmp_path):
    (tmp_path / "broken.py").write_text("import numpy\nraise RuntimeError('oops')\n")
    (tmp_path / "clash.py").write_text(
        "from robench.registry import methods\nfrom robench.method import Method\n"
        "methods.register('dr-u')(type('X', (Method,), {}))\n"
    )
    base = "name: p\ntasks: [hopper]\nmethods: {dr-g: {}}\nseeds: [2]\nbudget: {env_steps: 10}\n"
    for plugin, message in (
        ("broken.py", "plugins[0]: broken.py: cannot load the plugin (RuntimeError: oops)"),
        ("clash.py", "method 'dr-u' is already registered"),
        ("missing.py", "plugins[0]: missing.py: no such file"),
        ("no_such_module", "module 'no_such_module': not found on this Python's path"),
    ):
        path = tmp_path / f"{plugin}.yaml"
        path.write_text(base + f"plugins: [{plugin}]\n")
        result = CliRunner().invoke(app, ["check", str(path)])
        assert result.exit_code == 2, result.output
        # one error line, after the line that announced the plugin if it came to run
        lines = result.output.strip().splitlines()
        assert message in lines[-1] and not any(" runs now" not in ln for ln in lines[:-1])
        assert len(lines) == (2 if plugin in ("broken.py", "clash.py") else 1)


def test_a_changed_plugin_is_a_new_trial(tmp_path):
    src = tmp_path / "m.py"
    code = (
        "from robench.method import Method, SampledConfig\n"
        "from robench.registry import methods\n"
        "@methods.register('mine-{v}')\nclass Mine(Method):\n    Config = SampledConfig\n"
    )
    suite = tmp_path / "s.yaml"
    ids = []
    for v in ("a", "b"):
        src.write_text(code.format(v="x") + f"# version {v}\n")
        suite.write_text(
            "name: p\nplugins: [m.py]\ntasks: [hopper]\nmethods: {mine-x: {}}\nseeds: [2]\n"
            "budget: {env_steps: 10}\n"
        )
        from robench.registry import methods

        methods.unregister("mine-x")  # a new process in real use; here the same one
        try:
            ids.append(load_suite(suite).trials[0].id)
        except SuiteError as exc:  # pragma: no cover - explains a failure
            raise AssertionError(str(exc)) from None
    methods.unregister("mine-x")
    assert ids[0] != ids[1]


def test_the_example_package_is_installed_and_keeps_the_contract():
    from robench.registry import methods
    from robench.testing import check_method

    assert "worst-half-pkg" in methods.names(), "pip install -e examples/robench-worst-half"
    check_method("worst-half-pkg", "hopper")
