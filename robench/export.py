"""Export a robench policy to a Stable-Baselines3 ``PPO`` zip.

The network maps one to one onto SB3's ``MlpPolicy`` with ``net_arch=dict(pi=h, vf=h)``; the
observation normalisation (and its clipping) becomes the policy's features extractor,
:class:`NormalizedObservation`, so ``PPO.load(path).predict(obs, deterministic=True)`` gives
robench's action for a raw observation.

The zip needs ``stable_baselines3`` and torch to load, and no robench: the extractor's module
(:mod:`robench.sb3_features`, which imports nothing of robench) is pickled into it by value.
Like every SB3 zip that holds pickled code, it loads under the Python minor version that
wrote it (3.11 here); another one needs SB3's ``custom_objects``.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from robench.ppo.policy import Policy
from robench.sb3_features import NormalizedObservation

__all__ = ["NormalizedObservation", "to_sb3"]


class _SpacesOnly(gym.Env):
    """An env that only declares spaces: SB3 needs them to build a model."""

    def __init__(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        self.observation_space = observation_space
        self.action_space = action_space

    def reset(self, *, seed=None, options=None):  # pragma: no cover - never stepped
        raise RuntimeError("export-only env")

    def step(self, action):  # pragma: no cover - never stepped
        raise RuntimeError("export-only env")


def to_sb3(policy: Policy, path: str | Path) -> Path:
    """Write ``policy`` as a Stable-Baselines3 PPO zip at ``path``; returns the path written."""
    from stable_baselines3 import PPO

    net = policy.net
    obs_space = gym.spaces.Box(-np.inf, np.inf, (net.obs_dim,), np.float32)
    act_space = gym.spaces.Box(
        policy.action_low.astype(np.float32), policy.action_high.astype(np.float32)
    )
    norm = policy.normalizer()
    mean, std = norm if norm is not None else (np.zeros(net.obs_dim), np.ones(net.obs_dim))
    clip = policy.obs_clip if norm is not None else float(np.finfo(np.float32).max)
    activation = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[net.activation]
    model = PPO(
        "MlpPolicy",
        _SpacesOnly(obs_space, act_space),
        policy_kwargs={
            "net_arch": {"pi": list(net.hidden_sizes), "vf": list(net.hidden_sizes)},
            "activation_fn": activation,
            "ortho_init": False,
            "features_extractor_class": NormalizedObservation,
            "features_extractor_kwargs": {
                "mean": mean.tolist(),
                "std": std.tolist(),
                "clip": clip,
            },
        },
        device="cpu",
        n_steps=64,
        batch_size=64,
    )
    sb = model.policy
    p = net.params

    def put(module: torch.nn.Linear, name: str) -> None:
        module.weight.data = torch.as_tensor(p[f"{name}.weight"].T.copy(), dtype=torch.float32)
        module.bias.data = torch.as_tensor(p[f"{name}.bias"].copy(), dtype=torch.float32)

    for trunk, seq in (("pi", sb.mlp_extractor.policy_net), ("vf", sb.mlp_extractor.value_net)):
        linears = [m for m in seq if isinstance(m, torch.nn.Linear)]
        for i, lin in enumerate(linears):
            put(lin, f"{trunk}.{i}")
    put(sb.action_net, "action")
    put(sb.value_net, "value")
    sb.log_std.data = torch.as_tensor(p["log_std"].copy(), dtype=torch.float32)
    path = Path(path)
    import cloudpickle

    from robench import sb3_features

    # by value: the zip carries the extractor's code, so that loading it needs no robench
    cloudpickle.register_pickle_by_value(sb3_features)
    try:
        model.save(path)
    finally:
        cloudpickle.unregister_pickle_by_value(sb3_features)
    return path if path.suffix else path.with_suffix(".zip")  # as SB3 names it
