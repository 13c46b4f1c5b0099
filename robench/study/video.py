"""One episode of a policy as an animated GIF, rendered offscreen by MuJoCo
(``robench evaluate --video``): what the worst parameters found do to the robot.

Offscreen rendering needs an OpenGL back end without a display: EGL (Debian's ``libegl1``)
or OSMesa (``libosmesa6``), and PyOpenGL. :func:`offscreen_backend` picks the first that
works unless ``MUJOCO_GL`` names one; where none does it says what to install.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

__all__ = ["VideoError", "offscreen_backend", "record_episode"]

INSTALL = (
    "no offscreen OpenGL for MuJoCo: install EGL (Debian: apt install libegl1) or OSMesa "
    "(apt install libosmesa6), with PyOpenGL (pip install PyOpenGL), or set MUJOCO_GL"
)


class VideoError(RuntimeError):
    """No way to render, or nowhere to write; the message says what to do."""


def offscreen_backend() -> str:
    """The ``MUJOCO_GL`` back end to render with, set in the environment when it was unset.

    MuJoCo reads ``MUJOCO_GL`` when it is imported, so this must run before anything imports
    it (``robench evaluate --video`` calls it first); each candidate is tried in a child
    process, which leaves this one untouched by a back end that fails.
    """
    import subprocess
    import sys

    chosen = os.environ.get("MUJOCO_GL")
    if chosen:
        return chosen
    for name in ("egl", "osmesa"):
        probe = f"import mujoco.{name} as m; m.GLContext(8, 8).free()"
        try:
            done = subprocess.run([sys.executable, "-c", probe], env={**os.environ,
                                  "MUJOCO_GL": name, "PYOPENGL_PLATFORM": name},
                                  capture_output=True, timeout=60)  # fmt: skip
        except (OSError, subprocess.TimeoutExpired):
            continue
        if done.returncode == 0:
            if "mujoco" in sys.modules:
                raise VideoError(
                    f"MuJoCo was imported before a back end was chosen: set MUJOCO_GL={name}"
                )
            os.environ["MUJOCO_GL"] = name
            return name
    raise VideoError(INSTALL)


def record_episode(
    agent,
    task,
    params: Mapping[str, float],
    path: str | Path,
    *,
    seed: int = 0,
    width: int = 320,
    height: int = 240,
    every: int = 4,
) -> dict:
    """Run one episode of a bound :class:`~robench.study.agents.Agent` at ``params`` (the mean
    action of a robench policy) and write every ``every``-th frame to a GIF at ``path``.

    Returns:
        ``{"path", "return", "length", "frames"}``.
    """
    from PIL import Image

    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise VideoError(f"--video {path}: name a .gif file")
    offscreen_backend()
    import mujoco

    env = task.make_unwrapped(dict(params))
    frames, total, steps = [], 0.0, 0
    renderer = None
    try:
        model, data = env.unwrapped.model, env.unwrapped.data
        # MuJoCo's own renderer: Gymnasium's rgb_array viewer repeats stale frames here
        renderer = mujoco.Renderer(model, height, width)
        camera: int | mujoco.MjvCamera = 0  # the model's own first camera (the robots' track)
        if model.ncam == 0:
            camera = mujoco.MjvCamera()
            mujoco.mjv_defaultFreeCamera(model, camera)
        obs, _ = env.reset(seed=seed)
        for steps in range(1, task.max_episode_steps + 1):
            raw = np.asarray(obs, np.float64)[None, :]
            if agent.policy is not None:
                action = agent.policy.act(raw)[0]
            else:
                action = np.asarray(agent.act(raw), np.float64)[0]
            obs, reward, terminated, _, _ = env.step(action)
            total += float(reward)
            if steps % every == 1 or every == 1:
                renderer.update_scene(data, camera=camera)
                frames.append(Image.fromarray(renderer.render().copy()))
            if terminated:
                break
    except Exception as exc:  # a renderer that fails mid-way: say so in one line
        raise VideoError(f"rendering failed ({type(exc).__name__}: {exc}); {INSTALL}") from None
    finally:
        if renderer is not None:
            renderer.close()
        env.close()
    dt = getattr(env.unwrapped, "dt", 0.01) * every
    try:
        frames[0].save(path, save_all=True, append_images=frames[1:], loop=0,
                       duration=max(20, round(1000 * dt)))  # fmt: skip
    except OSError as exc:
        raise VideoError(f"--video {path}: cannot write it ({exc.strerror or exc})") from None
    return {"path": str(path), "return": total, "length": steps, "frames": len(frames)}
