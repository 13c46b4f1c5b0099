"""Each method's rule on crafted episodes, and a smoke run of every registered method."""

import math

import numpy as np
import pytest
from robench.tasks.mujoco import MujocoTask, _density_friction_box

import robench
from robench import metrics
from robench.budget import Budget
from robench.method import Method, make_method
from robench.params import TruncatedNormal
from robench.ppo.config import PPOConfig
from robench.ppo.rollout import Episode
from robench.ppo.trainer import train
from robench.registry import methods

HOPPER = robench.make_task("hopper")


def episodes(returns, params=None, scaled=None, lengths=None):
    """Crafted episodes in plan order; ``scaled``: their returns on the normalised reward scale
    (default: the raw returns), ``lengths``: their sample counts (default 10)."""
    params = params or [HOPPER.space.center()] * len(returns)
    scaled = returns if scaled is None else scaled
    lengths = lengths or [10] * len(returns)
    return [
        Episode(dict(p), float(r), n, True, i, scaled_ret=float(s))
        for i, (r, p, s, n) in enumerate(zip(returns, params, scaled, lengths))
    ]


def setup(name, **config):
    m = make_method(name, config)
    m.setup(HOPPER, np.random.default_rng(0))
    return m


# --- DR ------------------------------------------------------------------------------------
@pytest.mark.parametrize("name,dist", [("dr-u", "uniform"), ("dr-g", "dist")])
def test_dr_samples_its_distribution_with_weight_one(name, dist):
    m = setup(name, episodes_per_round=4000)
    x = np.array([HOPPER.space.to_array(p) for p in m.plan(np.random.default_rng(0), 0)])
    assert HOPPER.space.contains(x).all()
    if dist == "uniform":
        assert x[:, 0].std() == pytest.approx(500 / math.sqrt(12), rel=0.05)
    else:
        assert x[:, 0].std() == pytest.approx(500 / 6, rel=0.08)
    np.testing.assert_array_equal(m.weigh(episodes([3.0, -1.0, 7.0]), 5), [1, 1, 1])


# --- EPOpt ---------------------------------------------------------------------------------
def test_epopt_keeps_the_epsilon_percentile_after_warmup():
    m = setup("epopt", epsilon=0.1, warmup_fraction=0.3)
    returns = np.random.default_rng(0).permutation(np.arange(1.0, 21.0))  # 1..20 shuffled
    eps = episodes(returns)
    m.progress = 0.29  # warm-up: ε = 1 while less than 30% of the budget is spent
    np.testing.assert_array_equal(m.weigh(eps, 2), np.ones(20))
    m.progress = 0.3
    kept = m.weigh(eps, 3)
    assert sorted(returns[kept > 0]) == [1.0, 2.0]  # ceil(0.1 × 20) worst
    # the warm-up is a share of the budget, not of iterations: the iteration number is ignored
    m.progress = 0.5
    np.testing.assert_array_equal(m.weigh(eps, 0), kept)
    # ties at the percentile are all kept: "at or below"
    m = setup("epopt", epsilon=0.25, warmup_fraction=0.0)
    np.testing.assert_array_equal(m.weigh(episodes([5.0, 1.0, 1.0, 3.0]), 0), [0, 1, 1, 0])
    m = setup("epopt", epsilon=0.5, warmup_fraction=0.0)
    np.testing.assert_array_equal(m.weigh(episodes([4.0, 1.0, 3.0, 2.0]), 0), [0, 1, 0, 1])


def test_epopt_warmup_must_leave_most_of_the_run_to_epsilon():
    with pytest.raises(ValueError, match=r"warmup_fraction: must be in \[0, 0.5\)"):
        make_method("epopt", {"warmup_fraction": 0.5})
    with pytest.raises(ValueError, match="did you mean 'warmup_fraction'"):
        make_method("epopt", {"warmup_iterations": 10})


