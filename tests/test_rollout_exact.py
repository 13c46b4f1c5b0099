"""The fast rollout equals the one it replaced, bit for bit (issue 34).

``tests/golden/rollout-before-issue-34.py.txt`` keeps the rollout core as it was before issue
34, verbatim. It is a frozen reference, like the golden outputs beside it: never edited, so it
is kept as data and loaded here, not maintained as code. Here both run
the same plans, seeds and policy on fresh steppers, and every array of the two batches must be
equal (``np.array_equal``: no tolerance). The cases cover what the fast path special-cases:
every slot active or only some (the end of a rollout, one slot), episodes that end mid-batch
and start again with new parameters, stochastic and deterministic actions, recording or not,
an ``actions`` callable, a fixed plan and rounds pulled until ``min_steps``, and both ways of
stepping MuJoCo (``mujoco.batch`` and the loop) as well as Gymnasium's own ``step``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import robench
from robench.ppo.config import PPOConfig
from robench.ppo.policy import Policy
from robench.ppo.rollout import collect
from robench.stepping import GymStepper

_REFERENCE = Path(__file__).parent / "golden" / "rollout-before-issue-34.py.txt"


def _load_reference():
    namespace: dict = {"__name__": "rollout_before_issue_34"}
    exec(compile(_REFERENCE.read_text(), str(_REFERENCE), "exec"), namespace)
    return namespace["collect_reference"]


collect_reference = _load_reference()


def _policy(stepper, seed: int = 0) -> Policy:
    space, act = stepper.observation_space, stepper.action_space
    policy = Policy.create(
        space.shape[0], act.shape[0], act.low, act.high, PPOConfig(), np.random.default_rng(seed)
    )
    # a normaliser away from the identity, so that normalisation and its clip both act
    rng = np.random.default_rng(seed + 1)
    policy.obs_rms.update(rng.normal(0.5, 0.2, (32, space.shape[0])))
    policy.net.params["log_std"][...] = -0.3  # noise that is not all of one scale
    return policy


def _stepper(task, n: int, stepping: str):
    if stepping == "gym":
        return GymStepper([task.make_unwrapped() for _ in range(n)])
    from robench.tasks.mujoco_batch import KERNELS, MujocoStepper

    return MujocoStepper([task.make_unwrapped() for _ in range(n)], KERNELS[task.kernel], stepping)


def _same(a, b) -> None:
    assert len(a.episodes) == len(b.episodes)
    for x, y in zip(a.episodes, b.episodes, strict=True):
        assert (x.params, x.ret, x.length, x.terminated, x.index, x.start) == (
            y.params,
            y.ret,
            y.length,
            y.terminated,
            y.index,
            y.start,
        )
    for name in ("obs", "raw_obs", "actions", "logp", "values", "rewards", "episode_id"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(a.last_values, b.last_values)
    if a.last_obs is None:
        assert b.last_obs is None
    else:
        assert np.array_equal(a.last_obs, b.last_obs)


CASES = [
    ("hopper", 8, "batch"),
    ("hopper", 3, "loop"),
    ("hopper", 1, "batch"),
    ("walker2d", 5, "batch"),
    ("half-cheetah", 4, "batch"),
    ("reacher", 6, "batch"),
    ("ant", 3, "loop"),
    ("hopper", 4, "gym"),
]


@pytest.mark.parametrize(("name", "n", "stepping"), CASES)
def test_training_rollouts_equal_the_reference(name, n, stepping):
    task = robench.make_task(name)
    # Reacher and Half Cheetah never terminate: their episodes run to the step limit
    steps = {"reacher": 3 * task.max_episode_steps, "half-cheetah": 1200}.get(name, 700)
    a, b = _pair(task, n, stepping, steps)
    _same(a, b)
    assert len(a.episodes) > n  # slots were reset mid-rollout


def _pair(task, n, stepping, steps):
    out = []
    for fn in (collect, collect_reference):
        draw = np.random.default_rng(5)
        stepper = _stepper(task, n, stepping)
        out.append(
            fn(
                stepper,
                _policy(stepper),
                lambda draw=draw: task.space.to_dicts(task.dist.sample(draw, n + 1)),
                task.max_episode_steps,
                rng=np.random.default_rng(7),
                reset_seeds=np.random.default_rng(8),
                min_steps=steps,
            )
        )
    return out


@pytest.mark.parametrize("deterministic", [True, False])
@pytest.mark.parametrize("record", [True, False])
def test_a_fixed_plan_equals_the_reference(deterministic, record):
    task = robench.make_task("hopper")
    params = task.space.to_dicts(task.dist.sample(np.random.default_rng(3), 11))
    seeds = list(range(100, 111))
    out = []
    for fn in (collect, collect_reference):
        stepper = _stepper(task, 4, "batch")
        out.append(
            fn(
                stepper,
                _policy(stepper),
                params,
                task.max_episode_steps,
                rng=None if deterministic else np.random.default_rng(2),
                reset_seeds=seeds,
                deterministic=deterministic,
                record=record,
            )
        )
    _same(*out)


def test_an_actions_callable_equals_the_reference():
    task = robench.make_task("walker2d")
    params = task.space.to_dicts(task.dist.sample(np.random.default_rng(4), 7))
    out = []
    for fn in (collect, collect_reference):
        stepper = _stepper(task, 3, "batch")
        noise = np.random.default_rng(9)
        act = stepper.action_space

        def actions(ids, raw=None, noise=noise, act=act):  # the reference passes no raw
            return noise.uniform(act.low, act.high, (len(ids), act.shape[0]))

        out.append(
            fn(
                stepper,
                None,
                params,
                task.max_episode_steps,
                rng=None,
                reset_seeds=list(range(7)),
                record=False,
                actions=actions,
            )
        )
    _same(*out)


def test_the_frozen_actor_equals_mean():
    task = robench.make_task("hopper")
    stepper = _stepper(task, 1, "batch")
    policy = _policy(stepper)
    x = np.random.default_rng(0).standard_normal((9, stepper.observation_space.shape[0]))
    frozen = policy.net.frozen_mean()
    assert np.array_equal(frozen(x), policy.net.mean(x))
    before = frozen(x)
    policy.net.flat += 0.1  # an update after the snapshot does not reach it
    assert np.array_equal(frozen(x), before)
    assert not np.array_equal(policy.net.mean(x), before)
