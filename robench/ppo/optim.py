"""The optimiser protocol of the shared core, and the optimisers it names.

The trainer, the update and the checkpoint speak to an :class:`Optimizer` only: ``step`` with
a gradient, ``lr_factor`` for a schedule, and ``state``/``load_state`` for a checkpoint. A
new optimiser is one class here plus its name in :data:`OPTIMIZERS`; ``ppo.optimizer``
selects it. Adam (:class:`robench.ppo.network.Adam`, the default) keeps its checkpoint keys
(``adam_m``, ``adam_v``, ``adam_t``), so its numbers and files are those of before.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol

import numpy as np

from robench.ppo.network import Adam

__all__ = ["OPTIMIZERS", "MomentumSGD", "Optimizer", "make"]


class Optimizer(Protocol):
    """What the core needs of an optimiser over the flat parameter vector."""

    params: np.ndarray
    """The flat parameters, updated in place."""
    lr_factor: float
    """Multiplies every learning rate (a schedule sets it before an update)."""

    def step(self, grad: np.ndarray) -> None:
        """One step in place along ``-grad``."""

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """``(arrays, scalars)`` to checkpoint, under names no other state uses."""

    def load_state(self, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> None:
        """Continue from :meth:`state`'s; raises ``KeyError`` naming what is missing."""


class MomentumSGD:
    """Stochastic gradient descent with heavy-ball momentum, ``v ← μ·v + g``,
    ``θ ← θ − lr·v`` (``torch.optim.SGD(momentum=μ)``), one learning rate per entry.

    Args:
        params: The flat parameter vector, updated in place.
        lr: Scalar or ``(P,)`` learning rates (the actor's and the critic's).
        momentum: μ.
    """

    def __init__(self, params: np.ndarray, lr: float | np.ndarray, momentum: float = 0.9) -> None:
        self.params = params
        self.lr = np.broadcast_to(np.asarray(lr, dtype=np.float64), params.shape).copy()
        self.momentum = float(momentum)
        self.velocity = np.zeros_like(params)
        self.lr_factor = 1.0

    def step(self, grad: np.ndarray) -> None:
        self.velocity *= self.momentum
        self.velocity += grad
        self.params -= (self.lr * self.lr_factor) * self.velocity

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        return {"sgd_velocity": self.velocity.copy()}, {}

    def load_state(self, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> None:
        self.velocity[...] = arrays["sgd_velocity"]


OPTIMIZERS: dict[str, Callable[[np.ndarray, np.ndarray], Optimizer]] = {
    "adam": lambda params, lr: Adam(params, lr, eps=1e-5),
    "sgd": lambda params, lr: MomentumSGD(params, lr, momentum=0.9),
}
"""Each optimiser ``ppo.optimizer`` may name, built over the parameters with their learning
rates (``adam``: ε = 1e-5, as SB3's PPO; ``sgd``: momentum 0.9)."""


def make(name: str, params: np.ndarray, lr: np.ndarray) -> Optimizer:
    """The optimiser ``name`` over ``params``."""
    return OPTIMIZERS[name](params, lr)