def test_epopt_in_training_selects_after_the_warmup():
    # a 6-iteration run at 0.3 warm-up: iterations at progress 0, 1/6 keep all, then ε acts
    res = train(
        HOPPER,
        make_method("epopt", {"episodes_per_round": 10, "epsilon": 0.2, "warmup_fraction": 0.3}),
        PPOConfig(steps_per_iteration=0, num_envs=4),
        Budget("iterations", 6),
        seed=0,
    )
    np.testing.assert_allclose(res.curve["progress"], np.arange(6) / 6)
    np.testing.assert_array_equal(res.curve["kept_fraction"], [1, 1, 0.2, 0.2, 0.2, 0.2])


# --- MRPO ----------------------------------------------------------------------------------
def test_mrpo_kappa_rule_by_hand():
    m = setup("mrpo", worst_fraction=0.2, kappa0=100.0, kappa_final=100.0)
    # 5 episodes: the worst 20% is one episode (return 0 at friction 0.5, density 1000).
    d = lambda f: {"density": 1000.0, "friction": f}  # noqa: E731
    params = [d(0.5), d(0.56), d(0.8), d(1.1), d(0.62)]
    returns = [0.0, 5.0, 50.0, 59.0, 30.0]
    # normalised L1 distance to the worst: |Δf| / 0.6 -> 0.1, 0.5, 1.0, 0.2
    # keep j if R_j − 100·d > 0:  5 − 10 < 0 no; 50 − 50 = 0 no (strict); 59 − 100 no;
    # 30 − 20 = 10 > 0 yes
    np.testing.assert_array_equal(m.weigh(episodes(returns, params), 0), [1, 0, 0, 0, 1])
    # with a smaller κ more episodes pass the bound
    m2 = setup("mrpo", worst_fraction=0.2, kappa0=40.0, kappa_final=40.0)
    np.testing.assert_array_equal(m2.weigh(episodes(returns, params), 0), [1, 1, 1, 1, 1])


def test_mrpo_compares_returns_on_the_normalized_reward_scale():
    # raw returns differ by hundreds, so κ·d ≤ 2κ would drop nothing; on the normalised scale
    # (here raw / 100) an episode that beats the worst by less than κ × distance is dropped
    m = setup("mrpo", worst_fraction=0.25, kappa0=1.0, kappa_final=1.0)
    d = lambda f: {"density": 1000.0, "friction": f}  # noqa: E731
    params = [d(0.5), d(0.8), d(1.1), d(0.56)]  # distances to the worst: 0.5, 1.0, 0.1
    raw = [100.0, 140.0, 300.0, 105.0]
    scaled = [r / 100 for r in raw]  # 1.0, 1.4, 3.0, 1.05: gains 0.4 < 0.5, 2.0 > 1.0, 0.05 < 0.1
    np.testing.assert_array_equal(m.weigh(episodes(raw, params, scaled), 0), [1, 0, 1, 0])
    with pytest.raises(ValueError, match="normalised reward scale"):
        m.weigh([Episode(p, r, 10, True, i) for i, (p, r) in enumerate(zip(params, raw))], 0)


def test_mrpo_kappa_grows_with_the_budget_spent():
    m = setup("mrpo", kappa0=1.0, kappa_final=16.0)
    assert m.kappa(0.0) == 1.0 and m.kappa(1.0) == pytest.approx(16.0)
    assert m.kappa(0.5) == pytest.approx(4.0) and m.kappa(0.25) == pytest.approx(2.0)
    m.progress = 0.75
    assert m.kappa() == pytest.approx(8.0)
    with pytest.raises(ValueError, match="kappa_final: must be finite and >= kappa0"):
        make_method("mrpo", {"kappa0": 2.0, "kappa_final": 1.0})


# --- DB-UOR --------------------------------------------------------------------------------
def test_db_uor_plan_covers_every_block_once():
    m = setup("db-uor", k=1.0, blocks=100)
    plan = m.plan(np.random.default_rng(0), 0)
    x = np.array([HOPPER.space.to_array(p) for p in plan])
    assert len(plan) == 100
    assert sorted(m.blocks.index_of(x).tolist()) == list(range(100))


