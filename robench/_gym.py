"""Registration of every robench task with Gymnasium (``robench/Hopper-v0`` and so on).

Entry points are strings, so registering imports neither MuJoCo nor any task module; the task
is looked up by name only when ``gymnasium.make`` is called.
"""

from __future__ import annotations

from typing import Any

# Gymnasium id stem of each built-in task; a third-party task registers itself the same way.
GYM_NAMES = {
    "hopper": "Hopper",
    "half-cheetah": "HalfCheetah",
    "walker2d": "Walker2d",
    "ant": "Ant",
    "humanoid": "Humanoid",
    "reacher": "Reacher",
    "inverted-pendulum": "InvertedPendulum",
}
MAX_EPISODE_STEPS = {"reacher": 50}
GYM_VERSIONS = {"ant": (0, 1)}
"""The versions each built-in task builds (``robench/Ant-v0`` and ``robench/Ant-v1``), where
there is more than version 0."""


def make(task: str, **kwargs: Any):
    """Gymnasium entry point: keyword arguments named like parameters set them, the rest go to
    the v5 env (``gymnasium.make("robench/Hopper-v0", density=900.0, render_mode="rgb_array")``).
    """
    from robench.api import make_task

    t = make_task(task)
    params = {k: kwargs.pop(k) for k in list(kwargs) if k in t.space.names}
    return t.make_unwrapped(params or None, **kwargs)


def register_envs() -> None:
    """Register the built-in tasks with Gymnasium; calling it again is harmless."""
    from gymnasium.envs.registration import register, registry

    for task, stem in GYM_NAMES.items():
        for version in GYM_VERSIONS.get(task, (0,)):
            env_id = f"robench/{stem}-v{version}"
            if env_id in registry:
                continue
            register(
                id=env_id,
                entry_point="robench._gym:make",
                kwargs={"task": f"{task}-v{version}"},
                max_episode_steps=MAX_EPISODE_STEPS.get(task, 1000),
            )
