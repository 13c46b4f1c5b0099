"""The numeric platform (robench/numeric.py): the pin that gives every x86-64-v3 CPU the same
bits, its record, and the one-line notes when a store or a golden file was made on another.

The emulation test plays other machines on this one: the same tiny trial in fresh processes
with ``OPENBLAS_CORETYPE`` unset, ``Haswell`` and ``Sandybridge``, and with numpy's AVX2
dispatch turned off, gives the same curve and evaluation to the bit. Before the pin the
Sandybridge kernel and numpy's baseline loops each gave other digests.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from robench import environment, numeric

ROOT = Path(__file__).resolve().parent.parent

V3 = {"avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "movbe", "xsave"}
V2 = {"cx16", "lahf_lm", "popcnt", "sse4_1", "sse4_2", "ssse3"}
V4 = {"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"}


def test_cpu_level_from_flags_by_hand(monkeypatch):
    monkeypatch.setattr(numeric._platform, "machine", lambda: "x86_64")
    assert numeric.cpu_level(set()) == "x86-64-v1"
    assert numeric.cpu_level(V2) == "x86-64-v2"
    assert numeric.cpu_level(V2 | V3) == "x86-64-v3"
    assert numeric.cpu_level(V2 | V3 | V4) == "x86-64-v4"
    assert numeric.cpu_level(V2 | V3 - {"fma"}) == "x86-64-v2"  # AVX2 without FMA
    assert numeric.cpu_level(V2 | V4) == "x86-64-v2"  # a level needs the ones below
    monkeypatch.setattr(numeric._platform, "machine", lambda: "aarch64")
    assert numeric.cpu_level(V2 | V3) == "aarch64"


def test_the_pin_applies_from_x86_64_v3_up_and_nowhere_else():
    for level in ("x86-64-v3", "x86-64-v4"):
        env = numeric.pin_environment(level)
        assert env["OPENBLAS_CORETYPE"] == "Haswell"
        assert set(env["NPY_DISABLE_CPU_FEATURES"].split()) == set(numeric.NUMPY_WIDER)
        assert env["NPY_ENABLE_CPU_FEATURES"] is None  # cleared: it would override the pin
    for level in ("x86-64-v2", "x86-64-v1", "aarch64", "arm64", "x86_64"):
        assert numeric.pin_environment(level) == {}


def test_this_process_is_pinned_and_records_what_computes():
    rec = numeric.record()
    assert rec["id"] == numeric.platform_id()
    assert rec["id"].split()[0] == "x86_64" or rec["cpu"] not in ("x86-64-v3", "x86-64-v4")
    if rec["cpu"] in ("x86-64-v3", "x86-64-v4"):
        assert rec["pinned"], "conftest imports robench before numpy: the pin must hold"
        assert rec["blas"]["core"] == "Haswell"
        assert rec["numpy_dispatch"] == ["X86_V3"]
        assert rec["id"] == numeric.DECLARED[0]
    assert "pinned" in numeric.describe(rec) and rec["cpu"] in numeric.describe(rec)


def test_a_trial_records_its_numeric_platform():
    from robench.trial import provenance

    prov = provenance()
    assert prov["numeric_platform"] == numeric.record()
    assert environment.coordinates(prov)["platform"] == numeric.platform_id()


# --- other machines played on this one --------------------------------------------------------

TINY = r"""
import sys
sys.path.insert(0, sys.argv[1])
import hashlib, io, json
import robench
from robench import numeric
from robench.trial import EvalConfig, TrialSpec, run_trial

spec = TrialSpec(
    "dr-u", "hopper", seed=3, budget=2500,
    method_config={"episodes_per_round": 6},
    ppo={"steps_per_iteration": 0, "num_envs": 4, "minibatch_size": 64, "n_epochs": 2},
    evaluation=EvalConfig(test_size=4, grid_cells=2, grid_per_cell=1, test_sets=("in-range",)),
)
result = run_trial(spec)

def sha(frame):
    buf = io.StringIO()
    frame.to_csv(buf, index=False)
    return hashlib.sha256(buf.getvalue().encode()).hexdigest()

curve = result.curve.drop(columns=["wall_s"])
print(json.dumps({"curve": sha(curve), "eval": sha(result.eval),
                  "platform": getattr(numeric, "platform_id", lambda: None)()}))
