"""The numeric platform: which CPU kernels compute a trial's arithmetic, pinned and recorded.

The PPO core's products are float32 ``x @ W`` (OpenBLAS's sgemm, whose summation order
follows the kernel OpenBLAS picks for the CPU, or the one ``OPENBLAS_CORETYPE`` names), and its
``tanh``, ``exp`` and ``log`` are numpy's SIMD loops, dispatched at import to the widest
instruction set the CPU has (AVX2 on x86-64-v3, AVX-512 on x86-64-v4). Training is chaotic, so
one last bit of difference is another policy a few updates later: without a pin, the same
trial gives other numbers on an AVX-512 machine than on an AVX2 one, and on the same machine
under another ``OPENBLAS_CORETYPE``.

**The pin.** On any x86-64 CPU with AVX2 and FMA (x86-64-v3), :func:`pin` sets, before numpy
is loaded, ``OPENBLAS_CORETYPE=Haswell`` (OpenBLAS's AVX2 kernels, which every such CPU runs)
and ``NPY_DISABLE_CPU_FEATURES`` to numpy's AVX-512 dispatch targets, so that numpy's loops
take their AVX2 path. Every such machine then runs the same instructions on the same data:
the same bits, with or without AVX-512, whatever the environment asked for. ``import robench``
pins (the CLI, local workers and their spawned children inherit the environment); a Ray
cluster's workers get the same variables through the job's runtime environment. Where numpy
was imported before robench, the pin comes too late: robench says so in one warning and
records the platform the process really has. ``ROBENCH_NUMERIC_PIN=0`` turns the pin off.

A machine outside the guarantee (ARM, an x86 CPU without AVX2) is another numeric platform:
robench runs there unpinned, and :func:`platform_id` names what it computes with, so a store
or a golden file made there is told apart from one made here.

Why a pin and not a core of our own (a compiled pass with a fixed summation order and its
own ``tanh``): the pin changes no arithmetic on an AVX2 machine (the kernels it names are the
ones such a machine picks), costs nothing there, and covers every numpy call robench makes,
the evaluation and the physics' observations included; docs/reproducibility.md says more.

Nothing here imports numpy at import time: :func:`pin` must run before it.
"""

from __future__ import annotations

import os
import platform as _platform
import sys
import warnings
from functools import cache
from typing import Any

__all__ = [
    "DECLARED",
    "PIN_VARIABLES",
    "describe",
    "pin",
    "pin_environment",
    "pinned",
    "platform_id",
    "record",
]

BLAS_CORE = "Haswell"
"""The OpenBLAS kernel family every x86-64-v3 CPU runs (AVX2 and FMA)."""

NUMPY_WIDER = ("X86_V4", "AVX512_ICL", "AVX512_SPR")
"""numpy's dispatch targets above x86-64-v3 (all AVX-512) since numpy 2.4, turned off by the
pin (a name numpy does not dispatch to would only be an ImportWarning, hidden by default)."""

NUMPY_WIDER_BEFORE_2_4 = (
    "AVX512F",
    "AVX512CD",
    "AVX512_KNL",
    "AVX512_KNM",
    "AVX512_SKX",
    "AVX512_CLX",
    "AVX512_CNL",
    "AVX512_ICL",
    "AVX512_SPR",
)
"""The same targets under their names before numpy 2.4 (outside the lock)."""

PIN_VARIABLES = ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES", "NPY_ENABLE_CPU_FEATURES")
"""The environment variables the pin sets or clears."""

DECLARED: dict[int, str] = {0: "x86_64 numpy:X86_V3 openblas:Haswell"}
"""Per core version: the numeric platform (:func:`platform_id`) its golden files are made on,
the one every pinned x86-64-v3 machine has."""

_OFF = ("0", "off", "false", "no")
_state: dict[str, Any] = {"pinned": False, "late": False, "before": {}}


def _cpu_flags() -> set[str] | None:
    """The CPU's feature flags from ``/proc/cpuinfo`` (Linux), or None where unreadable."""
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.partition(":")[2].split())
    except OSError:
        pass
    return None


