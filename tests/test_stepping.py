"""The batched stepping backend against Gymnasium v5, robot by robot.

The reference is Gymnasium itself: the plain ``<Robot>-v5`` env when no parameters are set,
and the parametric Gymnasium env (:class:`~robench.stepping.GymStepper`) otherwise. Over whole
episodes, for the same seeds, parameters and actions, terminations must be identical and
observations and rewards equal to 1e-12 relative (they are in fact bit-identical today; the
test reports it).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import robench
from robench.ppo.config import PPOConfig
from robench.ppo.policy import Policy
from robench.ppo.rollout import collect
from robench.stepping import GymStepper, make_stepper

TASKS = [
    "hopper", "half-cheetah", "walker2d", "ant", "ant-v0", "humanoid", "reacher",
    "inverted-pendulum",
]  # fmt: skip
RTOL = 1e-12


def assert_close(fast: np.ndarray, ref: np.ndarray, what: str) -> None:
    fast, ref = np.asarray(fast, dtype=np.float64), np.asarray(ref, dtype=np.float64)
    assert fast.shape == ref.shape, what
    assert np.isfinite(ref).all(), what
    err = np.abs(fast - ref) / np.maximum(np.abs(ref), 1e-300)
    bad = err > RTOL
    assert not bad.any(), f"{what}: relative error {err.max():.3g} at {np.argwhere(bad)[:3]}"


class PlainGym:
    """The unmodified ``<Robot>-v5`` envs, built with the task version's own keywords, as a
    stepper (the reference with no params)."""

    def __init__(self, gym_id: str, n: int, **kwargs) -> None:
        self.envs = [gym.make(gym_id, **kwargs).unwrapped for _ in range(n)]
        self.inner = GymStepper(self.envs)

    def reset(self, slot, seed, params):
        assert not params
        obs, _ = self.envs[slot].reset(seed=int(seed))
        return obs

    def step(self, slots, actions):
        return self.inner.step(slots, actions)


def run_pair(task, fast, ref, params, seeds, rng, max_steps):
    """Step both steppers with the same random actions until every slot's episode ends;
    return the number of steps compared and the max |contact-force| seen."""
    n = len(params)
    for s in range(n):
        assert_close(fast.reset(s, seeds[s], params[s]), ref.reset(s, seeds[s], params[s]), "reset")
    alive, t, steps = list(range(n)), np.zeros(n, dtype=int), 0
    space = fast.action_space
    while alive:
        a = rng.uniform(space.low, space.high, size=(len(alive), space.shape[0]))
        o1, r1, d1 = fast.step(alive, a)
        o2, r2, d2 = ref.step(alive, a)
        assert np.array_equal(d1, d2), f"{task.name}: terminations differ at step {t[alive]}"
        assert_close(o1, o2, f"{task.name} observations")
        assert_close(r1, r2, f"{task.name} rewards")
        steps += len(alive)
        t[alive] += 1
        alive = [s for j, s in enumerate(alive) if not d1[j] and t[s] < max_steps]
    return steps


@pytest.mark.parametrize("name", TASKS)
def test_batched_step_equals_plain_gymnasium_v5(name):
    """No params: the batched stepper equals the plain Gymnasium v5 env, reset noise included."""
    task = robench.make_task(name)
    fast = task.make_stepper(3)
    assert type(fast).__name__ == "MujocoStepper"
    ref = PlainGym(task.plain_gym_id, 3, **task.plain_gym_kwargs)
    steps = run_pair(task, fast, ref, [{}, {}, {}], [11, 12, 13], np.random.default_rng(0), 300)
    assert steps >= 3 * 5


@pytest.mark.parametrize("name", TASKS)
def test_batched_step_equals_parametric_gymnasium(name):
    """Params in range, at the range's corners and out of range: equal to the parametric
    Gymnasium env over whole episodes (the same model edits apply to both)."""
    task = robench.make_task(name)
    lo, hi = task.space.low, task.space.high
    width = hi - lo
    below = np.maximum(lo - 0.4 * width, lo / 2)  # out of range, still a valid (positive) value
    points = [lo, hi, below, hi + 0.4 * width]
    params = [task.space.center(), *(task.space.to_dict(p) for p in points)]
    fast = task.make_stepper(len(params))
    ref = GymStepper([task.make_unwrapped() for _ in params])
    rng = np.random.default_rng(1)
    run_pair(task, fast, ref, params, list(range(20, 20 + len(params))), rng, 300)


@pytest.mark.parametrize("name", ["ant-v0", "humanoid"])
def test_contact_force_terms_are_exercised(name):
    """The contact-force part of the observation is non-zero in the compared episodes, so the
    equality above covers Ant's and Humanoid's contact terms."""
    task = robench.make_task(name)
    fast = task.make_stepper(1)
    fast.reset(0, 5, {})
    a = np.zeros((1, fast.action_space.shape[0]))
    seen = 0.0
    for _ in range(20):
        obs, _, _ = fast.step([0], a)
        nbody = fast.models[0].nbody
        seen = max(seen, np.abs(obs[0, -(nbody - 1) * 6 :]).max())
    assert seen > 0.0


@pytest.mark.parametrize("name", ["hopper", "reacher", "inverted-pendulum"])
def test_rollouts_through_both_steppers_are_identical(name):
    """The rollout core gives the same Batch through either stepper: many episodes per slot,
    resets in mid-batch, truncation at the step limit and early terminations."""
    task = robench.make_task(name)
    config = PPOConfig(num_envs=4)
    rng = np.random.default_rng(0)
    params = task.space.to_dicts(task.dist.sample(rng, 10))
    batches = []
    for stepping in ("batched", "gym"):
        stepper = make_stepper(task, 4, stepping)
        space = stepper.action_space
        policy = Policy.create(
            stepper.observation_space.shape[0],
            space.shape[0],
            space.low,
            space.high,
            config,
            np.random.default_rng(3),
        )
        batches.append(
            collect(
                stepper,
                policy,
                params,
                60,
                rng=np.random.default_rng(4),
                reset_seeds=list(range(10)),
            )
        )
    fast, ref = batches
    assert [e.length for e in fast.episodes] == [e.length for e in ref.episodes]
    assert [e.terminated for e in fast.episodes] == [e.terminated for e in ref.episodes]
    for key in ("obs", "raw_obs", "actions", "rewards", "last_values"):
        assert_close(getattr(fast, key), getattr(ref, key), f"{name} batch.{key}")
    assert_close(fast.returns, ref.returns, f"{name} returns")


def test_unknown_stepping_and_fallback():
    task = robench.make_task("hopper")
    with pytest.raises(ValueError, match="stepping must be one of"):
        make_stepper(task, 2, "fast")
    assert isinstance(make_stepper(task, 2, "gym"), GymStepper)
    # options the kernel does not implement fall back to Gymnasium's own step
    stepper = task.make_stepper(1, exclude_current_positions_from_observation=False)
    assert isinstance(stepper, GymStepper)
    with pytest.raises(ValueError, match="stepping must be"):
        PPOConfig(stepping="fast")


def test_reacher_reused_data_gives_the_fresh_episode():
    """Reacher rebuilds its model per geometry and reuses its MjData: an episode after other
    geometries equals the same episode in a brand-new env."""
    task = robench.make_task("reacher")
    params = {"body_size": 0.03, "body_length": 0.12}
    used = task.make_unwrapped()
    for p in (
        {"body_size": 0.01, "body_length": 0.1},
        {},
        {"body_size": 0.045, "body_length": 0.13},
    ):
        used.reset(seed=1, options={"params": p})
        used.step(np.ones(2))
    fresh = task.make_unwrapped()
    o1, _ = used.reset(seed=7, options={"params": params})
    o2, _ = fresh.reset(seed=7, options={"params": params})
    np.testing.assert_array_equal(o1, o2)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(50, 2))
    for a in actions:
        s1, s2 = used.step(a), fresh.step(a)
        np.testing.assert_array_equal(s1[0], s2[0])
        assert s1[1] == s2[1]


@pytest.mark.parametrize("name", ["hopper", "ant", "ant-v0"])
def test_training_is_bit_identical_through_either_stepper(name):
    """The fast path changes no result: a short training run gives the same weights."""
    from robench.method import make_method
    from robench.ppo.trainer import train

    flats = []
    for stepping in ("gym", "batched"):
        config = PPOConfig(num_envs=4, stepping=stepping, steps_per_iteration=1000)
        result = train(robench.make_task(name), make_method("dr-g"), config, 3000, seed=3)
        flats.append(result.policy.net.flat)
    np.testing.assert_array_equal(flats[0], flats[1])


@pytest.mark.parametrize("name", TASKS)
def test_resets_mid_batch_with_new_params_equal_gymnasium_bit_for_bit(name):
    """Issue 34: slots end and restart at different times with parameters drawn anew for every
    episode, some steps move only some slots, and every observation, reward and termination
    of the batched stepper (``mujoco.batch`` or the loop, as the robot chooses) equals the
    parametric Gymnasium env's exactly."""
    task = robench.make_task(name)
    n = 4
    fast, ref = task.make_stepper(n), GymStepper([task.make_unwrapped() for _ in range(n)])
    draw, rng = np.random.default_rng(3), np.random.default_rng(4)
    steps, resets = np.zeros(n, dtype=int), 0

    def reset(slot: int) -> None:
        nonlocal resets
        params = task.space.to_dicts(task.dist.sample(draw, 1))[0]
        seed = 500 + resets
        assert np.array_equal(fast.reset(slot, seed, params), ref.reset(slot, seed, params))
        resets += 1
        steps[slot] = 0

    for s in range(n):
        reset(s)
    limit = 40  # short episodes: many resets while the other slots run on
    space = fast.action_space
    for t in range(300):
        slots = np.arange(n) if t % 4 else np.array([1, 3])
        a = rng.uniform(space.low, space.high, size=(len(slots), space.shape[0]))
        (o1, r1, d1), (o2, r2, d2) = fast.step(slots, a), ref.step(slots, a)
        assert np.array_equal(d1, d2) and np.array_equal(o1, o2) and np.array_equal(r1, r2), t
        steps[slots] += 1
        for j, s in enumerate(slots.tolist()):
            if d1[j] or steps[s] >= limit + s:
                reset(s)
    assert resets >= 3 * n