"""

MACHINES = {  # what the environment asks for: each a machine (or a setting) of its own
    "default": {},
    "Haswell": {"OPENBLAS_CORETYPE": "Haswell"},
    "Sandybridge": {"OPENBLAS_CORETYPE": "Sandybridge"},
    "numpy baseline": {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"},
}


def _fresh(script: str, extra: dict[str, str]) -> subprocess.CompletedProcess:
    """``script`` in a fresh Python whose environment has none of the pin's variables but
    ``extra`` (another machine, or another setting, played on this one)."""
    env = {k: v for k, v in os.environ.items() if k not in numeric.PIN_VARIABLES}
    env.update(extra)
    return subprocess.run(
        [sys.executable, "-c", script, str(ROOT)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def _run_tiny(extra: dict[str, str]) -> dict:
    out = _fresh(TINY, extra)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(
    numeric.cpu_level() not in ("x86-64-v3", "x86-64-v4"),
    reason="the guarantee covers x86-64-v3 and up; this CPU is another numeric platform",
)
def test_other_blas_kernels_and_numpy_dispatch_give_the_same_bits():
    """A tiny trial's curve and evaluation digests are the same whatever OpenBLAS kernel or
    numpy dispatch the environment asks for: the pin overrides both before numpy loads."""
    got = {name: _run_tiny(extra) for name, extra in MACHINES.items()}
    base = got["default"]
    differ = [
        name for name, d in got.items() if (d["curve"], d["eval"]) != (base["curve"], base["eval"])
    ]
    assert not differ, f"other bits under {differ}: {json.dumps(got, indent=1)}"
    assert {d["platform"] for d in got.values()} == {numeric.DECLARED[0]}


def test_numpy_before_robench_warns_once_and_records_the_truth():
    script = (
        "import sys, warnings; warnings.simplefilter('always'); sys.path.insert(0, sys.argv[1]);"
        "import numpy, robench; from robench import numeric; print(numeric.platform_id());"
        "print(numeric.record()['pinned'])"
    )
    out = _fresh(script, {"OPENBLAS_CORETYPE": "Sandybridge"})
    assert out.returncode == 0, out.stderr
    plat, pinned = out.stdout.strip().splitlines()
    if numeric.cpu_level() in ("x86-64-v3", "x86-64-v4"):
        assert out.stderr.count("numpy was imported before robench") == 1
        assert plat.endswith("openblas:Sandybridge") and pinned == "False"


def test_the_pin_can_be_turned_off():
    script = (
        "import sys; sys.path.insert(0, sys.argv[1]); import os, robench;"
        "print(os.environ.get('OPENBLAS_CORETYPE'))"
    )
    out = _fresh(script, {"ROBENCH_NUMERIC_PIN": "0"})
    assert out.stdout.strip() == "None"


# --- the notes -------------------------------------------------------------------------------

LOCKED = {"mujoco": "4.0.1", "numpy": "2.4.6", "gymnasium": "1.4.0"}
HERE = "x86_64 numpy:X86_V3 openblas:Haswell"
ELSEWHERE = "aarch64 numpy:ASIMD openblas:NEOVERSEN1"


def _prov(plat: str | None) -> dict:
    prov: dict = {"versions": {"robench": "0.1.0", **LOCKED}}
    if plat is not None:
        prov["numeric_platform"] = {"id": plat, "pinned": False}
    return prov


def test_the_mismatch_line_names_another_platform_and_unrecorded_ones():
    now = {**LOCKED, "platform": HERE}
    assert environment.mismatch_line([_prov(HERE), _prov(HERE)], now) is None
    line = environment.mismatch_line([_prov(HERE), _prov(ELSEWHERE), _prov(None)], now)
    assert (
        "1 of 3 finished trials ran under numeric platform " + ELSEWHERE + f" (here {HERE})" in line
    )
    assert "1 of 3 finished trials recorded no numeric platform" in line
    assert "stay done" in line and "\n" not in line
    assert environment.differences({**LOCKED, "platform": ELSEWHERE}, now) == {
        "platform": (ELSEWHERE, HERE)
    }


def test_the_mixed_line_counts_platforms_as_sets_of_their_own():
    line = environment.mixed_line([_prov(HERE), _prov(HERE), _prov(ELSEWHERE)])
    assert "2 sets" in line and f"numeric platform {HERE}: 2" in line
    assert f"numeric platform {ELSEWHERE}: 1" in line
    assert environment.mixed_line([_prov(HERE), _prov(HERE)]) is None
