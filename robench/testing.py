"""A contract kit for plugin authors: what a method and a task must guarantee the core.

Call these from your own pytest; each raises :class:`ContractError` (an ``AssertionError``)
naming the broken promise::

    from robench.testing import check_method, check_task

    def test_my_method():
        check_method("worst-half", task="hopper", config={"episodes_per_round": 8})

    def test_my_task():
        check_task("gravity-hopper")

robench runs the same kit over its six methods and seven tasks (``tests/test_contracts.py``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["ContractError", "check_method", "check_task", "check_task_hooks"]


class ContractError(AssertionError):
    """A plugin breaks a promise the core relies on."""


def _require(ok: bool, message: str) -> None:
    if not ok:
        raise ContractError(message)


def _task(task):
    from robench.api import make_task

    return make_task(task) if isinstance(task, str) else task


def _episodes(plan: list[dict[str, float]], rng: np.random.Generator, equal: bool = False):
    from robench.method import Episode

    out, start = [], 0
    for i, params in enumerate(plan):
        ret = 1.0 if equal else float(rng.normal(100.0, 50.0))
        length = int(rng.integers(10, 200))
        out.append(Episode(dict(params), ret, length, bool(rng.random() < 0.5), i, start, ret / 10))
        start += length
    return out


def check_method(
    name: str, task: Any = "inverted-pendulum", config: Mapping[str, Any] | None = None
) -> None:
    """Check a registered method against the core's contract on ``task``.

    - ``plan`` returns a non-empty list of parameter dicts with exactly the task's parameter
      names, every value inside the task's box, and as many as ``episodes_per_plan`` says;
    - the same seed gives the same plan;
    - ``weigh`` returns one finite weight >= 0 per episode, in plan order, not all zero, for
      varied returns and for equal ones, over one plan and over two plans in a row;
    - ``state_dict`` is JSON-ready and round-trips: a fresh instance given it plans as the
      original does from then on.
    """
    from robench.method import make_method

    task = _task(task)
    config = dict(config or {})

    def fresh():
        m = make_method(name, config)
        m.setup(task, np.random.default_rng(0))
        return m

    m = fresh()
    plan = m.plan(np.random.default_rng(1), 0)
    _require(
        isinstance(plan, list) and len(plan) > 0, f"{name}: plan() must return a non-empty list"
    )
    names = set(task.space.names)
    for p in plan:
        _require(
            isinstance(p, Mapping) and set(p) == names,
            f"{name}: every planned params dict needs exactly {sorted(names)}, got {p!r}",
        )
    x = np.array([task.space.to_array(p) for p in plan])
    _require(
        bool(task.space.contains(x).all()), f"{name}: plan() returned parameters outside the box"
    )
    _require(
        m.episodes_per_plan == len(plan),
        f"{name}: episodes_per_plan is {m.episodes_per_plan} but plan() returned {len(plan)}",
    )
    again = fresh().plan(np.random.default_rng(1), 0)
    _require(again == plan, f"{name}: the same seed must give the same plan")
    rng = np.random.default_rng(2)
    two_rounds = plan + m.plan(np.random.default_rng(3), 0)
    for eps in (_episodes(plan, rng), _episodes(plan, rng, equal=True), _episodes(two_rounds, rng)):
        m.progress = 0.6
        w = np.asarray(m.weigh(eps, 3), dtype=float)
        _require(w.shape == (len(eps),), f"{name}: weigh() must return one weight per episode")
        _require(
            bool(np.isfinite(w).all()), f"{name}: weigh() returned a weight that is not finite"
        )
        _require(bool((w >= 0).all()), f"{name}: weigh() returned a negative weight")
        _require(bool((w > 0).any()), f"{name}: weigh() dropped every episode")
    state = m.state_dict()
    try:
        json.dumps(state)
    except (TypeError, ValueError):
        raise ContractError(f"{name}: state_dict() must be JSON-ready data") from None
    twin = fresh()
    twin.load_state_dict(json.loads(json.dumps(state)))
    _require(
        twin.plan(np.random.default_rng(4), 1) == m.plan(np.random.default_rng(4), 1),
        f"{name}: after load_state_dict(state_dict()) the method must plan as the original",
    )


def _rollout(env, seed: int, params, steps: int) -> np.ndarray:
    options = None if params is None else {"params": params}
    obs, _ = env.reset(seed=seed, options=options)
    rng = np.random.default_rng(seed)
    trace = [obs]
    for _ in range(steps):
        obs, _, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        trace.append(obs)
        if term or trunc:
            break
    return np.array(trace, dtype=float)


def _physics(env) -> np.ndarray | None:
    """The physical constants of a MuJoCo env's model (masses, inertias, friction, geometry),
    flattened; None for an env without a MuJoCo model."""
    model = getattr(env.unwrapped, "model", None)
    names = ("body_mass", "body_inertia", "geom_friction", "geom_size", "body_pos", "geom_pos")
    if model is None:
        return None
    return np.concatenate([np.ravel(getattr(model, n)) for n in names if hasattr(model, n)])


def check_task_hooks(task: Any) -> None:
    """The hooks the core calls on a task (:class:`robench.task.Task`) are there and answer
    in their declared types, before any env is stepped:

    - it is a :class:`~robench.task.Task` and implements every required hook
      (:data:`robench.task.REQUIRED_HOOKS`: ``make_unwrapped``);
    - ``make_unwrapped()`` gives a Gymnasium env with Box observation and action spaces;
    - ``make_stepper(n)`` gives None or a stepper of ``n`` slots with those spaces
      (:class:`robench.stepping.Stepper`);
    - ``test_sets()`` is a non-empty mapping of names to distributions.
    """
    import gymnasium as gym

    from robench.task import Task

    task = _task(task)
    _require(isinstance(task, Task), f"{task!r} is not a robench.Task")
    problem = task.contract_problem()
    _require(problem is None, str(problem))
    env = task.make_unwrapped()
    try:
        _require(isinstance(env, gym.Env), f"{task.name}: make_unwrapped() must return a gym.Env")
        for space in ("observation_space", "action_space"):
            _require(
                isinstance(getattr(env, space, None), gym.spaces.Box),
                f"{task.name}: the env's {space} must be a gymnasium.spaces.Box",
            )
    finally:
        env.close()
    stepper = task.make_stepper(2)
    if stepper is not None:
        try:
            for name in ("reset", "step", "close", "observation_space", "action_space"):
                _require(
                    hasattr(stepper, name), f"{task.name}: make_stepper(n)'s stepper lacks {name}"
                )
            _require(stepper.n == 2, f"{task.name}: make_stepper(2) must have 2 slots")
        finally:
            stepper.close()
    sets = task.test_sets()
    _require(
        isinstance(sets, Mapping) and len(sets) > 0,
        f"{task.name}: test_sets() must be a non-empty mapping of names to distributions",
    )


def check_task(task: Any, steps: int = 40) -> None:
    """Check a task against the core's contract.

    - its hooks are there and answer in their declared types (:func:`check_task_hooks`);
    - ``reset(options={"params": p})`` applies ``p`` and reports it in ``info["params"]``, for
      the box's centre and a draw from D;
    - with no params the env is the plain one (``plain_gym_id``, when the task names one):
      the same seed and actions give the same observations;
    - Gymnasium's ``check_env`` passes;
    - each parameter has a measurable effect: moving it from its low to its high value (the
      others at the centre) changes the trajectory of a fixed seed and action sequence, or,
      for a parameter a short rollout does not reach (friction before anything slides), the
      physical constants of the MuJoCo model;
    - its test sets (:meth:`robench.task.Task.test_sets`): ``in-range`` is D, every set is over
      exactly the task's parameters, and a draw from each resets like any params.
    """
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env

    task = _task(task)
    check_task_hooks(task)
    env = task.make_unwrapped()
    try:
        draws = task.space.to_dicts(task.dist.sample(np.random.default_rng(0), 1))
        for p in (task.space.center(), *draws):
            _, info = env.reset(seed=0, options={"params": p})
            got = info.get("params") if isinstance(info, dict) else None
            _require(
                isinstance(got, Mapping)
                and all(math.isclose(got.get(k, math.nan), v, rel_tol=1e-9) for k, v in p.items()),
                f"{task.name}: reset(options={{'params': {p}}}) must report them in info['params']",
            )
        plain_id = task.plain_gym_id
        if plain_id:
            plain = gym.make(plain_id, **task.plain_gym_kwargs).unwrapped
            a, b = _rollout(env, 5, None, steps), _rollout(plain, 5, None, steps)
            plain.close()
            _require(
                a.shape == b.shape and np.allclose(a, b, rtol=0, atol=1e-12),
                f"{task.name}: with no params the env must be the plain {plain_id}",
            )
        check_env(env, skip_render_check=True)
        _check_test_sets(task, env)
        centre = task.space.center()
        for param in task.space.params:
            lo_params, hi_params = (
                {**centre, param.name: param.low},
                {**centre, param.name: param.high},
            )
            lo, hi = _rollout(env, 7, lo_params, steps), _rollout(env, 7, hi_params, steps)
            n = min(len(lo), len(hi))
            moved = len(lo) != len(hi) or not np.array_equal(lo[:n], hi[:n])
            if not moved:  # a parameter may act only in states a short rollout never meets
                # (friction before a robot slides): then its physics must change
                env.reset(seed=7, options={"params": lo_params})
                a = _physics(env)
                env.reset(seed=7, options={"params": hi_params})
                b = _physics(env)
                moved = a is not None and (a.shape != b.shape or not np.array_equal(a, b))
            _require(
                moved,
                f"{task.name}: {param.name} from {param.low:g} to {param.high:g} changes "
                "neither the trajectory nor the physics",
            )
    finally:
        env.close()


def _check_test_sets(task, env) -> None:
    from robench.task import IN_RANGE

    sets = task.test_sets()
    _require(
        sets.get(IN_RANGE) is task.dist,
        f"{task.name}: test set {IN_RANGE!r} must be the task's D (task.dist)",
    )
    for name, dist in sets.items():
        _require(
            tuple(dist.box.names) == tuple(task.space.names),
            f"{task.name}: test set {name!r} must be over exactly {list(task.space.names)}",
        )
        (p,) = dist.box.to_dicts(dist.sample(np.random.default_rng(0), 1))
        _, info = env.reset(seed=0, options={"params": p})
        got = info.get("params") if isinstance(info, dict) else None
        _require(
            isinstance(got, Mapping)
            and all(math.isclose(got.get(k, math.nan), v, rel_tol=1e-9) for k, v in p.items()),
            f"{task.name}: a draw {p} of test set {name!r} must reset and be reported",
        )
