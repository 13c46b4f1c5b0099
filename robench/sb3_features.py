"""The observation normaliser of an exported policy, as a Stable-Baselines3 features
extractor (:mod:`robench.export`).

This module imports torch and SB3 alone, never robench: the export pickles it by value
into the zip (cloudpickle), so that ``PPO.load`` needs ``stable_baselines3`` and torch and
nothing of robench. Keep it that way: a robench import here would follow the class into
every zip.
"""

from __future__ import annotations

import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

__all__ = ["NormalizedObservation"]


class NormalizedObservation(BaseFeaturesExtractor):
    """``clip((obs − mean) / std, ±clip)`` as an SB3 features extractor."""

    def __init__(self, observation_space, mean: list, std: list, clip: float) -> None:
        size = 1
        for n in observation_space.shape:
            size *= int(n)
        super().__init__(observation_space, features_dim=size)
        self.register_buffer("mean", torch.as_tensor(mean, dtype=torch.float32))
        self.register_buffer("std", torch.as_tensor(std, dtype=torch.float32))
        self.clip = float(clip)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        x = observations.flatten(1)
        return torch.clamp((x - self.mean) / self.std, -self.clip, self.clip)