@pytest.mark.parametrize("k", [0.0, 1.0, 21.0])
def test_db_uor_block_weights_are_rank_weights_of_block_masses(k):
    m = setup("db-uor", k=k, blocks=16)
    plan = m.plan(np.random.default_rng(0), 0)
    returns = np.random.default_rng(1).normal(size=16)
    block, w = m.block_weights(episodes(returns, plan))
    order = np.argsort(returns)
    expected = np.empty(16)
    expected[order] = metrics.rank_weights(m.blocks.masses[order], k)
    np.testing.assert_allclose(w, expected, rtol=0, atol=1e-15)
    # episode weights: a block's weight shared by its episodes
    np.testing.assert_allclose(m.weigh(episodes(returns, plan), 0), w[block])
    # the block-weighted returns are E_k of the blocks under D
    assert np.dot(w, returns) == pytest.approx(metrics.uor(returns, k, masses=m.blocks.masses))


def test_db_uor_averages_repeated_episodes_of_a_block():
    m = setup("db-uor", k=1.0, blocks=4, episodes_per_block=2)
    plan = m.plan(np.random.default_rng(0), 0)
    assert len(plan) == 8
    returns = [1.0, 3.0, 10.0, 10.0, -5.0, 5.0, 7.0, 9.0]  # block means 2, 10, 0, 8
    block, w = m.block_weights(episodes(returns, plan))
    expected = np.empty(4)
    order = np.argsort([2.0, 10.0, 0.0, 8.0])
    expected[order] = metrics.rank_weights(m.blocks.masses[order], 1.0)
    np.testing.assert_allclose(w, expected)
    np.testing.assert_allclose(m.weigh(episodes(returns, plan), 0), w[block] / 2)


# --- DF-UOR --------------------------------------------------------------------------------
def test_df_uor_cluster_weights_are_integrals_over_equal_slices():
    m = setup("df-uor", k=1.0, n1=4, n2=3, correlation=0.9)
    plan = m.plan(np.random.default_rng(0), 0)
    assert len(plan) == 12
    # cluster means: 5, 1, 9, 3 -> ranks 3, 1, 4, 2
    returns = [4, 5, 6, 0, 1, 2, 9, 9, 9, 3, 3, 3]
    cluster, w = m.cluster_weights(episodes(returns, plan))
    # ∫ 2(1−x) over [0,¼], [¼,½], [½,¾], [¾,1] = 7/16, 5/16, 3/16, 1/16 from worst to best
    np.testing.assert_allclose(w, [3 / 16, 7 / 16, 1 / 16, 5 / 16])
    np.testing.assert_allclose(m.weigh(episodes(returns, plan), 0), w[cluster] / 3)
    for j in range(4):
        integral = (1 - j / 4) ** 2 - (1 - (j + 1) / 4) ** 2
        assert sorted(w, reverse=True)[j] == pytest.approx(integral)


def test_df_uor_plan_is_the_environments_drifting_stream():
    m = setup("df-uor", n1=50, n2=40, correlation=0.95)
    x = np.array([HOPPER.space.to_array(p) for p in m.plan(np.random.default_rng(0), 0)])
    assert np.corrcoef(x[:-1, 1], x[1:, 1])[0, 1] > 0.85  # consecutive params are close
    assert x[:, 1].mean() == pytest.approx(0.8, abs=0.05)


class _NoDensity(TruncatedNormal):
    """D that may be *sampled* (through its quantile function) but never evaluated."""

    def pdf(self, x):
        raise AssertionError("read the density of D")

    def cdf(self, x):
        raise AssertionError("read the CDF of D")

    def mass(self, low, high):
        raise AssertionError("read the mass of D")

    @property
    def marginals(self):
        raise AssertionError("read the marginals of D")


def _hidden_d_task():
    task = MujocoTask(
        "hidden-d-pendulum",
        "InvertedPendulum",
        "gymnasium.envs.mujoco.inverted_pendulum_v5:InvertedPendulumEnv",
        _density_friction_box(),
        1000,
        "test task",
    )
    task.dist = _NoDensity.centred(task.space)
    return task


