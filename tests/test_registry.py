"""Registries, the public API, `robench list` and the promise that import is light."""

import subprocess
import sys

import pytest
from typer.testing import CliRunner

import robench
from robench.cli import app
from robench.registry import Registry, UnknownNameError, tasks

SIX = ["ant", "half-cheetah", "hopper", "humanoid", "reacher", "walker2d"]
VERSION = {"ant": 1}  # a task at another version than 0 (Ant v1: no contact forces)


def task_id(name: str) -> str:
    return f"{name}-v{VERSION.get(name, 0)}"


def test_six_tasks_are_registered_by_entry_point():
    assert set(SIX) <= set(tasks.names())
    for name in SIX:
        t = robench.make_task(name)
        assert t.name == name and t.id == task_id(name)
        for attr in ("space", "uniform", "dist", "version", "make_env"):
            assert hasattr(t, attr)


def test_unknown_name_suggests_the_closest():
    with pytest.raises(UnknownNameError, match="did you mean 'hopper'"):
        robench.make_task("hoper")
    with pytest.raises(UnknownNameError) as exc:
        robench.make_task("zzz")
    assert "robench list" in str(exc.value)


def test_decorator_registers_uninstalled_code():
    reg = Registry("widget", "robench.no-such-group")

    @reg.register("my-widget")
    class Widget:
        """A widget."""

    assert reg.names() == ["my-widget"] and reg.get("my-widget") is Widget
    with pytest.raises(ValueError, match="already registered"):
        reg.register("my-widget")(Widget)
    reg.unregister("my-widget")
    assert "my-widget" not in reg


def test_decorated_task_is_made_by_make_task():
    hop = robench.make_task("hopper")
    tasks.register("test-hopper")(hop)
    try:
        assert robench.make_task("test-hopper") is hop
    finally:
        tasks.unregister("test-hopper")


def test_import_is_light():
    code = (
        "import sys, robench; "
        "heavy = [m for m in ('torch', 'mujoco', 'scipy', 'robench.tasks.mujoco', 'pandas') "
        "if m in sys.modules]; print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_cli_list_shows_every_task_with_ranges():
    result = CliRunner().invoke(app, ["list", "tasks"], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    for name in SIX:
        assert task_id(name) in result.output
    assert "N(1000, 83.3²)" in result.output and "[0.5, 1.1]" in result.output
    assert "N(0.115, 0.005²)" in result.output  # the Reacher erratum, fixed


def test_cli_list_reads_at_80_columns_and_as_json():
    import json

    result = CliRunner().invoke(app, ["list"])  # CliRunner: not a terminal, 80 columns
    assert result.exit_code == 0
    lines = result.output.splitlines()
    assert max(map(len, lines)) <= 80
    for name in [*SIX, "inverted-pendulum"]:  # every name whole on one line, greppable
        assert any(line.split()[:1] == [task_id(name)] for line in lines), name
    for method in ("dr-u", "dr-g", "epopt", "mrpo", "db-uor", "df-uor"):
        assert any(line.split()[:1] == [method] for line in lines), method
        assert any(line.startswith(f"{method}: ") for line in lines), method
    data = json.loads(CliRunner().invoke(app, ["list", "--format", "json"]).output)
    hopper = next(t for t in data["tasks"] if t["name"] == "hopper")
    assert hopper["parameters"][0] == {
        "name": "density",
        "label": "density [kg/m³]",
        "low": 750.0,
        "high": 1250.0,
        "uniform": "U[750, 1250]",
        "dist": "N(1000, 83.3²) on [750, 1250]",
    }
    epopt = next(m for m in data["methods"] if m["name"] == "epopt")
    assert epopt["settings"]["warmup_fraction"] == 0.3 and epopt["trains_on"] == "uniform"


def test_cli_help_and_bad_choice():
    runner = CliRunner()
    assert runner.invoke(app, ["--help"]).exit_code == 0
    assert runner.invoke(app, ["list", "widgets"]).exit_code == 2
