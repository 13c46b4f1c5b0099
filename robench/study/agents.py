"""Policies from anywhere, as one thing to evaluate (``robench evaluate``).

A policy reaches robench in one of four forms, each loaded by :func:`load_agent`:

- a **trial folder** (its ``policy.npz``) or a **robench policy** file (``.npz``): run on the
  rollout core's own path, so that a re-evaluation equals the trial's ``eval.csv`` to the bit;
- a **Stable-Baselines3 zip** (``.zip``, saved by SB3's ``model.save``; the algorithm is read
  from the zip, or named with ``algo``), with the ``VecNormalize`` statistics it was trained
  with when there were any (``vecnormalize``: the ``.pkl`` that ``VecNormalize.save`` writes);
- a **Python callable**, ``module:function`` or ``path/to/file.py:function``, from raw
  observations to actions, for any other library (CleanRL, a JAX policy, a controller). It is
  called on a batch ``(n, obs_dim)`` and may return ``(n, act_dim)``; one that answers a batch
  with anything else is called once per observation ``(obs_dim,) -> (act_dim,)``.

:meth:`Agent.bind` checks the policy against a task's observation and action shapes before a
single episode runs, and refuses a mismatch in one line (:class:`AgentError`).
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import sys
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["SB3_ALGOS", "Agent", "AgentError", "load_agent"]

SB3_ALGOS = ("PPO", "A2C", "SAC", "TD3", "DDPG")
"""Stable-Baselines3 algorithms ``algo`` may name (``module:Class`` names any other, such as
``sb3_contrib:TQC``)."""

_SB3_BY_POLICY_MODULE = {
    "stable_baselines3.common.policies": "PPO",  # ActorCriticPolicy: PPO and A2C alike
    "stable_baselines3.ppo.policies": "PPO",
    "stable_baselines3.a2c.policies": "A2C",
    "stable_baselines3.sac.policies": "SAC",
    "stable_baselines3.td3.policies": "TD3",
    "stable_baselines3.ddpg.policies": "DDPG",
}


class AgentError(ValueError):
    """A policy that cannot be loaded or does not fit the task; the message is one line."""


@dataclass
class Agent:
    """A loaded policy, ready for :func:`robench.evaluate.evaluate`.

    Attributes:
        source: What was loaded, as the user named it.
        kind: ``robench``, ``sb3`` or ``callable``.
        policy: A robench :class:`~robench.ppo.policy.Policy` (kind ``robench``), else None.
        act: For the other kinds, raw observations ``(n, obs_dim)`` to actions ``(n, act_dim)``.
        obs_dim: The observation size the policy takes (None: known only once bound).
        act_dim: The action size it returns (None: known only once bound).
        trial: The trial folder it came from, if any.
    """

    source: str
    kind: str
    policy: object | None = None
    act: Callable[[np.ndarray], np.ndarray] | None = None
    obs_dim: int | None = None
    act_dim: int | None = None
    trial: Path | None = None

    @property
    def runner(self):
        """What :func:`robench.evaluate.evaluate` takes: the robench policy, or the callable."""
        return self.policy if self.policy is not None else self.act

    def bind(self, task) -> Agent:
        """Check the policy against ``task`` (one line, :class:`AgentError`, on a mismatch).

        A callable is probed on one real observation of the task to learn whether it answers
        a batch, and what shape it returns.
        """
        env = task.make_unwrapped()
        try:
            obs_dim = int(np.prod(env.observation_space.shape))
            act_dim = int(np.prod(env.action_space.shape))
            probe, _ = env.reset(seed=0)
        finally:
            env.close()
        if self.obs_dim is not None and self.obs_dim != obs_dim:
            raise AgentError(
                f"{self.source} takes observations of size {self.obs_dim}, task {task.name!r} "
                f"gives {obs_dim}: it was trained on another task or observation"
            )
        if self.act_dim is not None and self.act_dim != act_dim:
            raise AgentError(
                f"{self.source} returns actions of size {self.act_dim}, task {task.name!r} "
                f"takes {act_dim}"
            )
        if self.kind == "callable":
            self.act = _batched(self.act, self.source, np.asarray(probe, np.float64), act_dim)
        self.obs_dim, self.act_dim = obs_dim, act_dim
        return self


def load_agent(
    source: str | Path,
    *,
    algo: str | None = None,
    vecnormalize: str | Path | None = None,
    deterministic: bool = True,
) -> Agent:
    """Load a policy from a trial folder, a robench ``.npz``, an SB3 zip or ``module:function``.

    Args:
        source: What to load (see the module's text).
        algo: The SB3 algorithm of a zip (:data:`SB3_ALGOS` or ``module:Class``); None reads
            it from the zip.
        vecnormalize: An SB3 ``VecNormalize`` pickle whose observation statistics the zip's
            policy expects.
        deterministic: An SB3 policy's mean action (SB3's ``predict(deterministic=True)``).

    Raises:
        AgentError: nothing loadable there, in one line that says what was expected.
    """
    text = str(source)
    path = Path(text)
    if path.is_dir():
        npz = path / "policy.npz"
        if not npz.is_file():
            raise AgentError(
                f"{text}: a folder without policy.npz (a trial folder holds one once it is done)"
            )
        agent = _robench(npz, text)
        agent.trial = path
        return agent
    if path.suffix == ".npz":
        return _robench(path, text)
    if path.suffix == ".zip":
        return _sb3(path, text, algo, vecnormalize, deterministic)
    if ":" in text and not path.exists():
        return _callable(text)
    if not path.exists():
        raise AgentError(
            f"{text}: no such file; give a trial folder, a policy.npz, an SB3 .zip or "
            "module:function"
        )
    raise AgentError(
        f"{text}: not a policy robench reads (a trial folder, a .npz, an SB3 .zip or "
        "module:function)"
    )


def _robench(path: Path, source: str) -> Agent:
    from robench.ppo.policy import Policy

    try:
        policy = Policy.load(path)
    except (OSError, ValueError) as exc:
        raise AgentError(f"{source}: {exc}") from None
    return Agent(source, "robench", policy=policy, obs_dim=policy.net.obs_dim,
                 act_dim=policy.net.act_dim)  # fmt: skip


def _sb3_class(path: Path, algo: str | None):
    if algo is None:
        try:
            with zipfile.ZipFile(path) as zf:
                data = json.loads(zf.read("data"))
        except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
            raise AgentError(f"{path}: not a Stable-Baselines3 zip ({exc})") from None
        module = (data.get("policy_class") or {}).get("__module__", "")
        algo = _SB3_BY_POLICY_MODULE.get(module)
        if algo is None:
            raise AgentError(
                f"{path}: cannot tell its algorithm from its policy class ({module or 'none'});"
                " name it with --algo, e.g. --algo sb3_contrib:TQC"
            )
    if ":" in algo:
        module_name, _, name = algo.partition(":")
    elif algo.upper() in SB3_ALGOS:
        module_name, name = "stable_baselines3", algo.upper()
    else:
        raise AgentError(f"--algo {algo}: one of {', '.join(SB3_ALGOS)} or module:Class")
    try:
        return getattr(importlib.import_module(module_name), name)
    except (ImportError, AttributeError) as exc:
        raise AgentError(f"--algo {algo}: {exc}") from None


def _sb3(path: Path, source: str, algo, vecnormalize, deterministic: bool) -> Agent:
    if not path.is_file():
        raise AgentError(f"{source}: no such file")
    cls = _sb3_class(path, algo)
    try:
        model = cls.load(path, device="cpu")
    except Exception as exc:  # SB3 raises anything from a foreign or broken zip
        raise AgentError(f"{source}: {cls.__name__}.load failed: {_one_line(exc)}") from None
    obs_space, act_space = model.observation_space, model.action_space
    if getattr(act_space, "shape", None) is None or len(act_space.shape) != 1:
        raise AgentError(f"{source}: its action space {act_space} is not a vector of reals")
    norm = _vecnormalize(vecnormalize) if vecnormalize is not None else None

    def act(raw: np.ndarray) -> np.ndarray:
        obs = raw.astype(np.float32)
        if norm is not None:
            mean, std, clip = norm
            obs = np.clip((obs - mean) / std, -clip, clip).astype(np.float32)
        action, _ = model.predict(obs, deterministic=deterministic)
        return np.asarray(action, dtype=np.float64).reshape(len(raw), -1)

    return Agent(source, "sb3", act=act, obs_dim=int(np.prod(obs_space.shape)),
                 act_dim=int(act_space.shape[0]))  # fmt: skip


def _vecnormalize(path) -> tuple[np.ndarray, np.ndarray, float]:
    """``(mean, std, clip)`` of an SB3 ``VecNormalize`` pickle's observation statistics."""
    import pickle

    try:
        with open(path, "rb") as f:
            vn = pickle.load(f)
        rms = vn.obs_rms
        mean = np.asarray(rms.mean, np.float32)
        std = np.sqrt(np.asarray(rms.var) + vn.epsilon).astype(np.float32)
        if not getattr(vn, "norm_obs", True):
            return np.zeros_like(mean), np.ones_like(std), float("inf")
        return mean, std, float(vn.clip_obs)
    except (OSError, AttributeError, pickle.UnpicklingError, EOFError, ImportError) as exc:
        raise AgentError(f"--vecnormalize {path}: not a VecNormalize pickle ({exc})") from None


