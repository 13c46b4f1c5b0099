"""The advantage rules of the weighted update (``ppo.advantage_norm``), by hand and by their
effect: the weighted rule keeps the weighted advantages centred, the group rule standardises each
block or cluster on its own, and with equal or 0/1 weights every rule is today's to the bit."""

from __future__ import annotations

import numpy as np
import pytest

from robench.ppo.config import AdvantageRule, PPOConfig
from robench.ppo.network import LOG_2PI, ActorCritic
from robench.ppo.rollout import Batch, Episode
from robench.ppo.update import make_optimizer, prepare, update
from robench.record import migrate_ppo
from robench.spec import ppo_id_fields


def test_weighted_rule_by_hand():
    """adv (0, 2, 4), weights (2, 1, 1): μ_w = 6/4 = 1.5, σ_w² = (2·2.25 + 0.25 + 6.25)/4 =
    11/4, and the weights rescaled to mean 1 are (1.5, 0.75, 0.75)."""
    adv, w = np.array([0.0, 2.0, 4.0]), np.array([2.0, 1.0, 1.0])
    _, out = prepare(adv, w, True, "weighted")
    sigma = np.sqrt(11 / 4) + 1e-8
    np.testing.assert_allclose(out, np.array([-1.5, 0.5, 2.5]) / sigma * [1.5, 0.75, 0.75])
    assert abs(out.sum()) < 1e-12  # the weighted mean of the advantages is 0
    # today's rule: (−√1.5, 0, √1.5) · (1.5, 0.75, 0.75) sums to −0.75·√1.5 < 0
    _, batch = prepare(adv, w, True, "batch")
    assert batch.sum() == pytest.approx(-0.75 * np.sqrt(1.5), rel=1e-6)


def test_group_rule_by_hand():
    adv = np.array([1.0, 3.0, 10.0, 20.0, 7.0])
    groups = np.array([0, 0, 1, 1, 2])
    _, out = prepare(adv, np.ones(5), True, "group", groups)
    # each group standardised on its own: (1, 3) and (10, 20) → (−1, 1); a lone sample → 0
    want = [-1 / (1 + 1e-8), 1 / (1 + 1e-8), -5 / (5 + 1e-8), 5 / (5 + 1e-8), 0.0]
    np.testing.assert_allclose(out, want, rtol=1e-15)
    # with group-constant weights the weighted advantages sum to 0 too
    _, out = prepare(adv, np.array([5.0, 5.0, 1.0, 1.0, 2.0]), True, "group", groups)
    assert abs(out.sum()) < 1e-12


@pytest.mark.parametrize(
    "weights",
    [
        np.ones(40),
        np.full(40, 0.3),
        np.r_[np.ones(25), np.zeros(15)],
        np.r_[np.zeros(10), np.full(30, 2.0)],
    ],
    ids=["ones", "equal", "zero-one", "zero-two"],
)
def test_equal_and_zero_one_weights_give_the_batch_rule_exactly(weights):
    adv = np.random.default_rng(3).normal(size=40) * 5 + 1
    want = prepare(adv, weights, True, "batch")
    for rule, groups in (("weighted", None), ("group", None)):
        got = prepare(adv, weights, True, rule, groups)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])


def test_an_unknown_rule_is_refused():
    with pytest.raises(ValueError, match="batch, weighted or group"):
        prepare(np.arange(3.0), np.ones(3), True, "median")
    with pytest.raises(ValueError, match="advantage_norm must be"):
        PPOConfig(advantage_norm="median")
    with pytest.raises(ValueError, match="cannot be per minibatch"):
        migrate_ppo({"advantage_norm": "weighted", "advantage_scope": "minibatch"})


# the three keys that ids have always hashed, for each value of the one knob
LEGACY = {
    None: {"normalize_advantage": True, "advantage_scope": "batch"},
    "batch": {"normalize_advantage": True, "advantage_scope": "batch", "advantage_norm": "batch"},
    "weighted": {
        "normalize_advantage": True,
        "advantage_scope": "batch",
        "advantage_norm": "weighted",
    },
    "group": {"normalize_advantage": True, "advantage_scope": "batch", "advantage_norm": "group"},
    "minibatch": {"normalize_advantage": True, "advantage_scope": "minibatch"},
    "none": {"normalize_advantage": False, "advantage_scope": "batch"},
}


@pytest.mark.parametrize("norm", list(LEGACY))
def test_the_id_keeps_the_keys_ids_have_always_hashed_and_a_record_reads_them_back(norm):
    config = PPOConfig(advantage_norm=norm)
    d = ppo_id_fields(config)
    keys = ("normalize_advantage", "advantage_scope", "advantage_norm")
    assert {k: d[k] for k in keys if k in d} == LEGACY[norm]
    assert PPOConfig.from_dict(migrate_ppo(d)) == config
    # the config's own form: one key per knob, read back as it is
    assert PPOConfig.from_dict(config.to_dict()) == config
    assert not set(keys[:2]) & set(config.to_dict())
    # the replaced keys alone, as an older record wrote them, mean the same
    assert PPOConfig.from_dict(migrate_ppo(dict(LEGACY[norm]))).advantage_norm == norm


