"""What robench needs is what it declares, and the lock installs what the numbers were made with.

- Every third-party module the package imports belongs to a distribution that
  ``pyproject.toml`` declares (a dependency, or an extra for an import that is optional).
- The lock (``requirements/lock.txt``) pins every dependency exactly, with hashes, and pins
  the simulator, numpy and Gymnasium at the versions the current core version stands for
  (:data:`robench.environment.DECLARED`).
- A wheel of robench installed without extras into a fresh venv (the locked versions as
  constraints, so that the install is the one the numbers were made with) prints every
  command's ``--help`` and runs a tiny suite with its report, from a folder outside the
  repository.
"""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
import sys
from importlib.metadata import packages_distributions
from pathlib import Path

import pytest

try:
    import tomllib
except ImportError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")

ROOT = Path(__file__).resolve().parent.parent
LOCK = ROOT / "requirements" / "lock.txt"
PINS = ROOT / "requirements" / "pins.txt"


def _name(requirement: str) -> str:
    """The normalised distribution name of a requirement string."""
    match = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", requirement)
    assert match, requirement
    return re.sub(r"[-_.]+", "-", match.group(1)).lower()


def _declared() -> tuple[set[str], set[str]]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    required = {_name(r) for r in project["dependencies"]}
    optional = {_name(r) for reqs in project["optional-dependencies"].values() for r in reqs}
    return required, optional


def _locked() -> dict[str, str]:
    """``{name: version}`` of the lock's ``name==version`` lines."""
    out = {}
    for line in LOCK.read_text().splitlines():
        match = re.match(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==(\S+)", line)
        if match:
            out[_name(match.group(1))] = match.group(2)
    return out


def _top_level_imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module.split(".")[0])
    return out


def test_every_imported_module_is_declared():
    """A module of a distribution that pyproject.toml does not declare would install fine and
    fail at import in a user's environment (typer's own click, for example, is not click)."""
    required, optional = _declared()
    dists = packages_distributions()
    undeclared = []
    for folder in ("robench", "methods", "tasks"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            for module in _top_level_imports(path):
                if module in sys.stdlib_module_names or module == "robench":
                    continue
                names = {_name(d) for d in dists.get(module, [module])}
                if not names & (required | optional):
                    undeclared.append(f"{path.relative_to(ROOT)}: {module} ({', '.join(names)})")
    assert not undeclared, "imports of undeclared distributions: " + "; ".join(undeclared)


def test_the_lock_pins_every_dependency_with_hashes():
    text = LOCK.read_text()
    locked = _locked()
    required, optional = _declared()
    assert (required | optional) <= set(locked), sorted((required | optional) - set(locked))
    entries = re.split(r"\n(?=[A-Za-z0-9])", text.split("\n", 2)[-1].strip())
    unhashed = [e.split("\\")[0].strip() for e in entries if "--hash=sha256:" not in e]
    assert not unhashed, f"lock entries without hashes: {unhashed}"
    for name in ("mujoco", "mujoco-core", "numpy", "gymnasium", "scipy", "numba", "ray", "torch"):
        assert name in locked, f"the lock does not pin {name}"


def test_the_lock_pins_the_versions_the_core_version_stands_for():
    from robench.environment import DECLARED
    from robench.versions import CORE_VERSION

    locked = _locked()
    for name, version in DECLARED[CORE_VERSION].items():
        assert locked[name] == version, f"lock: {name} {locked[name]}, core: {version}"
    pins = {}
    for line in PINS.read_text().splitlines():
        if "==" in line and not line.startswith("#"):
            name, version = line.split("==")
            pins[_name(name)] = version.strip()
    assert {n: locked[n] for n in pins} == pins, "requirements/pins.txt and the lock disagree"


def test_the_installed_numeric_versions_are_the_locked_ones():
    """``make`` installs the lock; a venv that drifted from it fails here, in one line."""
    from robench import environment
    from robench.versions import CORE_VERSION

    diff = environment.differences(environment.DECLARED[CORE_VERSION])
    assert not diff, ", ".join(f"{n} {now} installed, locked {w}" for n, (w, now) in diff.items())


def _commands() -> list[str]:
    import typer.main

    from robench.cli import app

    group = typer.main.get_command(app)
    return sorted(group.commands)


def _constraints(tmp: Path) -> Path:
    """The lock as plain ``name==version`` constraints (pip takes no hashes there)."""
    path = tmp / "constraints.txt"
    path.write_text("".join(f"{n}=={v}\n" for n, v in _locked().items()))
    return path


@pytest.fixture(scope="module")
def bare_venv(tmp_path_factory) -> Path:
    """A fresh venv with a wheel of robench and its declared dependencies only (no extras)."""
    tmp = tmp_path_factory.mktemp("bare")
    wheels = tmp / "wheels"
    shutil.rmtree(ROOT / "build", ignore_errors=True)  # setuptools keeps removed modules there
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
         "-w", str(wheels), str(ROOT)],
        check=True, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    wheel = next(wheels.glob("robench-*.whl"))
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    done = subprocess.run(
        [str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", "--timeout", "60",
         "--retries", "3", "-c", str(_constraints(tmp)), str(wheel)],
        capture_output=True, text=True, timeout=1200,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    return venv


def _run(venv: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["COLUMNS"] = "100"
    return subprocess.run(
        [str(venv / "bin" / "robench"), *args],
        cwd=cwd, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip


@pytest.mark.timeout(1500)  # the install reaches the package index: room for a slow answer
def test_a_bare_install_prints_every_help_and_runs_a_tiny_suite(bare_venv, tmp_path):
    """No extras, no repository on the path: what a user who adds robench to their own
    environment gets."""
    out = tmp_path / "outside"
    out.mkdir()
    done = _run(bare_venv, "--help", cwd=out)
    assert done.returncode == 0 and "Usage" in done.stdout, done.stderr[-2000:]
    for command in _commands():
        done = _run(bare_venv, command, "--help", cwd=out)
        assert done.returncode == 0 and "Usage" in done.stdout, (command, done.stderr[-2000:])
    (out / "tiny.yaml").write_text(
        "name: tiny\n"
        "tasks: [inverted-pendulum]\n"
        "methods:\n  dr-g: {episodes_per_round: 4}\n  db-uor: {k: [1], blocks: 4}\n"
        "seeds: [2]\n"
        "budget: {env_steps: 600}\n"
        "evaluation: {test_size: 4, grid_cells: 2, grid_per_cell: 1}\n"
    )
    done = _run(bare_venv, "run", "tiny.yaml", "--results", "res", "--workers", "1", cwd=out)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    done = _run(bare_venv, "report", "--results", "res", "--suite", "tiny", "--out", "rep", cwd=out)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert (out / "rep" / "report.md").exists()
    import_check = subprocess.run(
        [str(bare_venv / "bin" / "python"), "-c", "import robench, sys; print(robench.__file__)"],
        cwd=out, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert str(ROOT) not in import_check.stdout, "the bare venv imported the checkout"