def _callable(text: str) -> Agent:
    module_name, _, attr = text.rpartition(":")
    try:
        if module_name.endswith(".py"):
            file = Path(module_name)
            if not file.is_file():
                raise AgentError(f"{text}: no such file {module_name}")
            spec = importlib.util.spec_from_file_location(file.stem, file)
            module = importlib.util.module_from_spec(spec)
            sys.modules.setdefault(file.stem, module)
            spec.loader.exec_module(module)
        else:
            module = importlib.import_module(module_name)
    except AgentError:
        raise
    except Exception as exc:  # the user's module may raise anything at import
        raise AgentError(f"{text}: importing {module_name} failed: {_one_line(exc)}") from None
    fn = module
    for part in attr.split("."):
        fn = getattr(fn, part, None)
        if fn is None:
            raise AgentError(f"{text}: {module_name} has no {attr}")
    if not callable(fn):
        raise AgentError(f"{text}: {attr} is not callable")
    return Agent(text, "callable", act=fn)


def _batched(fn, source: str, probe: np.ndarray, act_dim: int) -> Callable:
    """``fn`` as a batch callable, from how it answers one probe observation."""
    try:
        out = np.asarray(fn(probe[None, :]), dtype=np.float64)
        if out.shape == (1, act_dim):
            return lambda raw: np.asarray(fn(raw), dtype=np.float64).reshape(len(raw), act_dim)
    except Exception:  # not a batch function: try one observation
        pass
    try:
        out = np.asarray(fn(probe), dtype=np.float64)
    except Exception as exc:
        raise AgentError(
            f"{source} failed on an observation of shape {probe.shape}: {_one_line(exc)}"
        ) from None
    if out.shape != (act_dim,):
        raise AgentError(
            f"{source} returned an action of shape {out.shape} for one observation; the task "
            f"takes ({act_dim},)"
        )
    return lambda raw: np.stack([np.asarray(fn(o), dtype=np.float64) for o in raw])


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}"
