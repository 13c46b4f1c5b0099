"""The saved :class:`Policy`: the actor-critic network, its observation normaliser and the
action bounds, in one ``policy.npz`` file that needs only numpy to load and run."""

from __future__ import annotations

import json
from pathlib import Path
from typing import BinaryIO

import numpy as np

from robench._typing import is_integer, is_number
from robench.ppo.network import LOG_2PI, ActorCritic

__all__ = ["LOG_2PI", "Policy", "RunningMeanStd"]

FORMAT = "robench-policy-1"


class RunningMeanStd:
    """Running mean and variance of observations (parallel-batch update, Chan et al.).

    Args:
        shape: Observation shape.
        epsilon: Initial pseudo-count, so the first update does not divide by zero.
    """

    def __init__(self, shape: tuple[int, ...], epsilon: float = 1e-4) -> None:
        self.mean = np.zeros(shape, dtype=np.float64)
        self.var = np.ones(shape, dtype=np.float64)
        self.count = float(epsilon)

    def update(self, x: np.ndarray) -> None:
        """Fold a batch ``(n, *shape)`` into the statistics."""
        x = np.asarray(x, dtype=np.float64)
        batch_mean, batch_var, n = x.mean(axis=0), x.var(axis=0), x.shape[0]
        delta = batch_mean - self.mean
        total = self.count + n
        self.mean = self.mean + delta * n / total
        m2 = self.var * self.count + batch_var * n + delta**2 * self.count * n / total
        self.var = m2 / total
        self.count = total


