"""Golden outputs: every method on four tasks, a short deterministic trial each, digested.

A stored result belongs to the declared versions it ran under (:mod:`robench.versions`), not to
the bytes of the source. This test is what makes that safe: it trains every registered built-in
method on inverted pendulum, Hopper, Reacher and Ant for a few thousand env steps and compares the
SHA-256 of its curve (wall-clock column aside) and of its evaluation with the golden file of
the current versions, ``tests/golden/core-v<C>/<method>-v<M>.json`` (one entry per task id,
which carries the task version). A refactor, a docstring or a bit-identical speed-up leaves
every digest as it is; a change of numbers fails with one line that says what to bump.

The golden files record the simulator, numpy and Gymnasium versions they were made with and the
numeric platform (``environment``, :mod:`robench.environment`, :mod:`robench.numeric`); under
other installed versions, or on another numeric platform (an ARM machine, a CPU without AVX2,
a process whose kernels could not be pinned), the test fails first with one line naming both,
since the digests then say nothing about the code.

Regenerate after a deliberate bump (never to make a failing refactor pass):

    pytest tests/test_golden.py --write-golden

which writes the files of the current versions and leaves those of older versions in place.
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path

import pandas as pd
import pytest

from robench import environment, numeric
from robench.trial import EvalConfig, TrialSpec, run_trial
from robench.versions import CORE_VERSION

GOLDEN = Path(__file__).parent / "golden"
WALL_CLOCK = ("wall_s",)  # curve.csv columns that measure time, not numbers

TASKS = {  # task: env steps of its trial
    "inverted-pendulum": 1500,
    "hopper": 2500,
    "reacher": 2400,
    "ant": 2000,  # version 1: the batched physics without contact forces
}
METHODS = {  # method: small settings that still exercise its rule
    "dr-u": {"episodes_per_round": 6},
    "dr-g": {"episodes_per_round": 6},
    "epopt": {"episodes_per_round": 6, "epsilon": 0.5, "warmup_fraction": 0.3},
    "mrpo": {"episodes_per_round": 6},
    "db-uor": {"k": 1, "blocks": 4},
    "df-uor": {"k": 21, "n1": 3, "n2": 2},
}
PPO = {"steps_per_iteration": 0, "num_envs": 4, "minibatch_size": 64, "n_epochs": 2}
EVALUATION = {
    "test_size": 4,
    "grid_cells": 2,
    "grid_per_cell": 1,
    "test_sets": ("in-range", "out-of-range"),
}


def golden_spec(method: str, task: str) -> TrialSpec:
    return TrialSpec(
        method,
        task,
        seed=3,
        budget=TASKS[task],
        method_config=dict(METHODS[method]),
        ppo=dict(PPO),
        evaluation=EvalConfig(**EVALUATION),
    )


def _sha(frame: pd.DataFrame) -> str:
    buf = io.StringIO()
    frame.to_csv(buf, index=False)
    return hashlib.sha256(buf.getvalue().encode()).hexdigest()


def digest(spec: TrialSpec) -> dict:
    """What the golden file pins for one trial: its resolved spec, the SHA-256 of its curve
    without wall-clock columns and of its evaluation, and a few figures to read on a failure."""
    result = run_trial(spec)
    curve = result.curve.drop(columns=[c for c in WALL_CLOCK if c in result.curve])
    return {
        "trial_id": result.trial_id,
        "spec": result.info["spec"],
        "curve_sha256": _sha(curve),
        "eval_sha256": _sha(result.eval),
        "grid_sha256": None if result.grid is None else _sha(result.grid),
        "iterations": len(curve),
        "last_mean_return": float(curve["mean_return"].iloc[-1]),
        "test_mean_return": float(result.eval["return"].mean()),
    }


def golden_path(method: str) -> Path:
    from robench.method import make_method

    version = type(make_method(method, METHODS[method])).version
    return GOLDEN / f"core-v{CORE_VERSION}" / f"{method}-v{version}.json"


def _bump_hint(method: str) -> str:
    from robench.registry import methods

    cls = methods.get(method)
    return (
        f"bump CORE_VERSION in robench/versions.py if the shared computation changed, or "
        f"{cls.__name__}.version ({cls.__module__}) if only {method} did, then "
        "`pytest tests/test_golden.py --write-golden`; a refactor must change no number"
    )


@pytest.fixture(scope="module")
def write_golden(request) -> bool:
    return bool(request.config.getoption("--write-golden"))


def environment_failure(recorded: dict | None, current: dict | None = None) -> str | None:
    """The one line a golden test fails with when the installed simulator, numpy or Gymnasium
    is not the one its golden file was made with (None when they agree)."""
    if not isinstance(recorded, dict):
        return "the golden file records no environment: regenerate it under the locked versions"
    if environment.PLATFORM not in recorded:
        return "the golden file records no numeric platform: regenerate it on a pinned machine"
    diff = environment.differences(recorded, current)
    if not diff:
        return None
    if environment.PLATFORM in diff and len(diff) == 1:
        was, now = diff[environment.PLATFORM]
        return (
            f"numeric platform {now} here, golden files made on {was}: the digests compare "
            f"other CPU kernels, not the code; {environment.PLATFORM_FIX}"
        )
    changes = ", ".join(
        f"{name} {now} installed, golden files made with {was}"
        for name, (was, now) in diff.items()
        if name != environment.PLATFORM
    )
    return (
        f"{changes}: the digests compare other physics, not the code; {environment.FIX}. "
        "Moving them is a core version bump with new golden files (docs/reproducibility.md)"
    )


@pytest.mark.parametrize("method", list(METHODS))
def test_golden_outputs(method, write_golden):
    """Each task's digest equals the golden file of the current core and method versions."""
    path = golden_path(method)
    if not write_golden and path.exists():
        failure = environment_failure(json.loads(path.read_text()).get("environment"))
        if failure:
            pytest.fail(failure, pytrace=False)
    measured = {}
    for task in TASKS:
        spec = golden_spec(method, task)
        measured[spec.resolved["task"]] = digest(spec)
    if write_golden:
        path.parent.mkdir(parents=True, exist_ok=True)
        body = {
            "core_version": CORE_VERSION,
            "environment": {k: v for k, v in environment.here().items() if v},
            "numeric_platform": numeric.record(),
            "method": method,
            "trials": measured,
        }
        path.write_text(json.dumps(body, indent=1, sort_keys=True) + "\n")
        return
    assert path.exists(), f"no golden file {path}: {_bump_hint(method)}"
    golden = json.loads(path.read_text())["trials"]
    for task_id, got in measured.items():
        want = golden.get(task_id)
        assert want is not None, f"{path} has no entry for {task_id}: {_bump_hint(method)}"
        if got["spec"] != want["spec"]:
            changed = sorted(k for k in got["spec"] if got["spec"][k] != want["spec"].get(k))
            pytest.fail(
                f"{method} on {task_id}: the resolved spec changed ({', '.join(changed)}): "
                f"a default moved; {_bump_hint(method)}",
                pytrace=False,
            )
        differ = [
            name
            for name in ("curve_sha256", "eval_sha256", "grid_sha256")
            if got[name] != want[name]
        ]
        if differ:
            pytest.fail(
                f"{method} on {task_id}: the numbers changed ({', '.join(differ)}; last mean "
                f"return {got['last_mean_return']:.6g}, golden {want['last_mean_return']:.6g}): "
                f"{_bump_hint(method)}",
                pytrace=False,
            )
        assert got["trial_id"] == want["trial_id"], f"{method} on {task_id}: trial id changed"


