"""robench: a declarative benchmark harness for robust reinforcement learning.

``import robench`` is light: the public names below are loaded on first use, and no plugin,
torch or MuJoCo is imported until a task or method is asked for. Importing robench registers
its tasks with Gymnasium (``gymnasium.make("robench/Hopper-v0", density=900.0)``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from robench import numeric as _numeric

# before anything imports numpy: the same kernels, so the same bits, on every x86-64-v3 CPU
_numeric.pin()

__version__ = "0.1.0"

# public name -> defining module; resolved lazily by __getattr__ (PEP 562).
_LAZY = {
    "Param": "robench.params",
    "Box": "robench.params",
    "Uniform": "robench.params",
    "TruncatedNormal": "robench.params",
    "UniformBands": "robench.params",
    "DriftingStream": "robench.params",
    "blocks": "robench.params",
    "Task": "robench.task",
    "Method": "robench.method",
    "MethodConfig": "robench.method",
    "make_method": "robench.method",
    "PPOConfig": "robench.ppo.config",
    "Policy": "robench.ppo.policy",
    "TrialSpec": "robench.trial",
    "run_trial": "robench.trial",
    "load_suite": "robench.study.suite",
    "make_task": "robench.api",
    "list_tasks": "robench.api",
    "metrics": "robench.metrics",
    "aggregate": "robench.stats.aggregate",
    "testing": "robench.testing",
    "params": "robench.params",
    "registry": "robench.registry",
}

__all__ = sorted([*_LAZY, "__version__"])

if TYPE_CHECKING:
    from robench import metrics, params, registry, testing
    from robench.api import list_tasks, make_task
    from robench.method import Method, MethodConfig, make_method
    from robench.params import (
        Box,
        DriftingStream,
        Param,
        TruncatedNormal,
        Uniform,
        UniformBands,
        blocks,
    )
    from robench.ppo.config import PPOConfig
    from robench.ppo.policy import Policy
    from robench.stats import aggregate
    from robench.study.suite import load_suite
    from robench.task import Task
    from robench.trial import TrialSpec, run_trial


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module = importlib.import_module(_LAZY[name])
        # a module under its own name (robench.metrics, robench.stats.aggregate), else a name in it
        value = module if module.__name__.rsplit(".", 1)[-1] == name else getattr(module, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'robench' has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__


def _register_with_gymnasium() -> None:
    try:
        from robench._gym import register_envs
    except ImportError:  # pragma: no cover - gymnasium is a hard dependency
        return
    register_envs()


_register_with_gymnasium()
