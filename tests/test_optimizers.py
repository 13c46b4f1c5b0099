"""The optimiser protocol: Adam behind it unchanged, a second optimiser as one class and a
config value, checkpointed through the protocol."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import robench
from robench.budget import Budget
from robench.method import make_method
from robench.ppo import checkpoint, optim
from robench.ppo.config import PPOConfig
from robench.ppo.network import Adam
from robench.ppo.trainer import train


def test_momentum_sgd_by_hand_and_as_torch():
    params = np.array([1.0, 2.0])
    sgd = optim.MomentumSGD(params, np.array([0.1, 0.1]), momentum=0.9)
    sgd.step(np.array([1.0, 1.0]))  # v = [1, 1]; θ = θ − 0.1 v
    np.testing.assert_allclose(params, [0.9, 1.9])
    sgd.step(np.array([1.0, 1.0]))  # v = 0.9 + 1 = 1.9; θ = 0.9 − 0.19
    np.testing.assert_allclose(params, [0.71, 1.71])
    torch = pytest.importorskip("torch")
    x = torch.tensor([1.0, 2.0], dtype=torch.float64, requires_grad=True)
    ref = torch.optim.SGD([x], lr=0.1, momentum=0.9)
    ours = optim.MomentumSGD(np.array([1.0, 2.0]), 0.1)
    for g in ([0.3, -1.0], [2.0, 0.5], [-0.7, 0.1]):
        ref.zero_grad()
        x.grad = torch.tensor(g, dtype=torch.float64)
        ref.step()
        ours.step(np.array(g))
    np.testing.assert_allclose(ours.params, x.detach().numpy(), rtol=1e-12)


def test_adam_keeps_its_checkpoint_names_and_round_trips():
    a = Adam(np.ones(3), 0.1)
    a.step(np.array([1.0, -1.0, 0.5]))
    arrays, meta = a.state()
    assert set(arrays) == {"adam_m", "adam_v"} and meta == {"adam_t": 1}
    b = Adam(np.ones(3), 0.1)
    b.load_state(arrays, meta)
    np.testing.assert_array_equal(b.m, a.m)
    assert b.t == 1


def test_the_config_names_the_optimiser_and_adam_leaves_ids_alone():
    from robench.spec import ppo_id_fields

    assert PPOConfig().optimizer == "adam" and "optimizer" not in ppo_id_fields(PPOConfig())
    assert ppo_id_fields(PPOConfig(optimizer="sgd"))["optimizer"] == "sgd"
    assert PPOConfig().to_dict()["optimizer"] == "adam"  # the config's own form has every knob
    with pytest.raises(ValueError, match="optimizer must be 'adam' or 'sgd'"):
        PPOConfig(optimizer="adamw")


def test_a_trial_trains_with_sgd_and_resumes_to_the_bit():
    task = robench.make_task("hopper")
    cfg = PPOConfig(steps_per_iteration=300, num_envs=4, minibatch_size=64, optimizer="sgd",
                    actor_lr=1e-3, critic_lr=1e-3)  # fmt: skip
    budget = Budget("iterations", 4)
    straight = train(task, make_method("dr-u", {"episodes_per_round": 4}), cfg, budget, seed=3)
    adam = train(task, make_method("dr-u", {"episodes_per_round": 4}), PPOConfig(
        steps_per_iteration=300, num_envs=4, minibatch_size=64, actor_lr=1e-3,
        critic_lr=1e-3), budget, seed=3)  # fmt: skip
    assert not np.array_equal(straight.policy.net.flat, adam.policy.net.flat)
    saved = []
    train(task, make_method("dr-u", {"episodes_per_round": 4}), cfg, Budget("iterations", 2),
          seed=3, checkpoint=lambda s: saved.append(checkpoint.dumps(s)),
          checkpoint_every_s=0)  # fmt: skip
    state = checkpoint.loads(saved[-1])
    assert "sgd_velocity" in state["arrays"] and "adam_m" not in state["arrays"]
    resumed = train(task, make_method("dr-u", {"episodes_per_round": 4}), cfg, budget, seed=3,
                    resume=state)  # fmt: skip
    np.testing.assert_array_equal(resumed.policy.net.flat, straight.policy.net.flat)
    pd.testing.assert_frame_equal(resumed.curve.drop(columns="wall_s"),
                                  straight.curve.drop(columns="wall_s"))  # fmt: skip