def test_current_versions_have_golden_files():
    """A guard: every built-in method has a golden file for the current core and method
    versions (a bump without regenerated files fails here, not silently)."""
    missing = [str(golden_path(m).relative_to(GOLDEN.parent)) for m in METHODS]
    missing = [m for m in missing if not (GOLDEN.parent / m).exists()]
    assert not missing, f"no golden files for the current versions: {', '.join(missing)}"


def test_every_builtin_method_is_pinned():
    """A new built-in method gets golden outputs too."""
    from robench.registry import methods

    builtin = [n for n in methods.names() if methods.get(n).__module__.startswith("robench.")]
    assert sorted(builtin) == sorted(METHODS)


def test_golden_files_record_the_declared_environment():
    """Every golden file of the current core version was made under the versions that core
    version stands for (:data:`robench.environment.DECLARED`), which the lock installs."""
    declared = {
        **environment.DECLARED[CORE_VERSION],
        environment.PLATFORM: numeric.DECLARED[CORE_VERSION],
    }
    for path in sorted((GOLDEN / f"core-v{CORE_VERSION}").glob("*.json")):
        body = json.loads(path.read_text())
        if body.get("core_version") != CORE_VERSION or "numeric_platform" not in body:
            continue  # a file of a retired method version, kept as it was made
        assert body.get("environment") == declared, path.name
        assert body["numeric_platform"]["id"] == declared[environment.PLATFORM], path.name


def test_an_environment_mismatch_fails_first_in_one_line_naming_both_versions():
    here = "x86_64 numpy:X86_V3 openblas:Haswell"
    recorded = {"mujoco": "4.0.1", "numpy": "2.4.6", "gymnasium": "1.4.0", "platform": here}
    line = environment_failure(recorded, {**recorded, "mujoco": "4.1.0"})
    assert line is not None and "\n" not in line
    assert line.startswith("mujoco 4.1.0 installed, golden files made with 4.0.1")
    assert environment_failure(recorded, dict(recorded)) is None
    elsewhere = "aarch64 numpy:ASIMD openblas:NEOVERSEN1"
    line = environment_failure(recorded, {**recorded, "platform": elsewhere})
    assert line.startswith(f"numeric platform {elsewhere} here, golden files made on {here}")
    assert "\n" not in line
    unrecorded = {k: v for k, v in recorded.items() if k != "platform"}
    assert "records no numeric platform" in environment_failure(unrecorded, recorded)


@pytest.mark.parametrize("rule", ["weighted", "group"])
@pytest.mark.parametrize("method", ["dr-u", "dr-g", "epopt", "mrpo"])
def test_every_advantage_rule_keeps_equal_and_zero_one_weights_exact(method, rule):
    """DR's equal weights and EPOpt's and MRPO's 0/1 weights give the golden numbers under
    every advantage rule, bit for bit, so their stored trials hold whatever rule a suite
    picks (the rule enters the trial id, the numbers do not change)."""
    body = json.loads(golden_path(method).read_text())
    failure = environment_failure(body.get("environment"))
    if failure:
        pytest.fail(failure, pytrace=False)
    golden = body["trials"]
    for task in TASKS:
        spec = golden_spec(method, task)
        spec.ppo["advantage_norm"] = rule
        got = digest(spec)
        want = golden[got["spec"]["task"]]
        for name in ("curve_sha256", "eval_sha256", "grid_sha256"):
            assert got[name] == want[name], f"{method} on {task} under {rule}: {name} differs"
