"""Physics by magnitude at the out-of-range test set's extremes (issue 15): density 500 and
1500, friction 0.2 and 1.4, Reacher's links of radius 0.004 and 0.071 and length 0.085 and 0.145.
The same checks as tests/test_tasks.py makes inside the ranges, and short random-action episodes
at the four outer corners (stepped on after a fall) that must stay finite and free of
MuJoCo's instability warnings."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import robench

ALL = ["hopper", "half-cheetah", "walker2d", "ant", "humanoid", "reacher"]
LOCOMOTION = [t for t in ALL if t != "reacher"]


def _outer(name):
    return robench.make_task(name).test_set("out-of-range").box


def test_the_extremes_are_the_issues_values():
    assert (_outer("hopper").low.tolist(), _outer("hopper").high.tolist()) == (
        [500.0, 0.2],
        [1500.0, 1.4],
    )
    assert (_outer("reacher").low.tolist(), _outer("reacher").high.tolist()) == (
        [0.004, 0.085],
        [0.071, 0.145],
    )


@pytest.mark.parametrize("name", LOCOMOTION)
def test_total_mass_at_the_density_extremes(name):
    task = robench.make_task(name)
    plain = gym.make(task.plain_gym_id, **task.plain_gym_kwargs).unwrapped.model
    env = task.make_env()
    for density, ratio in ((500.0, 0.5), (1500.0, 1.5)):
        env.reset(seed=0, options={"params": {"density": density, "friction": 0.8}})
        model = env.unwrapped.model
        assert model.body_mass.sum() / plain.body_mass.sum() == pytest.approx(ratio, rel=1e-12)
        moving = plain.body_inertia > 0
        np.testing.assert_allclose(
            model.body_inertia[moving] / plain.body_inertia[moving], ratio, rtol=1e-12
        )
    env.close()


@pytest.mark.parametrize("name", LOCOMOTION)
@pytest.mark.parametrize("mu", [0.2, 1.4])
def test_floor_contacts_have_the_extreme_friction(name, mu):
    env = robench.make_task(name).make_env()
    env.reset(seed=1, options={"params": {"density": 1000.0, "friction": mu}})
    env.action_space.seed(1)
    model = env.unwrapped.model
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    assert floor >= 0 and model.geom_friction[floor, 0] == mu
    seen = 0
    for _ in range(60):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        data = env.unwrapped.data
        for c in data.contact[: data.ncon]:
            if floor in (c.geom1, c.geom2):
                assert c.friction[0] == mu  # what MuJoCo uses: max of the two geoms, both μ
                seen += 1
        if term or trunc:
            break
    assert seen > 0, "no floor contact happened: the test checked nothing"
    env.close()


@pytest.mark.parametrize("size", [0.004, 0.071])
@pytest.mark.parametrize("length", [0.085, 0.145])
def test_reacher_builds_and_reaches_at_the_extremes(size, length):
    env = robench.make_task("reacher").make_env()
    params = {"body_size": size, "body_length": length}
    _, info = env.reset(seed=0, options={"params": params})
    assert info["params"] == params
    model, data = env.unwrapped.model, env.unwrapped.data
    for link in ("link0", "link1"):
        assert model.geom(link).size[0] == pytest.approx(size, abs=1e-15)
    data.qpos[:2] = 0.0
    mujoco.mj_forward(model, data)
    reach = np.linalg.norm(data.body("fingertip").xpos - data.body("body0").xpos)
    assert reach == pytest.approx(2 * length)
    volume = np.pi * size**2 * length + 4 / 3 * np.pi * size**3
    assert model.body("body0").mass[0] == pytest.approx(1000 * volume, rel=1e-9)
    env.reset(seed=0, options={"params": params})
    env.action_space.seed(0)
    for _ in range(50):
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        assert np.isfinite(obs).all() and np.isfinite(r)
    assert trunc and not term
    env.close()


@pytest.mark.parametrize("name", ALL)
def test_random_episodes_at_the_outer_corners_stay_sane(name):
    task = robench.make_task(name)
    corners = task.test_set("out-of-range").box.corners()
    assert len(corners) == 4
    env = task.make_unwrapped()  # no time limit: step on past a fall, where contacts pile up
    for params in corners:
        env.reset(seed=3, options={"params": params})
        env.action_space.seed(3)
        data = env.data
        for _ in range(200):
            obs, r, _, _, _ = env.step(env.action_space.sample())
            assert np.isfinite(obs).all() and np.isfinite(r), (params, obs)
            assert np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()
        warned = {
            mujoco.mjtWarning(i).name: int(w.number)
            for i, w in enumerate(data.warning)
            if w.number > 0
        }
        assert not warned, (params, warned)
    env.close()