def test_df_uor_never_reads_the_density_or_cdf():
    task = _hidden_d_task()
    res = train(
        task,
        make_method("df-uor", {"n1": 4, "n2": 2}),
        PPOConfig(steps_per_iteration=0),
        400,
        seed=0,
    )
    assert res.env_steps >= 400
    # the guard has teeth: DB-UOR needs D's masses and trips it
    with pytest.raises(AssertionError, match="mass of D"):
        make_method("db-uor", {"blocks": 4}).setup(task, np.random.default_rng(0))


# --- every registered method -----------------------------------------------------------------
SMOKE_CONFIG = {
    "dr-u": {"episodes_per_round": 4},
    "dr-g": {"episodes_per_round": 4},
    "epopt": {"episodes_per_round": 8, "warmup_fraction": 0.3},
    "mrpo": {"episodes_per_round": 8},
    "db-uor": {"blocks": 4},
    "df-uor": {"n1": 4, "n2": 2},
}


def test_the_six_methods_are_registered():
    assert set(SMOKE_CONFIG) <= set(methods.names())


@pytest.mark.parametrize("name", methods.names())
def test_every_method_trains(name):
    m = make_method(name, SMOKE_CONFIG.get(name, {}))
    assert isinstance(m, Method)
    res = train(HOPPER, m, PPOConfig(steps_per_iteration=300), 900, seed=1)
    assert res.env_steps >= 900 and len(res.curve) >= 2
    assert res.curve["kept_fraction"].between(0, 1).all()
    if m.uses_k:
        assert m.k == 1.0


def test_bad_method_config_is_explained():
    with pytest.raises(ValueError, match="did you mean 'epsilon'"):
        make_method("epopt", {"epsilon_": 0.1})
    with pytest.raises(ValueError, match=r"epsilon: must be in \(0, 1\], got 1.5"):
        make_method("epopt", {"epsilon": 1.5})
    with pytest.raises(ValueError, match="k: must be a finite number >= 0"):
        make_method("db-uor", {"k": -1})
    with pytest.raises(ValueError, match="is not a perfect square"):
        make_method("db-uor", {"blocks": 50}).setup(HOPPER, np.random.default_rng(0))


# --- UOR options from the authors' code ------------------------------------------------------
def test_db_uor_jitter_redraws_a_point_inside_each_block_every_plan():
    m = setup("db-uor", blocks=16, episodes_per_block=2)
    rng = np.random.default_rng(0)
    a = np.array([HOPPER.space.to_array(p) for p in m.plan(rng, 0)])
    b = np.array([HOPPER.space.to_array(p) for p in m.plan(rng, 1)])
    block = np.repeat(np.arange(16), 2)
    for x in (a, b):
        assert (x >= m.blocks.low[block]).all() and (x <= m.blocks.high[block]).all()
        np.testing.assert_array_equal(m.blocks.index_of(x), block)
    assert not np.allclose(a, b)  # a new point every plan
    fixed = setup("db-uor", blocks=16, jitter=False)
    x = np.array([HOPPER.space.to_array(p) for p in fixed.plan(rng, 0)])
    np.testing.assert_allclose(x, fixed.blocks.centers)


def test_db_uor_blocks_come_from_plan_order_across_rounds():
    # two rounds of a 4-block plan in one iteration: episode 5 is block 1 of the second round,
    # whatever point it ran at
    m = setup("db-uor", k=1.0, blocks=4)
    rng = np.random.default_rng(0)
    plan = m.plan(rng, 0) + m.plan(rng, 0)
    returns = [1.0, 3.0, 10.0, 10.0, 3.0, 5.0, 0.0, 8.0]  # block means 2, 4, 5, 9
    block, w = m.block_weights(episodes(returns, plan))
    np.testing.assert_array_equal(block, [0, 1, 2, 3, 0, 1, 2, 3])
    expected = np.empty(4)
    order = np.argsort([2.0, 4.0, 5.0, 9.0])
    expected[order] = metrics.rank_weights(m.blocks.masses[order], 1.0)
    np.testing.assert_allclose(w, expected)


