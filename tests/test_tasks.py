"""Physics by magnitude: what each parameter does to each robot's model."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import robench
from robench._gym import GYM_NAMES

ALL = ["hopper", "half-cheetah", "walker2d", "ant", "humanoid", "reacher"]
LOCOMOTION = [t for t in ALL if t != "reacher"]


def _run(env, seed, steps, params=None):
    options = None if params is None else {"params": params}
    obs, info = env.reset(seed=seed, options=options)
    env.action_space.seed(seed)
    out = [obs]
    rewards = []
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            obs, info = env.reset(options=options)
            out.append(obs)
    return np.array(out), np.array(rewards), info


@pytest.mark.parametrize("name", LOCOMOTION)
def test_density_scales_mass_and_inertia(name):
    task = robench.make_task(name)
    env = task.make_env()
    env.reset(seed=0, options={"params": {"density": 1250.0, "friction": 0.8}})
    heavy_mass = env.unwrapped.model.body_mass.copy()
    heavy_inertia = env.unwrapped.model.body_inertia.copy()
    env.reset(seed=0, options={"params": {"density": 750.0, "friction": 0.8}})
    light_mass = env.unwrapped.model.body_mass.copy()
    light_inertia = env.unwrapped.model.body_inertia.copy()
    assert heavy_mass.sum() / light_mass.sum() == pytest.approx(1250 / 750, rel=1e-9, abs=0)
    moving = light_mass > 0
    np.testing.assert_allclose(heavy_mass[moving] / light_mass[moving], 1250 / 750, rtol=1e-9)
    has_inertia = light_inertia > 0
    np.testing.assert_allclose(
        heavy_inertia[has_inertia] / light_inertia[has_inertia], 1250 / 750, rtol=1e-9
    )
    # ρ = 1000 is the nominal model's mass exactly
    plain = gym.make(task.plain_gym_id, **task.plain_gym_kwargs).unwrapped.model
    env.reset(options={"params": {"density": 1000.0}})
    np.testing.assert_allclose(env.unwrapped.model.body_mass, plain.body_mass, rtol=1e-12)


@pytest.mark.parametrize("name", LOCOMOTION)
@pytest.mark.parametrize("mu", [0.5, 0.8, 1.1])
def test_every_contact_has_the_set_friction(name, mu):
    env = robench.make_task(name).make_env()
    env.reset(seed=1, options={"params": {"density": 1000.0, "friction": mu}})
    env.action_space.seed(1)
    seen = 0
    for _ in range(60):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        data = env.unwrapped.data
        if data.ncon:
            np.testing.assert_allclose(data.contact.friction[: data.ncon, 0], mu, rtol=0, atol=0)
            seen += data.ncon
        if term or trunc:
            break
    assert seen > 0, "no contact happened: the test checked nothing"
    assert (env.unwrapped.model.geom_friction[:, 0] == mu).all()  # floor included


def test_plain_friction_differs_from_any_single_value():
    # Why a set μ = 0.8 is not the plain env: Hopper carries three values (docstring).
    plain = gym.make("Hopper-v5").unwrapped.model
    assert sorted(set(np.round(plain.geom_friction[:, 0], 6))) == [0.9, 1.0, 2.0]


@pytest.mark.parametrize("size,length", [(0.008, 0.1), (0.029, 0.115), (0.05, 0.13)])
def test_reacher_geometry(size, length):
    env = robench.make_task("reacher").make_env()
    _, info = env.reset(seed=0, options={"params": {"body_size": size, "body_length": length}})
    assert info["params"] == {"body_size": size, "body_length": length}
    model, data = env.unwrapped.model, env.unwrapped.data
    for link in ("link0", "link1"):
        assert model.geom(link).size[0] == pytest.approx(size, abs=1e-15)
    # arm straight: the fingertip sits two link lengths from the root
    data.qpos[:2] = 0.0
    mujoco.mj_forward(model, data)
    root = data.body("body0").xpos
    assert np.linalg.norm(data.body("fingertip").xpos - root) == pytest.approx(2 * length)
    # any pose: each link spans exactly the set length
    data.qpos[:2] = [0.7, -1.9]
    mujoco.mj_forward(model, data)
    elbow = data.body("body1").xpos
    assert np.linalg.norm(elbow - root) == pytest.approx(length)
    assert np.linalg.norm(data.body("fingertip").xpos - elbow) == pytest.approx(length)
    # the links' mass follows the geometry: capsule volume × density 1000
    volume = np.pi * size**2 * length + 4 / 3 * np.pi * size**3
    assert model.body("body0").mass[0] == pytest.approx(1000 * volume, rel=1e-9)


def test_reacher_has_no_contacts():
    env = robench.make_task("reacher").make_env({"body_size": 0.05, "body_length": 0.13})
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(50):
        env.step(env.action_space.sample())
        assert env.unwrapped.data.ncon == 0


@pytest.mark.parametrize("name", ALL)
def test_params_persist_through_the_episode_and_change_at_reset(name):
    task = robench.make_task(name)
    env = task.make_env()
    a, b = task.space.corners()[0], task.space.corners()[-1]
    _, info = env.reset(seed=0, options={"params": a})
    assert info["params"] == a
    model_a = (env.unwrapped.model.body_mass.copy(), env.unwrapped.model.geom_size.copy())
    env.action_space.seed(0)
    for _ in range(20):
        _, _, term, trunc, info = env.step(env.action_space.sample())
        assert info["params"] == a
        np.testing.assert_array_equal(env.unwrapped.model.body_mass, model_a[0])
        np.testing.assert_array_equal(env.unwrapped.model.geom_size, model_a[1])
        if term or trunc:
            break
    _, info = env.reset(options={"params": b})
    assert info["params"] == b
    changed = not np.array_equal(env.unwrapped.model.body_mass, model_a[0])
    assert changed
    # a reset without params returns to the env's own (construction) params: here, the plain env
    _, info = env.reset()
    assert info["params"] == {}
    plain = gym.make(task.plain_gym_id, **task.plain_gym_kwargs).unwrapped.model
    np.testing.assert_array_equal(env.unwrapped.model.body_mass, plain.body_mass)


@pytest.mark.parametrize("name", ALL)
def test_no_params_is_exactly_the_plain_v5_env(name):
    task = robench.make_task(name)
    obs_r, rew_r, _ = _run(task.make_env(), seed=3, steps=120)
    obs_p, rew_p, _ = _run(gym.make(task.plain_gym_id, **task.plain_gym_kwargs), seed=3, steps=120)
    np.testing.assert_array_equal(obs_r, obs_p)
    np.testing.assert_array_equal(rew_r, rew_p)


@pytest.mark.parametrize("name", ALL)
def test_parameters_change_the_dynamics(name):
    task = robench.make_task(name)
    env = task.make_env()
    obs_a, _, _ = _run(env, seed=3, steps=30, params=task.space.corners()[0])
    obs_b, _, _ = _run(env, seed=3, steps=30, params=task.space.corners()[-1])
    n = min(len(obs_a), len(obs_b))  # a different episode length is a difference too
    assert len(obs_a) != len(obs_b) or not np.allclose(obs_a[:n], obs_b[:n])


@pytest.mark.parametrize("name", ALL)
def test_check_env_plain_centre_and_corners(name):
    task = robench.make_task(name)
    for params in [None, task.space.center(), *task.space.corners()]:
        env = task.make_unwrapped(params)
        check_env(env, skip_render_check=True)
        env.close()


@pytest.mark.parametrize("name", ALL)
def test_gymnasium_make(name):
    task = robench.make_task(name)
    assert GYM_NAMES[name] == task.gym_name
    # written out, not derived from the task: Ant is at version 1 (no contact forces)
    assert task.gym_id == f"robench/{GYM_NAMES[name]}-v{1 if name == 'ant' else 0}"
    centre = task.space.center()
    env = gym.make(task.gym_id, **centre)
    assert env.spec.max_episode_steps == task.max_episode_steps
    _, info = env.reset(seed=0)
    assert info["params"] == centre


def test_bad_params_are_explained():
    task = robench.make_task("hopper")
    env = task.make_env()
    with pytest.raises(KeyError, match="did you mean 'density'"):
        env.reset(options={"params": {"densty": 900.0}})
    with pytest.raises(ValueError, match="finite and > 0"):
        env.reset(options={"params": {"friction": -1}})
    with pytest.raises(ValueError, match="must be a number"):
        task.make_env({"friction": "high"})


def test_distributions_are_the_papers():
    hop = robench.make_task("hopper")
    assert hop.dist.mean == (1000.0, 0.8)
    assert hop.dist.std == pytest.approx((500 / 6, 0.1))
    assert hop.uniform.box == hop.space
    reacher = robench.make_task("reacher")
    # Table 1 erratum fixed: body length N(0.115, 0.005²), not N(0.015, ...)
    assert reacher.dist.mean == pytest.approx((0.029, 0.115))
    assert reacher.dist.std == pytest.approx((0.007, 0.005))
    for name in ALL:
        t = robench.make_task(name)
        x = t.dist.sample(np.random.default_rng(0), 200)
        assert t.space.contains(x).all()


def test_a_known_mujoco_warning_is_logged_once_and_not_shown(capfd, caplog):
    """Half Cheetah's v5 XML uses the deprecated settotalmass, which MuJoCo 4 warns about at
    every compile: robench logs it once at DEBUG and shows it to no one (issue 37: it came amid
    `robench check -w`'s lines), and the model is the one MuJoCo compiles."""
    import logging

    import mujoco
    import numpy as np
    from robench.tasks import mujoco as tasks_mujoco

    task = robench.make_task("half-cheetah")
    tasks_mujoco._WARNED.clear()
    with caplog.at_level(logging.DEBUG, logger="robench.mujoco"):
        envs = [task.make_unwrapped() for _ in range(3)]
    err = capfd.readouterr().err
    assert "settotalmass" not in err, err
    logged = [r for r in caplog.records if "settotalmass" in r.getMessage()]
    assert [r.levelno for r in logged] == [logging.DEBUG]
    assert mujoco.get_mju_user_warning() is not None
    plain = mujoco.MjModel.from_xml_path(envs[0].fullpath)  # the warning handler changes no mass
    np.testing.assert_array_equal(envs[0]._nominal["body_mass"], plain.body_mass)


def test_any_other_mujoco_warning_is_still_shown_once(caplog):
    import logging

    import mujoco
    from robench.tasks import mujoco as tasks_mujoco

    robench.make_task("hopper").make_unwrapped()  # installs the handler
    tasks_mujoco._WARNED.discard("a new warning")
    with caplog.at_level(logging.DEBUG, logger="robench.mujoco"):
        for _ in range(3):
            mujoco.get_mju_user_warning()("a new warning")
    shown = [r for r in caplog.records if "a new warning" in r.getMessage()]
    assert [r.levelno for r in shown] == [logging.WARNING]


def test_ant_v1_observes_positions_and_velocities_without_contact_cost():
    """Ant v1 is Gymnasium v4's default Ant on the v5 model: 27 numbers (qpos[2:], qvel), and
    a reward without contact cost: healthy + forward − ctrl, checked on a hand-built step."""
    task = robench.make_task("ant")
    assert task.version == 1 and task.id == "ant-v1"
    env = task.make_env()
    assert env.observation_space.shape == (27,)
    obs, _ = env.reset(seed=2)
    u = env.unwrapped
    np.testing.assert_array_equal(obs, np.concatenate((u.data.qpos[2:], u.data.qvel)))
    before = u.data.body(u._main_body).xpos[:2].copy()
    action = np.full(8, 0.5)
    _, reward, _, _, info = env.step(action)
    x_velocity = (u.data.body(u._main_body).xpos[0] - before[0]) / u.dt
    assert info["reward_contact"] == 0.0
    want = (x_velocity * 1.0 + 1.0) - 0.5 * np.sum(np.square(action))
    assert reward == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_ant_v0_is_still_built_for_its_stored_trials():
    """Version 0 (v5's default observation, contact forces and contact cost) stays buildable
    by its id, so a stored ant-v0 trial is evaluated on what it trained on."""
    old = robench.make_task("ant-v0")
    assert old.version == 0 and old.id == "ant-v0"
    assert old.make_env().observation_space.shape == (105,)
    assert robench.make_task("ant").at_version(0) is old
    assert robench.make_task("hopper-v0") is robench.make_task("hopper")
    with pytest.raises(KeyError, match="has no version 3 here"):
        robench.make_task("ant-v3")
    assert gym.make("robench/Ant-v0").observation_space.shape == (105,)


def test_a_store_of_ant_v0_trials_runs_reports_and_evaluates(tmp_path):
    """A suite may pin an older task version (``ant-v0``); its trials keep v0's ids and
    105-number observation, report, and are evaluated on v0 again, not on the current Ant."""
    import json

    from typer.testing import CliRunner

    from robench.cli import app
    from robench.study.scoring import trial_of

    suite = tmp_path / "old.yaml"
    suite.write_text(
        "name: ant-old\ntasks: [ant-v0]\nmethods: {dr-u: {episodes_per_round: 2}}\n"
        "seeds: [1]\nbudget: {env_steps: 1200}\n"
        "ppo: {defaults: {steps_per_iteration: 0, num_envs: 2, n_epochs: 1}}\n"
        "evaluation: {test_size: 2, grid_cells: 0}\n"
    )
    results = tmp_path / "results"
    runner = CliRunner()
    ran = runner.invoke(app, ["run", str(suite), "--results", str(results), "--workers", "1"])
    assert ran.exit_code == 0, ran.output
    (trial_dir,) = [p.parent for p in (results / "ant-old").glob("*/DONE")]
    spec = json.loads((trial_dir / "trial.json").read_text())["spec"]
    assert spec["task"] == "ant-v0"
    trial = trial_of(trial_dir)
    assert trial.task.id == "ant-v0" and trial.id == trial_dir.name
    assert trial.task.make_env().observation_space.shape == (105,)
    report = runner.invoke(app, ["report", "--results", str(results)])
    assert report.exit_code == 0, report.output
    assert "│ DR-U   │ " in report.output and "┃ Ant ┃" in report.output
    # evaluated again on v0 (v1's 27-number observation would not fit its policy), exactly
    scored = runner.invoke(app, ["evaluate", str(trial_dir), "--format", "json"])
    assert scored.exit_code == 0, scored.output
    (row,) = json.loads(scored.stdout)
    assert row["task"] == "ant-v0"
    own = json.loads((trial_dir / "trial.json").read_text())["test_sets"]["in-range"]
    assert {m: row["sets"]["in-range"][m] for m in own} == own
