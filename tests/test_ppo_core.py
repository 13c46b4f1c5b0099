"""The shared PPO core: GAE by hand, gradients against torch autograd, the weighting contract,
persistence, SB3 export, learning, budget and determinism."""

import dataclasses

import numpy as np
import pandas as pd
import pytest

import robench
from robench.evaluate import evaluate, test_params
from robench.method import make_method
from robench.ppo.config import AdvantageRule, PPOConfig
from robench.ppo.gae import episode_gae, gae
from robench.ppo.network import ActorCritic, Adam
from robench.ppo.policy import Policy
from robench.ppo.rollout import Batch, Episode, collect
from robench.ppo.trainer import train
from robench.ppo.update import make_optimizer, prepare, update
from robench.trial import EvalConfig, TrialSpec, run_trial


def test_gae_by_hand():
    rewards, values = np.array([1.0, 1.0, 1.0]), np.array([0.5, 0.4, 0.3])
    # terminated: V(s_3) = 0; γ = 0.9, λ = 0.8, γλ = 0.72
    # δ = [1 + .36 - .5, 1 + .27 - .4, 1 - .3] = [.86, .87, .7]
    adv, ret = episode_gae(rewards, values, 0.0, 0.9, 0.8)
    np.testing.assert_allclose(adv, [0.86 + 0.72 * (0.87 + 0.72 * 0.7), 0.87 + 0.72 * 0.7, 0.7])
    np.testing.assert_allclose(ret, adv + values)
    # truncated: bootstrap V(s_3) = 2 -> δ_2 = 1 + 1.8 - .3 = 2.5
    adv, _ = episode_gae(rewards, values, 2.0, 0.9, 0.8)
    np.testing.assert_allclose(adv, [0.86 + 0.72 * 2.67, 0.87 + 0.72 * 2.5, 2.5])
    # λ = 1, γ = 1: advantage = return-to-go − V
    adv, _ = episode_gae(rewards, values, 0.0, 1.0, 1.0)
    np.testing.assert_allclose(adv, [3 - 0.5, 2 - 0.4, 1 - 0.3])


def _batch(rewards_per_episode, last_values, obs_dim=3, act_dim=2, seed=0):
    rng = np.random.default_rng(seed)
    episodes, start = [], 0
    for i, r in enumerate(rewards_per_episode):
        episodes.append(Episode({}, float(sum(r)), len(r), last_values[i] == 0, i, start))
        start += len(r)
    t = start
    ids = np.concatenate([[i] * len(r) for i, r in enumerate(rewards_per_episode)])
    return Batch(
        episodes,
        rng.normal(size=(t, obs_dim)),
        rng.normal(size=(t, obs_dim)),
        rng.normal(size=(t, act_dim)),
        rng.normal(size=t) - 2.0,
        rng.normal(size=t),
        np.concatenate([np.asarray(r, float) for r in rewards_per_episode]),
        ids,
        np.asarray(last_values, float),
    )


def test_batch_gae_does_not_leak_across_episodes():
    b = _batch([[1.0, 2.0], [3.0, 4.0, 5.0]], [0.0, 1.5])
    adv, _ret = gae(b, 0.99, 0.95)
    a0, _ = episode_gae(b.rewards[:2], b.values[:2], 0.0, 0.99, 0.95)
    a1, _ = episode_gae(b.rewards[2:], b.values[2:], 1.5, 0.99, 0.95)
    np.testing.assert_array_equal(adv, np.concatenate([a0, a1]))


# float64 passes agree with float64 autograd to round-off; float32 passes with float32 autograd
# on the same float32-rounded weights and inputs to float32 tolerances (the two sum in
# different orders), which bounds what the float32 path changes in a gradient.
TOLERANCES = {"float64": (1e-12, 1e-9, 1e-12), "float32": (2e-6, 2e-4, 2e-6)}