def cpu_level(flags: set[str] | None = None) -> str:
    """``x86-64-v4``/``v3``/``v2``/``v1`` from the CPU's flags, or the machine's name
    (``aarch64``) elsewhere; ``x86_64`` when the flags cannot be read."""
    machine = _platform.machine().lower()
    if machine not in ("x86_64", "amd64"):
        return machine or "unknown"
    flags = _cpu_flags() if flags is None else flags
    if flags is None:
        return "x86_64"
    v2 = {"cx16", "lahf_lm", "popcnt", "sse4_1", "sse4_2", "ssse3"}
    v3 = {"avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "movbe", "xsave"}
    v4 = {"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"}
    level = "x86-64-v1"
    for name, need in (("x86-64-v2", v2), ("x86-64-v3", v3), ("x86-64-v4", v4)):
        if not need <= flags:
            break
        level = name
    return level


def pin_environment(level: str | None = None) -> dict[str, str | None]:
    """The variables the pin sets on a CPU of ``level`` (None: this one's): ``{name: value}``,
    a None value to remove; empty where the CPU is outside the guarantee (below x86-64-v3,
    or not x86)."""
    level = cpu_level() if level is None else level
    if level not in ("x86-64-v3", "x86-64-v4"):
        return {}
    return {
        "OPENBLAS_CORETYPE": BLAS_CORE,
        "NPY_DISABLE_CPU_FEATURES": " ".join(_numpy_wider()),
        "NPY_ENABLE_CPU_FEATURES": None,
    }


def _numpy_wider() -> tuple[str, ...]:
    """:data:`NUMPY_WIDER` under the names of the installed numpy (read without importing it)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        major, minor = (int(x) for x in version("numpy").split(".")[:2])
    except (PackageNotFoundError, ValueError):
        return NUMPY_WIDER
    return NUMPY_WIDER if (major, minor) >= (2, 4) else NUMPY_WIDER_BEFORE_2_4


def pin() -> bool:
    """Pin the kernels in this process's environment before numpy loads (``import robench``
    calls it). True when the pin is in effect; False where it is turned off, does not apply
    (another platform) or came after numpy (then one warning says so)."""
    if _state["pinned"] or _state["late"]:
        return bool(_state["pinned"])
    if os.environ.get("ROBENCH_NUMERIC_PIN", "").strip().lower() in _OFF:
        return False
    wanted = pin_environment()
    if not wanted:
        return False
    already = all(os.environ.get(k) == v for k, v in wanted.items())
    if "numpy" in sys.modules and not already:
        _state["late"] = True
        warnings.warn(
            "numpy was imported before robench, so robench could not pin its numeric kernels: "
            "numbers computed in this process may differ in round-off from other machines'. "
            "Import robench first, or set OPENBLAS_CORETYPE=Haswell and "
            f"NPY_DISABLE_CPU_FEATURES='{' '.join(_numpy_wider())}' before Python starts "
            "(docs/reproducibility.md)",
            RuntimeWarning,
            stacklevel=3,
        )
        return False
    _state["before"] = {k: os.environ.get(k) for k in wanted}
    for name, value in wanted.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value
    _state["pinned"] = True
    return True


def pinned() -> bool:
    """Whether this process's kernels were pinned by :func:`pin` (or by the same variables
    set before it started)."""
    if _state["pinned"]:
        return True
    wanted = pin_environment()
    return bool(wanted) and all(os.environ.get(k) == v for k, v in wanted.items())


def _numpy_dispatch() -> list[str]:
    """numpy's dispatch targets in use in this process (none: its baseline loops)."""
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    return [t for t in __cpu_dispatch__ if __cpu_features__.get(t)]


def _numpy_blas() -> dict[str, Any]:
    """numpy's BLAS: its library, version and the kernel (core type) it runs with."""
    import numpy as np

    try:
        from threadpoolctl import threadpool_info
    except ImportError:  # pragma: no cover - a declared dependency
        return {"library": "unknown", "version": None, "core": "unknown"}
    libs = os.path.join(os.path.dirname(os.path.dirname(np.__file__)), "numpy.libs")
    blas = [lib for lib in threadpool_info() if lib.get("user_api") == "blas"]
    # numpy's own (in numpy.libs beside it) before any other a process has loaded (torch's);
    # else the system BLAS a numpy was built against
    ours = [lib for lib in blas if os.path.dirname(str(lib.get("filepath", ""))) == libs]
    for lib in ours or blas[:1]:
        return {
            "library": lib.get("internal_api", "unknown"),
            "version": lib.get("version"),
            "core": lib.get("architecture") or "unknown",
        }
    return {"library": "none", "version": None, "core": "none"}


@cache
def record() -> dict[str, Any]:
    """What determines this process's bits, for the environment record, a trial's provenance
    and the golden files: ``id`` (:func:`platform_id`), ``cpu`` (the CPU's feature level,
    which the pin makes irrelevant within x86-64-v3 and above), ``numpy_dispatch``, ``blas``
    and ``pinned``."""
    dispatch = _numpy_dispatch()
    blas = _numpy_blas()
    machine = _platform.machine().lower() or "unknown"
    if machine == "amd64":
        machine = "x86_64"
    ident = f"{machine} numpy:{'+'.join(dispatch) or 'baseline'} {blas['library']}:{blas['core']}"
    return {
        "id": ident,
        "cpu": cpu_level(),
        "numpy_dispatch": dispatch,
        "blas": blas,
        "pinned": pinned(),
    }


def platform_id() -> str:
    """This process's numeric platform in one string, ``x86_64 numpy:X86_V3
    openblas:Haswell``: the machine, numpy's dispatch targets in use and numpy's BLAS kernel.
    Two processes with the same id compute the same bits."""
    return record()["id"]


def describe(rec: dict[str, Any] | None = None) -> str:
    """One phrase for a platform record: ``x86_64 numpy:X86_V3 openblas:Haswell (pinned, CPU
    x86-64-v4)``."""
    rec = record() if rec is None else rec
    pin_word = "pinned" if rec.get("pinned") else "not pinned"
    return f"{rec.get('id')} ({pin_word}, CPU {rec.get('cpu')})"