def test_the_replaced_keys_map_once_in_the_record_migration():
    assert migrate_ppo({"normalize_advantage": False})["advantage_norm"] == "none"
    minibatch = {"advantage_scope": "minibatch", "advantage_norm": "batch"}
    assert migrate_ppo(minibatch)["advantage_norm"] == "minibatch"
    with pytest.raises(ValueError, match="advantage_scope"):
        migrate_ppo({"advantage_scope": "episode"})
    # the config itself reads only its own keys, and says what replaced an old one
    with pytest.raises(ValueError, match="advantage_norm replaced it: write advantage_norm: none"):
        PPOConfig.from_dict({"normalize_advantage": False})


def test_an_unset_rule_enters_no_trial_id():
    assert "advantage_norm" not in ppo_id_fields(PPOConfig())
    assert ppo_id_fields(PPOConfig(advantage_norm="group"))["advantage_norm"] == "group"


def _entropy_change(rule: str, seed: int) -> float:
    """One update on a batch with one bad episode (advantages around −1, weight 100) among
    nine good ones (around +0.25, weight 1), actions drawn from the policy itself: the k = 21
    situation in miniature. Returns how much the policy's entropy changed (Σ log-std)."""
    rng = np.random.default_rng(seed)
    act_dim, n_eps, length = 6, 10, 100
    net = ActorCritic(3, act_dim, (8,), rng=np.random.default_rng(1), dtype="float64")
    obs = rng.normal(size=(n_eps * length, 3))
    z = rng.normal(size=(n_eps * length, act_dim))
    log_std = net.params["log_std"]
    actions = net.mean(obs) + np.exp(log_std) * z
    logp = -0.5 * (z**2).sum(-1) - (log_std.sum() + 0.5 * act_dim * LOG_2PI)
    episodes = [Episode({}, 0.0, length, True, i, i * length) for i in range(n_eps)]
    episode_id = np.repeat(np.arange(n_eps), length)
    batch = Batch(
        episodes,
        obs,
        obs,
        actions,
        logp,
        net.value(obs),
        np.zeros(n_eps * length),
        episode_id,
        np.zeros(n_eps),
    )
    adv = np.where(episode_id == 0, -1.0, 0.25) + 0.5 * rng.normal(size=n_eps * length)
    weights = np.where(episode_id == 0, 100.0, 1.0)
    before = float(log_std.sum())
    config = PPOConfig(n_epochs=10, minibatch_size=64, ent_coef=0.0, actor_lr=1e-3)
    update(
        net,
        make_optimizer(net, config),
        batch,
        adv,
        np.zeros_like(adv),
        weights,
        config,
        np.random.default_rng(seed),
        rule=AdvantageRule(rule),
        groups=episode_id,
    )
    return float(net.params["log_std"].sum()) - before


def test_a_heavily_weighted_bad_episode_does_not_raise_the_entropy():
    """Under today's rule the weighted advantages have a negative mean, which pushes
    probability away from every sampled action: the Gaussian's log-std grows (measured here:
    +0.133 on average over 8 batches). Centred under the weights (+0.007) or per episode group
    (−0.023) the same updates leave it where it was, up to the noise of the sampled actions."""
    change = {
        rule: np.mean([_entropy_change(rule, seed) for seed in range(8)])
        for rule in ("batch", "weighted", "group")
    }
    assert change["batch"] > 0.05, change
    assert change["weighted"] < 0.25 * change["batch"], change
    assert change["group"] < 0.25 * change["batch"], change


def test_the_uor_methods_default_to_the_weighted_rule_as_their_version_1():
    """The ablation's choice (benchmarks/results/uor_ablation.md) is each UOR method's own
    default, under a bumped method version, since it changes their numbers."""
    import json
    from pathlib import Path

    from robench.method import make_method

    golden = Path(__file__).parent / "golden" / "core-v0"
    for name in ("db-uor", "df-uor"):
        cls = type(make_method(name, {}))
        assert (cls.advantage_norm, cls.version) == ("weighted", 1)
        v0 = json.loads((golden / f"{name}-v0.json").read_text())["trials"]
        v1 = json.loads((golden / f"{name}-v1.json").read_text())["trials"]
        # every task of the retired version differs (v1 has tasks added since: Ant v1)
        assert set(v0) <= set(v1) and all(v0[t] != v1[t] for t in v0)