@pytest.mark.parametrize("dtype", ["float64", "float32"])
@pytest.mark.parametrize("activation", ["tanh", "relu"])
@pytest.mark.parametrize("clip_vf", [None, 0.1])
def test_gradient_equals_torch_autograd(activation, clip_vf, dtype):
    torch = pytest.importorskip("torch")
    rng = np.random.default_rng(1)
    net = ActorCritic(5, 2, (7, 6), activation, log_std_init=-0.3, rng=rng, dtype=dtype)
    net.flat[...] += rng.normal(scale=0.1, size=net.flat.shape)  # biases non-zero too
    m = 13
    obs, act = rng.normal(size=(m, 5)), rng.normal(size=(m, 2))
    old_logp = net.log_prob(obs, act) + rng.normal(scale=0.3, size=m)  # ratios inside and out
    old_v, adv, ret = rng.normal(size=m), rng.normal(size=m), rng.normal(size=m)
    grad = np.zeros_like(net.flat)
    terms = net.ppo_loss_and_grad(
        obs, act, old_logp, old_v, adv, ret, 0.2, clip_vf, 0.01, 0.5, grad
    )

    tdt = getattr(torch, dtype)

    def t(a):
        return torch.tensor(np.asarray(a, dtype=dtype))

    P = {
        k: torch.tensor(v.astype(dtype), dtype=tdt, requires_grad=True)
        for k, v in net.params.items()
    }
    f = torch.tanh if activation == "tanh" else torch.relu

    def trunk(net_name, x):
        for i in range(2):
            x = f(x @ P[f"{net_name}.{i}.weight"] + P[f"{net_name}.{i}.bias"])
        return x

    x = t(obs)
    mean = trunk("pi", x) @ P["action.weight"] + P["action.bias"]
    dist = torch.distributions.Normal(mean, torch.exp(P["log_std"]))
    logp = dist.log_prob(t(act)).sum(-1)
    ratio = torch.exp(logp - t(old_logp))
    a = t(adv)
    pg = -torch.min(ratio * a, torch.clamp(ratio, 0.8, 1.2) * a).mean()
    v = (trunk("vf", x) @ P["value.weight"] + P["value.bias"])[:, 0]
    if clip_vf is not None:
        ov = t(old_v)
        v = ov + torch.clamp(v - ov, -clip_vf, clip_vf)
    vl = ((t(ret) - v) ** 2).mean()
    loss = pg - 0.01 * dist.entropy().sum(-1).mean() + 0.5 * vl
    loss.backward()
    loss_rtol, rtol, atol = TOLERANCES[dtype]
    assert grad.dtype == np.float64  # handed back in float64 whatever the compute dtype
    assert terms.loss == pytest.approx(loss.item(), rel=loss_rtol)
    for name, sl in net.slices.items():
        np.testing.assert_allclose(
            grad[sl], P[name].grad.numpy().reshape(-1), rtol=rtol, atol=atol, err_msg=name
        )