def test_uor_loss_average_per_group_divides_by_the_groups_samples():
    # DF-UOR, 2 clusters of 2: cluster 0 has episodes of 10 and 30 steps, cluster 1 of 20 and 20
    returns, lengths = [0.0, 2.0, 5.0, 7.0], [10, 30, 20, 20]  # cluster means 1 (worst), 6
    w = np.array([3 / 4, 1 / 4])  # ∫ 2(1−x) over [0, ½] and [½, 1]
    per_episode = setup("df-uor", k=1.0, n1=2, n2=2)
    np.testing.assert_allclose(
        per_episode.weigh(episodes(returns, lengths=lengths), 0), [w[0] / 2] * 2 + [w[1] / 2] * 2
    )
    per_group = setup("df-uor", k=1.0, n1=2, n2=2, loss_average="group")
    ew = per_group.weigh(episodes(returns, lengths=lengths), 0)
    np.testing.assert_allclose(ew, [w[0] / 40] * 2 + [w[1] / 40] * 2)
    # each cluster's samples carry exactly its weight w_j in the loss
    np.testing.assert_allclose([ew[0] * 10 + ew[1] * 30, ew[2] * 20 + ew[3] * 20], w)
    with pytest.raises(ValueError, match="loss_average: must be one of episode, group"):
        make_method("db-uor", {"loss_average": "block"})


def test_df_uor_stream_keeps_a_cluster_near_constant_and_its_law_is_d():
    # Assumption 5: the n2 = 10 parameters of a cluster are close. At the default correlation
    # their spread (RMS within-cluster std) is at most 0.2 of D's std, per parameter.
    from scipy import stats

    cfg = make_method("df-uor").config
    assert cfg.correlation == 0.99 and cfg.n2 == 10
    stream = HOPPER.stream(cfg.correlation)
    x = stream.draw(np.random.default_rng(0), 200_000)
    clusters = x.reshape(-1, 10, 2)
    d_std = HOPPER.dist.sample(np.random.default_rng(1), 200_000).std(axis=0)
    spread = np.sqrt((clusters.std(axis=1) ** 2).mean(axis=0)) / d_std
    assert (spread <= 0.2).all(), spread
    assert spread == pytest.approx([0.18, 0.18], abs=0.02)  # the latent-scale value, 0.180
    from robench.params import DriftingStream

    assert DriftingStream.within_window_spread(0.99, 10) == pytest.approx(0.1799, abs=1e-4)
    assert DriftingStream.within_window_spread(0.0, 10) == pytest.approx(np.sqrt(0.9))
    # i.i.d. clusters would be spread almost like D itself
    iid = HOPPER.stream(0.0).draw(np.random.default_rng(2), 20_000).reshape(-1, 10, 2)
    assert (np.sqrt((iid.std(axis=1) ** 2).mean(axis=0)) / d_std > 0.9).all()
    # the long-run law is still D: thinned to near-independent draws, a KS test against D
    thin = x[::500]
    ref = HOPPER.dist.sample(np.random.default_rng(3), 20_000)
    for j in range(2):
        assert stats.ks_2samp(thin[:, j], ref[:, j]).pvalue > 0.01


def test_mrpo_selects_in_a_real_hopper_run():
    # on raw returns the κ·d penalty (≤ 2κ) was dwarfed by return gaps of hundreds and MRPO
    # kept 95-99.8% of episodes (first mini run); on the normalised scale it selects
    res = train(
        HOPPER,
        make_method("mrpo", {"episodes_per_round": 16}),
        PPOConfig(steps_per_iteration=0),
        8000,
        seed=0,
    )
    assert res.curve["kept_fraction"].mean() < 0.6
    assert (res.curve["kept_fraction"] >= 2 / 16).all()  # the worst 10% (2 of 16) always kept
    assert (res.curve["kept_fraction"] < 1).all()
