"""One complete episode: what the rollout (:func:`robench.ppo.rollout.collect`) makes and a
method (:mod:`robench.method`) weighs. Plain data below both, so that neither imports the other
for it."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Episode"]


@dataclass(frozen=True)
class Episode:
    """One complete episode, as a method's :meth:`Method.weigh` and :meth:`Method.groups` see
    it (the rollout, :func:`robench.ppo.rollout.collect`, makes them). Frozen: the trainer
    hands a method copies with ``scaled_ret`` set, and changes none in place.

    Attributes:
        params: The environment parameters it ran under.
        ret: Undiscounted return (sum of rewards).
        length: Number of steps (samples).
        terminated: True if it reached a terminal state, False if truncated at the step limit.
        index: Its position in the plan (the order methods see episodes in).
        start: Offset of its first sample in the :class:`Batch` arrays.
        scaled_ret: The return on the reward scale of :mod:`robench.ppo.rewards` (the sum of
            its rewards divided by the running std of the discounted return), set in the
            copies the trainer hands ``weigh``; NaN outside training.
    """

    params: dict[str, float]
    ret: float
    length: int
    terminated: bool
    index: int
    start: int = 0
    scaled_ret: float = math.nan

    @property
    def stop(self) -> int:
        """One past the offset of its last sample."""
        return self.start + self.length