def test_float32_passes_track_float64():
    """The float32 forward pass equals the float64 one to float32 round-off, and a float32
    network starts from bit-identical float64 weights."""
    a = ActorCritic(11, 3, (64, 64), rng=np.random.default_rng(2))
    b = ActorCritic(11, 3, (64, 64), rng=np.random.default_rng(2), dtype="float32")
    np.testing.assert_array_equal(a.flat, b.flat)
    assert b.flat.dtype == np.float64
    obs = np.random.default_rng(3).normal(size=(50, 11))
    assert b.mean(obs).dtype == np.float64 and b.value(obs).dtype == np.float64
    np.testing.assert_allclose(b.mean(obs), a.mean(obs), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(b.value(obs), a.value(obs), rtol=1e-5, atol=1e-6)
    b.flat[:] += 0.01  # the compute copy follows every write to the master weights
    a.flat[:] += 0.01
    np.testing.assert_allclose(b.value(obs), a.value(obs), rtol=1e-5, atol=1e-5)
    with pytest.raises(ValueError, match="dtype"):
        ActorCritic(3, 1, (4,), dtype="float16")


def test_adam_matches_torch():
    torch = pytest.importorskip("torch")
    rng = np.random.default_rng(0)
    x = rng.normal(size=6)
    # two learning rates, as the actor's and the critic's parameter groups
    a = torch.tensor(x[:3].copy(), requires_grad=True)
    b = torch.tensor(x[3:].copy(), requires_grad=True)
    opt = torch.optim.Adam([{"params": [a], "lr": 1e-2}, {"params": [b], "lr": 3e-3}], eps=1e-5)
    ours = Adam(x.copy(), np.array([1e-2] * 3 + [3e-3] * 3), eps=1e-5)
    for _ in range(5):
        g = rng.normal(size=6)
        a.grad, b.grad = torch.tensor(g[:3]), torch.tensor(g[3:])
        opt.step()
        ours.step(g)
    expected = np.concatenate([a.detach().numpy(), b.detach().numpy()])
    np.testing.assert_allclose(ours.params, expected, rtol=1e-12)


def _update_after(batch, weights, seed=0):
    return _update_with(PPOConfig(n_epochs=3, minibatch_size=4), batch, weights=weights, seed=seed)


def test_unit_weights_are_exactly_unweighted_ppo():
    adv = np.random.default_rng(0).normal(size=10)
    kept, weighted = prepare(adv, np.ones(10), normalize=True)
    np.testing.assert_array_equal(kept, np.arange(10))
    np.testing.assert_array_equal(weighted, (adv - adv.mean()) / (adv.std() + 1e-8))
    b = _batch([[1.0] * 6, [2.0] * 5], [0.0, 0.0])
    # only relative weights matter: all 1 and all 4 give bit-identical updates
    np.testing.assert_array_equal(_update_after(b, np.ones(11)), _update_after(b, np.full(11, 4.0)))


def test_episode_of_weight_zero_contributes_nothing():
    b = _batch([[1.0] * 6, [2.0] * 5], [0.0, 0.7])
    only_first = Batch(
        b.episodes[:1],
        b.obs[:6],
        b.raw_obs[:6],
        b.actions[:6],
        b.logp[:6],
        b.values[:6],
        b.rewards[:6],
        b.episode_id[:6],
        b.last_values[:1],
    )
    with_zero = _update_after(b, np.r_[np.ones(6), np.zeros(5)])
    without = _update_after(only_first, np.ones(6))
    np.testing.assert_array_equal(with_zero, without)
    # and the zero-weight samples receive no gradient signal: their advantages are dropped
    kept, _ = prepare(np.arange(11.0), np.r_[np.ones(6), np.zeros(5)], True)
    assert kept.tolist() == list(range(6))


def test_weights_scale_each_samples_advantage():
    adv = np.array([1.0, -1.0, 2.0, -2.0])
    _kept, weighted = prepare(adv, np.array([2.0, 2.0, 1.0, 1.0]), normalize=False)
    # weights rescaled to mean 1: [4/3, 4/3, 2/3, 2/3]
    np.testing.assert_allclose(weighted, adv * np.array([4, 4, 2, 2]) / 3)


def test_policy_roundtrip(tmp_path):
    cfg = PPOConfig(hidden_sizes=(16, 8))
    pol = Policy.create(4, 2, -np.ones(2), np.ones(2), cfg, np.random.default_rng(0))
    pol.obs_rms.update(np.random.default_rng(1).normal(3.0, 2.0, size=(50, 4)))
    pol.save(tmp_path / "p.npz")
    back = Policy.load(tmp_path / "p.npz")
    obs = np.random.default_rng(2).normal(size=(7, 4))
    np.testing.assert_array_equal(back.act(obs), pol.act(obs))
    (tmp_path / "bad.npz").write_bytes(b"not a policy")
    with pytest.raises(ValueError, match="not a robench policy"):
        Policy.load(tmp_path / "bad.npz")


def test_sb3_export_predicts_robench_actions(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from robench.export import to_sb3

    task = robench.make_task("hopper")
    env = task.make_unwrapped()
    pol = Policy.create(
        11, 3, env.action_space.low, env.action_space.high, PPOConfig(), np.random.default_rng(0)
    )
    pol.net.flat[...] += np.random.default_rng(1).normal(scale=0.3, size=pol.net.flat.shape)
    obs = np.stack([env.reset(seed=i)[0] for i in range(20)]) * 3.0
    pol.obs_rms.update(obs)
    path = to_sb3(pol, tmp_path / "policy.zip")
    model = PPO.load(path, device="cpu")
    sb3_actions, _ = model.predict(obs.astype(np.float32), deterministic=True)
    # SB3 runs in float32 (robench in float64): equal to float32 precision of the activations
    np.testing.assert_allclose(sb3_actions, pol.act(obs), rtol=1e-4, atol=1e-4)
    assert np.abs(pol.act(obs)).max() > 0.05  # non-trivial actions were compared


def test_rollout_collects_complete_episodes_in_plan_order():
    task = robench.make_task("hopper")
    envs = [task.make_unwrapped() for _ in range(3)]
    pol = Policy.create(11, 3, -np.ones(3), np.ones(3), PPOConfig(), np.random.default_rng(0))
    plan = task.space.to_dicts(task.dist.sample(np.random.default_rng(0), 7))
    b = collect(envs, pol, plan, 1000, rng=np.random.default_rng(1), reset_seeds=list(range(7)))
    assert [e.params for e in b.episodes] == plan
    assert sum(e.length for e in b.episodes) == b.n_samples
    for i, e in enumerate(b.episodes):
        assert (b.episode_id[e.start : e.stop] == i).all()
        assert e.ret == pytest.approx(b.rewards[e.start : e.stop].sum())
        assert e.terminated  # a random Hopper falls long before 1000 steps
    # log-probs are the policy's
    np.testing.assert_allclose(b.logp, pol.net.log_prob(b.obs, b.actions), atol=1e-10)


def test_core_solves_inverted_pendulum():
    task = robench.make_task("inverted-pendulum")
    res = train(task, make_method("dr-g"), PPOConfig(), 30000, seed=0)
    df = evaluate(res.policy, task, test_params(task, 10, seed=0))
    assert df["return"].min() >= 900, df["return"].describe()


def test_same_budget_same_steps_within_one_iteration():
    task = robench.make_task("inverted-pendulum")
    cfg = PPOConfig(steps_per_iteration=1000)
    budget = 6000
    runs = {
        "dr-u": {},
        "epopt": {"episodes_per_round": 20, "warmup_fraction": 0.1},
        "mrpo": {"episodes_per_round": 20},
    }
    steps = {}
    for name, mc in runs.items():
        res = train(task, make_method(name, mc), cfg, budget, seed=3)
        assert res.env_steps >= budget
        longest_iteration = res.curve["env_steps"].diff().fillna(res.curve["env_steps"]).max()
        assert res.env_steps - budget < longest_iteration  # stops at the first whole iteration
        steps[name] = (res.env_steps, longest_iteration)
    totals = [s for s, _ in steps.values()]
    assert max(totals) - min(totals) <= max(i for _, i in steps.values())


def test_same_trial_twice_gives_identical_eval_csv(tmp_path):
    spec = TrialSpec(
        "db-uor",
        "inverted-pendulum",
        2,
        3000,
        method_config={"k": 1, "blocks": 4},
        ppo={"steps_per_iteration": 500},
        evaluation=EvalConfig(test_size=8, grid_cells=2, grid_per_cell=1),
    )
    a, b = run_trial(spec), run_trial(spec)
    pd.testing.assert_frame_equal(a.eval, b.eval)
    pd.testing.assert_frame_equal(a.grid, b.grid)
    assert a.trial_id == b.trial_id and len(a.trial_id) == 12
    assert a.eval.shape[0] == 8 and {"density", "friction", "return", "length"} <= set(a.eval)


# --- reward scale, budgets, diagnostics ---------------------------------------------------------
def test_reward_scale_is_sb3_vecnormalize_statistic():
    import gymnasium
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from robench.ppo.rewards import RewardScale

    rewards = np.random.default_rng(0).normal(1.0, 2.0, size=57)
    lengths = [20, 7, 30]  # three episodes, each ending in a termination

    class Replay(gymnasium.Env):
        observation_space = gymnasium.spaces.Box(-1, 1, (1,))
        action_space = gymnasium.spaces.Box(-1, 1, (1,))

        def __init__(self):
            self.t, self.ends = 0, set(np.cumsum(lengths).tolist())

        def reset(self, *, seed=None, options=None):
            return np.zeros(1, dtype=np.float32), {}

        def step(self, action):
            r = rewards[self.t]
            self.t += 1
            return np.zeros(1, dtype=np.float32), r, self.t in self.ends, False, {}

    env = VecNormalize(DummyVecEnv([Replay]), norm_obs=False, norm_reward=True, gamma=0.99)
    env.reset()
    for _ in range(len(rewards)):
        env.step(np.zeros((1, 1)))
    starts = np.cumsum([0, *lengths[:-1]])
    batch = Batch(
        [Episode({}, 0.0, n, True, i, int(s)) for i, (n, s) in enumerate(zip(lengths, starts))],
        *(np.zeros(0),) * 5,
        rewards,
        np.zeros(0, dtype=int),
        np.zeros(3),
    )
    scale = RewardScale(0.99)
    scale.update(batch)
    # SB3's DummyVecEnv keeps rewards in float32: agreement to its precision
    np.testing.assert_allclose(scale.rms.var, env.ret_rms.var, rtol=1e-6)
    assert scale.scale == pytest.approx(float(np.sqrt(env.ret_rms.var + 1e-8)), rel=1e-6)
    exact = RewardScale(0.99)
    exact.update(dataclasses.replace(batch, rewards=rewards.astype(np.float32).astype(np.float64)))
    np.testing.assert_allclose(exact.rms.var, env.ret_rms.var, rtol=1e-12)


def test_budgets_in_iterations_and_episodes_and_the_curve_diagnostics():
    from robench.budget import Budget

    task = robench.make_task("inverted-pendulum")
    cfg = PPOConfig(steps_per_iteration=0, num_envs=4)
    res = train(
        task, make_method("dr-g", {"episodes_per_round": 6}), cfg, Budget("iterations", 3), 0
    )
    assert len(res.curve) == 3 and (res.curve["episodes"] == 6).all()
    np.testing.assert_allclose(res.curve["progress"], [0, 1 / 3, 2 / 3])
    res = train(
        task, make_method("dr-g", {"episodes_per_round": 6}), cfg, Budget("episodes", 14), 0
    )
    assert res.curve["episodes"].sum() == 18  # three whole iterations reach 14 episodes
    # DR weighs every episode equally; DB-UOR's rank weights concentrate on the worst blocks
    assert (res.curve[["kept_fraction", "ess"]] == 1.0).all().all()
    np.testing.assert_allclose(res.curve["max_weight_share"], 1 / 6)
    res = train(
        task, make_method("db-uor", {"blocks": 4, "k": 21}), cfg, Budget("iterations", 2), 0
    )
    assert (res.curve["ess"] < 0.5).all() and (res.curve["max_weight_share"] > 0.5).all()
    assert {"e1", "worst10", "mean_return"} <= set(res.curve)
    with pytest.raises(ValueError, match="budget"):
        train(task, make_method("dr-g"), cfg, 0, 0)


def test_trainer_gives_methods_returns_on_the_normalized_reward_scale():
    seen = []

    class Spy(type(make_method("dr-g"))):
        def weigh(self, episodes, iteration):
            seen.append([(e.ret, e.scaled_ret) for e in episodes])
            return super().weigh(episodes, iteration)

    task = robench.make_task("inverted-pendulum")
    train(task, Spy({"episodes_per_round": 4}), PPOConfig(steps_per_iteration=0), 300, 0)
    ratios = {round(ret / scaled, 9) for rows in seen for ret, scaled in rows[:1]}
    assert all(np.isfinite(s) for rows in seen for _, s in rows)
    # one scale per iteration, shared by its episodes, and it changes as statistics accrue
    for rows in seen:
        assert len({round(r / s, 9) for r, s in rows}) == 1
    assert len(ratios) == len(seen) > 1


def test_evaluation_with_sampled_actions_is_seeded_and_differs_from_the_mean_action():
    task = robench.make_task("hopper")
    policy = train(task, make_method("dr-g"), PPOConfig(steps_per_iteration=0), 200, 0).policy
    test = test_params(task, 6, seed=0)
    mean = evaluate(policy, task, test, seed=0)
    a = evaluate(policy, task, test, seed=0, deterministic=False)
    b = evaluate(policy, task, test, seed=0, deterministic=False)
    pd.testing.assert_frame_equal(a, b)
    assert not np.allclose(a["return"], mean["return"])
    with pytest.raises(ValueError, match=r"evaluation\.deterministic: must be true or false"):
        EvalConfig(deterministic="no")


def test_reward_scale_within_an_episode_is_gymnasiums_too():
    # Gymnasium's NormalizeReward restarts its accumulator one step early at an episode's end;
    # within one episode the two rules are the same statistic
    import gymnasium
    from gymnasium.wrappers import NormalizeReward

    from robench.ppo.rewards import RewardScale

    rewards = np.random.default_rng(3).normal(0.5, 3.0, size=40)

    class Replay(gymnasium.Env):
        observation_space = gymnasium.spaces.Box(-1, 1, (1,))
        action_space = gymnasium.spaces.Box(-1, 1, (1,))
        t = 0

        def reset(self, *, seed=None, options=None):
            return np.zeros(1, dtype=np.float32), {}

        def step(self, action):
            self.t += 1
            return np.zeros(1, dtype=np.float32), rewards[self.t - 1], False, False, {}

    env = NormalizeReward(Replay(), gamma=0.95)
    env.reset()
    normalized = [env.step(np.zeros(1))[1] for _ in range(40)]
    batch = _batch([rewards], [1.0])
    scale = RewardScale(0.95)
    scale.update(batch)
    np.testing.assert_allclose(scale.rms.var, env.return_rms.var, rtol=1e-12)
    # the last reward is divided by the final statistic in both
    assert rewards[-1] / scale.scale == pytest.approx(float(normalized[-1]), rel=1e-12)


def test_scaled_rewards_by_hand_and_returns_stay_raw():
    from robench.ppo.rewards import scaled_rewards

    np.testing.assert_array_equal(scaled_rewards([2.0, -50.0, 30.0], 2.0, 10.0), [1, -10, 10])
    # inverted pendulum pays 1 per step but 0 on the step it falls: with reward scaling on, the
    # curve's returns are still raw, the episode lengths less one
    task = robench.make_task("inverted-pendulum")
    res = train(task, make_method("dr-g"), PPOConfig(steps_per_iteration=500), 1500, 0)
    assert res.curve["mean_return"].iloc[0] > 1 and PPOConfig().normalize_reward
    lengths = res.curve["env_steps"].diff().fillna(res.curve["env_steps"]) / res.curve["episodes"]
    np.testing.assert_allclose(res.curve["mean_return"], lengths - 1)


def test_clip_gradient_global_and_per_network():
    from robench.ppo.update import clip_gradient

    g = np.array([3.0, 4.0, 0.6, 0.8])  # actor part norm 5, critic part norm 1
    actor = np.array([True, True, False, False])
    glob = g.copy()
    clip_gradient(glob, 0.5, None)
    np.testing.assert_allclose(glob, g * 0.5 / (np.sqrt(26) + 1e-6), rtol=1e-15)
    per = g.copy()
    clip_gradient(per, 0.5, actor)
    np.testing.assert_allclose(per[:2], g[:2] * 0.5 / (5 + 1e-6), rtol=1e-15)
    np.testing.assert_allclose(per[2:], g[2:] * 0.5 / (1 + 1e-6), rtol=1e-15)
    small = np.array([0.1, 0.0, 0.2, 0.0])
    clip_gradient(small, 0.5, actor)
    np.testing.assert_array_equal(small, [0.1, 0.0, 0.2, 0.0])  # within the bound: untouched


def _update_with(config, batch, lr_factor=1.0, weights=None, seed=0):
    """The network after one ``update`` of a fixed initial net on ``batch``."""
    net = ActorCritic(3, 2, (8,), rng=np.random.default_rng(5))
    adv, ret = gae(batch, config.gamma, config.gae_lambda)
    update(
        net,
        make_optimizer(net, config),
        batch,
        adv,
        ret,
        np.ones(batch.n_samples) if weights is None else weights,
        config,
        np.random.default_rng(seed),
        rewards=batch.rewards,
        lr_factor=lr_factor,
        rule=AdvantageRule.of(config, "batch"),  # the rule of a method without one of its own
    )
    return net.flat.copy()


def test_recomputed_advantages_and_the_lr_factor():
    b = _batch([[1.0] * 6, [2.0] * 5], [0.0, 0.7])
    b.last_obs = np.random.default_rng(9).normal(size=(2, 3))
    one = PPOConfig(n_epochs=1, minibatch_size=4)
    # one epoch: nothing to recompute, bit-identical
    np.testing.assert_array_equal(
        _update_with(one, b), _update_with(dataclasses.replace(one, recompute_advantages=True), b)
    )
    three = PPOConfig(n_epochs=3, minibatch_size=4)
    plain, recomputed = (
        _update_with(three, b),
        _update_with(dataclasses.replace(three, recompute_advantages=True), b),
    )
    assert not np.allclose(plain, recomputed)
    start = ActorCritic(3, 2, (8,), rng=np.random.default_rng(5)).flat
    np.testing.assert_array_equal(_update_with(three, b, lr_factor=0.0), start)  # lr 0: no step
    half = _update_with(three, b, lr_factor=0.5) - start
    full = plain - start
    assert 0 < np.abs(half).sum() < np.abs(full).sum()


def test_linear_schedule_anneals_by_the_budget_spent(monkeypatch):
    import robench.ppo.trainer as trainer

    factors = []
    real = trainer.update

    def spy(*args, **kwargs):
        factors.append(kwargs["lr_factor"])
        return real(*args, **kwargs)

    monkeypatch.setattr(trainer, "update", spy)
    from robench.budget import Budget

    task = robench.make_task("inverted-pendulum")
    cfg = PPOConfig(steps_per_iteration=0, lr_schedule="linear")
    train(task, make_method("dr-g", {"episodes_per_round": 2}), cfg, Budget("iterations", 4), 0)
    np.testing.assert_allclose(factors, [1.0, 0.75, 0.5, 0.25])
    factors.clear()
    train(
        task,
        make_method("dr-g", {"episodes_per_round": 2}),
        PPOConfig(),
        Budget("iterations", 2),
        0,
    )
    assert factors == [1.0, 1.0]


def test_advantages_standardised_per_minibatch():
    b = _batch([[1.0] * 6, [2.0] * 5], [0.0, 0.7])
    full = PPOConfig(n_epochs=2, minibatch_size=0)
    # one minibatch is the whole batch: the two scopes are the same update
    np.testing.assert_allclose(
        _update_with(full, b),
        _update_with(dataclasses.replace(full, advantage_norm="minibatch"), b),
        rtol=1e-12,
        atol=1e-15,
    )
    small = PPOConfig(n_epochs=2, minibatch_size=3)
    assert not np.allclose(
        _update_with(small, b),
        _update_with(dataclasses.replace(small, advantage_norm="minibatch"), b),
    )