class Policy:
    """A policy as deployed: ``act(obs)`` normalises, runs the actor and clips to the bounds.

    Args:
        net: The actor-critic.
        obs_rms: Observation statistics, or None when observations are not normalised.
        action_low: Lower action bounds ``(act_dim,)``.
        action_high: Upper action bounds ``(act_dim,)``.
        obs_clip: Normalised observations are clipped to ±obs_clip.
    """

    def __init__(
        self,
        net: ActorCritic,
        obs_rms: RunningMeanStd | None,
        action_low: np.ndarray,
        action_high: np.ndarray,
        obs_clip: float = 10.0,
    ) -> None:
        self.net = net
        self.obs_rms = obs_rms
        self.action_low = np.asarray(action_low, dtype=np.float64)
        self.action_high = np.asarray(action_high, dtype=np.float64)
        self.obs_clip = float(obs_clip)

    @classmethod
    def create(cls, obs_dim: int, act_dim: int, low, high, config, rng) -> Policy:
        """A freshly initialised policy for a ``PPOConfig``."""
        net = ActorCritic(
            obs_dim,
            act_dim,
            config.hidden_sizes,
            config.activation,
            config.log_std_init,
            rng,
            dtype=config.network_dtype,
        )
        rms = RunningMeanStd((obs_dim,)) if config.normalize_obs else None
        return cls(net, rms, low, high, config.obs_clip)

    def normalizer(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(mean, std)`` of the frozen normaliser, or None."""
        if self.obs_rms is None:
            return None
        return self.obs_rms.mean.copy(), np.sqrt(self.obs_rms.var + 1e-8)

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Observations as the network sees them: ``clip((obs − μ)/√(σ² + 1e-8), ±obs_clip)``."""
        obs = np.asarray(obs, dtype=np.float64)
        if self.obs_rms is None:
            return obs
        mean, std = self.normalizer()
        return np.clip((obs - mean) / std, -self.obs_clip, self.obs_clip)

    def act(
        self, obs: np.ndarray, deterministic: bool = True, rng: np.random.Generator | None = None
    ) -> np.ndarray:
        """Actions for a batch ``(n, obs_dim)`` (or one ``(obs_dim,)``), clipped to the bounds."""
        single = np.ndim(obs) == 1
        mean = self.net.mean(self.normalize(np.atleast_2d(obs)))
        if not deterministic:
            if rng is None:
                raise ValueError("stochastic actions need an rng")
            mean = mean + np.exp(self.net.params["log_std"]) * rng.standard_normal(mean.shape)
        a = np.clip(mean, self.action_low, self.action_high)
        return a[0] if single else a

    # --- persistence -----------------------------------------------------------------------
    def save(self, path: str | Path | BinaryIO) -> None:
        """Write the policy to ``path`` or a binary file object (``.npz``; numpy alone loads it)."""
        meta = {
            "format": FORMAT,
            "arch": self.net.arch(),
            "obs_clip": self.obs_clip,
            "rms_count": None if self.obs_rms is None else self.obs_rms.count,
        }
        arrays = {
            "flat": self.net.flat,
            "action_low": self.action_low,
            "action_high": self.action_high,
        }
        if self.obs_rms is not None:
            arrays.update(obs_mean=self.obs_rms.mean, obs_var=self.obs_rms.var)
        if hasattr(path, "write"):
            np.savez(path, meta=np.array(json.dumps(meta)), **arrays)
            return
        with open(path, "wb") as f:
            np.savez(f, meta=np.array(json.dumps(meta)), **arrays)

    @classmethod
    def load(cls, path: str | Path) -> Policy:
        """Read a policy written by :meth:`save`. Everything in the file is checked before
        anything is allocated from it, so a damaged or tampered file is one ``ValueError``."""
        try:
            z = np.load(path, allow_pickle=False)
        except (ValueError, EOFError):  # numpy's own words would offer allow_pickle=True
            raise ValueError(
                f"{path} is not a robench policy file ({FORMAT}): not an .npz archive; a policy "
                "is the policy.npz of a trial folder or of `robench train --out`"
            ) from None
        except OSError as exc:
            raise ValueError(f"{path} is not a robench policy file ({FORMAT}): {exc}") from None
        if not hasattr(z, "files"):
            raise ValueError(f"{path} is not a robench policy file ({FORMAT}): not an .npz")
        with z:
            try:
                meta = json.loads(str(z["meta"])) if "meta" in z.files else {}
            except (ValueError, KeyError):
                meta = {}
            if not isinstance(meta, dict) or meta.get("format") != FORMAT:
                raise ValueError(f"{path} is not a robench policy file ({FORMAT})")
            arch = _checked_arch(path, meta.get("arch"))
            obs_dim, act_dim = arch["obs_dim"], arch["act_dim"]
            arrays = {}
            for name, shape in (
                ("flat", (ActorCritic.size_of(**arch),)),
                ("action_low", (act_dim,)),
                ("action_high", (act_dim,)),
            ):
                arrays[name] = _checked_array(path, z, name, shape)
            if np.any(arrays["action_low"] > arrays["action_high"]):
                raise ValueError(f"{path}: action_low exceeds action_high")
            obs_clip = meta.get("obs_clip")
            if not is_number(obs_clip) or not (obs_clip > 0 and np.isfinite(obs_clip)):
                raise ValueError(f"{path}: obs_clip must be a number > 0")
            count = meta.get("rms_count")
            rms = None
            if count is not None:
                if not is_number(count) or count <= 0:
                    raise ValueError(f"{path}: rms_count must be a number > 0")
                rms = RunningMeanStd((obs_dim,))
                rms.mean = _checked_array(path, z, "obs_mean", (obs_dim,))
                rms.var = _checked_array(path, z, "obs_var", (obs_dim,))
                if (rms.var < 0).any():
                    raise ValueError(f"{path}: obs_var has negative entries")
                rms.count = float(count)
            net = ActorCritic.from_arch(arch, arrays["flat"])
            return cls(net, rms, arrays["action_low"], arrays["action_high"], float(obs_clip))


MAX_WIDTH, MAX_LAYERS, MAX_DIM = 4096, 8, 100_000


def _checked_arch(path, arch) -> dict:
    """The network description of a policy file, within sane limits."""
    if not isinstance(arch, dict):
        raise ValueError(f"{path}: the policy's arch is not a mapping")

    def whole(name: str, value, low: int, high: int) -> int:
        if not is_integer(value) or not low <= value <= high:
            raise ValueError(f"{path}: arch.{name} must be an integer in [{low}, {high}]")
        return value

    hidden = arch.get("hidden_sizes")
    if not isinstance(hidden, list) or not 1 <= len(hidden) <= MAX_LAYERS:
        raise ValueError(f"{path}: arch.hidden_sizes must be a list of 1 to {MAX_LAYERS} widths")
    if arch.get("activation") not in ("tanh", "relu"):
        raise ValueError(f"{path}: arch.activation must be 'tanh' or 'relu'")
    if arch.get("dtype", "float64") not in ("float64", "float32"):
        raise ValueError(f"{path}: arch.dtype must be 'float64' or 'float32'")
    return {
        "obs_dim": whole("obs_dim", arch.get("obs_dim"), 1, MAX_DIM),
        "act_dim": whole("act_dim", arch.get("act_dim"), 1, MAX_DIM),
        "hidden_sizes": [whole("hidden_sizes", h, 1, MAX_WIDTH) for h in hidden],
        "activation": arch["activation"],
        "dtype": arch.get("dtype", "float64"),
    }


def _checked_array(path, z, name: str, shape: tuple[int, ...]) -> np.ndarray:
    if name not in z.files:
        raise ValueError(f"{path}: the policy file has no {name}")
    a = z[name]
    if a.dtype.kind != "f" or a.shape != shape or not np.isfinite(a).all():
        raise ValueError(f"{path}: {name} must be {shape} finite floats, got {a.dtype} {a.shape}")
    return a.astype(np.float64)
