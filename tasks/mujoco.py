"""The six parametric MuJoCo robots of the UOR-RL paper, on Gymnasium MuJoCo v5.

Ranges and distributions are the paper's (Table 1 for D, Table 4 for the uniform training
distribution): density ρ ∈ [750, 1250] with D = N(1000, 83.3²), friction μ ∈ [0.5, 1.1] with
D = N(0.8, 0.1²), both truncated to the range; for Reacher, body size ∈ [0.008, 0.05] with
N(0.029, 0.007²) and body length ∈ [0.1, 0.13] with N(0.115, 0.005²).

**Reacher erratum.** Table 1 prints Reacher's body length as N(0.015, 0.005²), whose mean lies
far outside its own range [0.1, 0.13]. Every other row of the table has mean = range midpoint and
std = range / 6, so the intended mean is 0.115; robench uses it.

**How parameters act** (applied at ``reset`` from the nominal model cached at construction):

- density: every body's mass *and* inertia are multiplied by ρ / 1000 (a relative scale: the v5
  XMLs do not use density 1000, e.g. Ant's is 5 and HalfCheetah normalises its total mass),
  then ``mujoco.mj_setConst`` recomputes the derived constants before the env's ``reset_model``.
- friction: the sliding friction of *all* geoms, floor included, is set to μ. MuJoCo takes the
  larger of the two geoms' values at a contact, so setting only the robot would leave the floor
  in charge; with every geom at μ each contact has friction μ exactly.
- Reacher body size / length: the radius of both links, and the length of both links (the
  fingertip sits at the end of the second link, so a straight arm reaches 2 × length). The model
  is rebuilt from the XML with ``mujoco.MjSpec``, so link masses and inertias follow the geometry.

With no params an env is exactly the plain v5 env (same seed and actions give the same
observations and rewards). Note that a set friction differs from the plain env even at μ = 0.8,
because the plain envs carry several values (see each task's description).
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Mapping
from typing import Any

from robench.params import Box, Param, TruncatedNormal, Uniform
from robench.task import LearningNote, Task

__all__ = [
    "MujocoTask",
    "ant",
    "half_cheetah",
    "hopper",
    "humanoid",
    "inverted_pendulum",
    "reacher",
    "walker2d",
]

DENSITY = Param("density", 750.0, 1250.0, "kg/m³", "scales every body's mass and inertia by ρ/1000")
FRICTION = Param("friction", 0.5, 1.1, "", "sliding friction of every geom, floor included")
BODY_SIZE = Param("body_size", 0.008, 0.05, "m", "radius of both arm links")
BODY_LENGTH = Param("body_length", 0.1, 0.13, "m", "length of both arm links")

NOMINAL_DENSITY = 1000.0


def _parametric_class(base: type) -> type:
    """A subclass of a Gymnasium MuJoCo env whose ``reset`` takes ``options={"params": ...}``.

    A subclass rather than a wrapper: ``env.unwrapped`` is the parametric env itself (so
    ``check_env`` sees it whole) and ``step`` costs one extra dict assignment, nothing more.
    """
    return _PARAMETRIC_CACHE.setdefault(
        base, type(f"Parametric{base.__name__}", (_ParametricMixin, base), {})
    )


_PARAMETRIC_CACHE: dict[type, type] = {}


class _ParametricMixin:
    """Applies task parameters to a MuJoCo env at reset. Mixed in before the v5 env class."""

    def __init__(self, task: MujocoTask, params: Mapping[str, float] | None, **kwargs: Any):
        super().__init__(**kwargs)
        self._task = task
        self._default_params = task.check_params(params)
        self._nominal_model = self.model
        self._nominal_data = self.data
        self._nominal = {
            "body_mass": self.model.body_mass.copy(),
            "body_inertia": self.model.body_inertia.copy(),
            "geom_friction": self.model.geom_friction.copy(),
        }
        self._applied: dict[str, float] = {}  # what the model currently carries ({} = nominal)
        self._episode_params: dict[str, float] = {}

    @property
    def params(self) -> dict[str, float]:
        """The parameters of the current episode (``{}``: the plain env)."""
        return dict(self._episode_params)

    def set_params(self, params: Mapping[str, float] | None) -> dict[str, float]:
        """Make ``params`` (None: the env's defaults) the current episode's, editing the model
        only when they differ from what it carries; returns the checked params. The first
        half of :meth:`reset`, and what a batched stepper's own reset calls."""
        params = self._default_params if params is None else self._task.check_params(params)
        if params != self._applied:
            self._task.apply(self, params)
            self._applied = dict(params)
        self._episode_params = dict(params)
        return params

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        params = self.set_params((options or {}).get("params"))
        obs, info = super().reset(seed=seed, options=options)
        info["params"] = dict(params)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        # a fresh dict each call: users may keep and modify what an env returns (check_env)
        info["params"] = dict(self._episode_params)
        return obs, reward, terminated, truncated, info


class MujocoTask(Task):
    """A Gymnasium MuJoCo v5 robot with physical parameters.

    Args:
        name: Registry name.
        gym_name: The Gymnasium id stem (``"Hopper"``); the plain env is ``{gym_name}-v5`` and
            robench registers ``robench/{gym_name}-v{version}``.
        env_class: ``"module:Class"`` of the v5 env, imported on first ``make_env``.
        space: The parameter box.
        max_episode_steps: The v5 step limit.
        description: One line, including the plain env's friction values.
        version: Task version.
        terminates_early: False for robots whose episodes always run to the step limit.
        kernel: Name of the batched step kernel in :mod:`robench.tasks.mujoco_batch`
            (``KERNELS``) that steps this robot for the rollout core; None: Gymnasium's own
            ``step`` (a task built on another XML or env class must not reuse a kernel that
            does not match it).
        env_kwargs: Keywords of the v5 env that make this version what it is (Ant v1:
            ``include_cfrc_ext_in_observation=False``); a caller's own keywords win.
        older: Earlier versions robench still builds (:meth:`Task.older_versions`), each a
            task of the same name, so that stored trials of them are evaluated as they ran.
        learning: What the committed learning checks measured it to learn
            (:meth:`Task.learning_notes`).
    """

    def __init__(
        self,
        name: str,
        gym_name: str,
        env_class: str,
        space: Box,
        max_episode_steps: int,
        description: str,
        version: int = 0,
        terminates_early: bool = True,
        kernel: str | None = None,
        env_kwargs: Mapping[str, Any] | None = None,
        older: tuple[MujocoTask, ...] = (),
        learning: tuple[LearningNote, ...] = (),
    ) -> None:
        super().__init__(
            name,
            version,
            space,
            uniform=Uniform(space),
            dist=TruncatedNormal.centred(space),
            max_episode_steps=max_episode_steps,
            description=description,
            terminates_early=terminates_early,
            label=gym_name,
        )
        self.gym_name = gym_name
        self.env_class = env_class
        self.kernel = kernel
        self.env_kwargs = dict(env_kwargs or {})
        for task in older:
            if task.name != name or task.version >= self.version:
                raise ValueError(f"task {name!r}: {task.id} is not an older version of it")
        self._older = tuple(older)
        self._learning = tuple(learning)

    def older_versions(self) -> tuple[MujocoTask, ...]:
        return self._older

    def learning_notes(self) -> tuple[LearningNote, ...]:
        return self._learning

    @property
    def gym_id(self) -> str:
        """The id under which ``gymnasium.make`` builds this task."""
        return f"robench/{self.gym_name}-v{self.version}"

    @property
    def plain_gym_id(self) -> str:
        """The unmodified Gymnasium env this task wraps (built with :attr:`env_kwargs`)."""
        return f"{self.gym_name}-v5"

    @property
    def plain_gym_kwargs(self) -> dict[str, Any]:
        """:attr:`env_kwargs`: the plain env of this version is v5's built with them."""
        return dict(self.env_kwargs)

    def _base_class(self) -> type:
        module, _, cls = self.env_class.partition(":")
        return getattr(importlib.import_module(module), cls)

    def make_unwrapped(self, params: Mapping[str, float] | None = None, **kwargs: Any):
        """The parametric env without a time limit (what the rollout core steps)."""
        route_mujoco_warnings()
        kwargs = {**self.env_kwargs, **kwargs}
        return _parametric_class(self._base_class())(self, params, **kwargs)

    def make_stepper(self, n: int, **kwargs: Any):
        """``n`` parametric envs stepped as one batch by the robot's kernel (equal to
        Gymnasium's ``step`` to float64 round-off; see :mod:`robench.tasks.mujoco_batch`),
        or Gymnasium's own ``step`` when the task has no kernel."""
        from robench.tasks.mujoco_batch import make_stepper

        from robench.stepping import GymStepper

        envs = [self.make_unwrapped(**kwargs) for _ in range(n)]
        return make_stepper(envs, self.kernel) or GymStepper(envs)

    def make_env(self, params: Mapping[str, float] | None = None, **kwargs: Any):
        """A parametric env truncated at the task's step limit.

        Args:
            params: Default parameters of every episode, e.g. ``{"density": 900.0}``; a
                ``reset(options={"params": ...})`` overrides them for that episode. ``None``: the
                plain v5 env.
            **kwargs: Passed to the v5 env (``render_mode``, ``frame_skip``, …).
        """
        from gymnasium.wrappers import TimeLimit

        return TimeLimit(self.make_unwrapped(params, **kwargs), self.max_episode_steps)

    def apply(self, env: Any, params: Mapping[str, float]) -> None:
        """Set ``params`` on ``env``'s model, starting from its nominal values."""
        import mujoco

        model, nominal = env.model, env._nominal
        scale = params.get("density", NOMINAL_DENSITY) / NOMINAL_DENSITY
        model.body_mass[:] = nominal["body_mass"] * scale
        model.body_inertia[:] = nominal["body_inertia"] * scale
        model.geom_friction[:] = nominal["geom_friction"]
        if "friction" in params:
            model.geom_friction[:, 0] = params["friction"]
        mujoco.mj_setConst(model, env.data)


_WARNED: set[str] = set()


KNOWN_WARNINGS = ("'settotalmass' is deprecated",)
"""MuJoCo warnings about Gymnasium's own XML that robench knows and that need nothing of the
user: logged at DEBUG, not shown. Half Cheetah's v5 XML sets its total mass with the
``settotalmass`` compiler attribute, which MuJoCo 4 deprecates; calling ``mj_setTotalmass``
instead might move Half Cheetah's numbers in round-off, and no golden file covers Half Cheetah
to prove it would not, so the XML stays as Gymnasium ships it."""


def route_mujoco_warnings() -> None:
    """Log each MuJoCo warning once per process (logger ``robench.mujoco``) instead of
    printing it at every compile: a known one (:data:`KNOWN_WARNINGS`) at DEBUG, any other at
    WARNING, which Python shows on stderr when no logging is set up.

    MuJoCo 4 warns that Half Cheetah's v5 XML uses the deprecated ``settotalmass`` each time
    the model is compiled: hundreds of identical lines in a study's log, and one amid the
    lines of ``robench check -w``. A warning handler changes no number (MuJoCo's physics and
    its ``data.warning`` counters are untouched); it only decides what is said."""
    import logging

    import mujoco

    log = logging.getLogger("robench.mujoco")

    def once(message: str) -> None:
        if message not in _WARNED:
            _WARNED.add(message)
            known = any(text in message for text in KNOWN_WARNINGS)
            log.log(logging.DEBUG if known else logging.WARNING, "MuJoCo warning: %s", message)

    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(once)


class ReacherTask(MujocoTask):
    """Reacher: the parameters change geometry, so the model is rebuilt rather than edited."""

    def apply(self, env: Any, params: Mapping[str, float]) -> None:
        import mujoco

        if not params:
            env.model, env.data = env._nominal_model, env._nominal_data
        else:
            model = _reacher_model(
                env.fullpath, params.get("body_size", 0.01), params.get("body_length", 0.1)
            )
            # A new MjData costs more than the compile (~0.4 ms): reuse the env's own when the
            # new geometry has the same sizes (it always has; reset's mj_resetData clears it,
            # and tests/test_stepping.py checks the episode is the one a fresh MjData gives).
            data = getattr(env, "_geometry_data", None)
            if data is None or not _same_layout(data.model, model):
                data = mujoco.MjData(model)
                env._geometry_data = data
            env.model, env.data = model, data
        # The renderer holds the model it was built with; point it at the current one.
        renderer = env.mujoco_renderer
        if renderer.model is not env.model:
            renderer.close()
            renderer.model, renderer.data = env.model, env.data


@functools.lru_cache(maxsize=512)
def _reacher_model(xml_path: str, body_size: float, body_length: float):
    """Compile Reacher with both links of radius ``body_size`` and length ``body_length``.

    Cached: a test set or DB-UOR's blocks reuse the same few hundred geometries. MjModel is
    only read by the envs (MjData carries the state), so sharing one compiled model is safe.
    """
    spec = _reacher_spec(xml_path)  # parsed once; recompiling an edited spec is exact
    for link in ("link0", "link1"):
        geom = spec.geom(link)
        geom.fromto = [0.0, 0.0, 0.0, body_length, 0.0, 0.0]
        geom.size = [body_size, 0.0, 0.0]
    spec.body("body1").pos = [body_length, 0.0, 0.0]
    spec.body("fingertip").pos = [body_length, 0.0, 0.0]
    return spec.compile()


@functools.lru_cache(maxsize=8)
def _reacher_spec(xml_path: str):
    import mujoco

    return mujoco.MjSpec.from_file(xml_path)


def _same_layout(a: Any, b: Any) -> bool:
    """Whether an MjData allocated for model ``a`` fits model ``b`` exactly."""
    keys = ("nq", "nv", "nu", "na", "nbody", "ngeom", "nbuffer", "narena", "nsensordata")
    return all(getattr(a, k) == getattr(b, k) for k in keys)


def _density_friction_box() -> Box:
    return Box((DENSITY, FRICTION))


_ENVS = "gymnasium.envs.mujoco"

# Not in the paper: a task PPO solves in a few thousand steps, for smoke tests and CI.
inverted_pendulum = MujocoTask(
    "inverted-pendulum",
    "InvertedPendulum",
    f"{_ENVS}.inverted_pendulum_v5:InvertedPendulumEnv",
    _density_friction_box(),
    1000,
    "cart-pole balance (not in the paper: a quick sanity task); plain v5 friction 1.0",
    kernel="inverted-pendulum",
)

hopper = MujocoTask(
    "hopper",
    "Hopper",
    f"{_ENVS}.hopper_v5:HopperEnv",
    _density_friction_box(),
    1000,
    "one-legged hopper; plain v5 friction: floor 1.0, torso/thigh/leg 0.9, foot 2.0",
    kernel="hopper",
    learning=(
        LearningNote(
            200_000,
            "2207 ± 1102 (6 seeds, 864 to 3554; SB3 1650)",
            "hops forward; some seeds still stumble",
            "benchmarks/results/learning-all-2026-12-16.txt",
        ),
    ),
)
half_cheetah = MujocoTask(
    "half-cheetah",
    "HalfCheetah",
    f"{_ENVS}.half_cheetah_v5:HalfCheetahEnv",
    _density_friction_box(),
    1000,
    "planar cheetah; plain v5 friction: 0.4 on every geom, floor included",
    terminates_early=False,
    kernel="half-cheetah",
    learning=(
        LearningNote(
            200_000,
            "1477 ± 681 (6 seeds, 852 to 2763; SB3 1345)",
            "runs forward, slowly",
            "benchmarks/results/learning-all-2026-12-16.txt",
        ),
        LearningNote(
            8_000_000,
            "7012 ± 1501 (DR-G, E_0 on the in-range test set, 2 seeds, 16 episodes an update)",
            "runs fast",
            "results/reference/reduced-budget",
        ),
    ),
)
walker2d = MujocoTask(
    "walker2d",
    "Walker2d",
    f"{_ENVS}.walker2d_v5:Walker2dEnv",
    _density_friction_box(),
    1000,
    "planar biped; plain v5 friction: floor 0.7, body 0.9, both feet 1.9",
    kernel="walker2d",
    learning=(
        LearningNote(
            1_000_000,
            "4944 ± 696 (3 seeds; SB3 2602)",
            "walks the whole episode",
            "benchmarks/results/learning-all-2026-12-16.txt",
        ),
    ),
)
_ANT_FRICTION = "plain v5 friction: 1.0 on every geom (XML density 5, scaled relatively)"
ant_v0 = MujocoTask(
    "ant",
    "Ant",
    f"{_ENVS}.ant_v5:AntEnv",
    _density_friction_box(),
    1000,
    f"four-legged ant, v5's default observation (105 numbers, contact forces included); "
    f"{_ANT_FRICTION}",
    kernel="ant",
    learning=(
        LearningNote(
            1_000_000,
            "338 ± 34 (3 seeds; SB3 371)",
            "little: it falls or flips early (standing alone earns about 1000)",
            "benchmarks/results/learning-all-2026-12-16.txt",
        ),
    ),
)
# Version 1 observes what Gymnasium v4's default Ant observed: positions and velocities, 27
# numbers, without v5's 78 contact-force numbers (the paper's Roboschool Ant has none either); and,
# as v4 without contact forces, its reward has no contact cost. With them, PPO learns little at
# 10^6 env steps on either side (robench 338, SB3 371); without them Ant walks (docs/learning.md).
# Nothing it computes reads cfrc_ext any more, so it steps on the batched physics.
ant = MujocoTask(
    "ant",
    "Ant",
    f"{_ENVS}.ant_v5:AntEnv",
    _density_friction_box(),
    1000,
    "four-legged ant observing positions and velocities (27 numbers, no contact forces, no "
    f"contact cost: Gymnasium v4's default Ant); {_ANT_FRICTION}",
    version=1,
    kernel="ant-no-contact",
    env_kwargs={"include_cfrc_ext_in_observation": False, "contact_cost_weight": 0.0},
    older=(ant_v0,),
    learning=(
        LearningNote(
            1_000_000,
            "2525 ± 1010 (3 seeds, 1552 to 3568; SB3 1584)",
            "walks, unevenly (standing alone earns about 1000)",
            "benchmarks/results/learning-ant-v1-2026-12-22.txt",
        ),
    ),
)
humanoid = MujocoTask(
    "humanoid",
    "Humanoid",
    f"{_ENVS}.humanoid_v5:HumanoidEnv",
    _density_friction_box(),
    1000,
    "3-D humanoid; plain v5 friction: 1.0 on every geom, floor included",
    kernel="humanoid",
    learning=(
        LearningNote(
            1_000_000,
            "about 500–600: 505 ± 20 (3 seeds, batch advantages; SB3 579); DR-G on D, 6 seeds, "
            "held-out: 500 ± 31 (batch), 472 ± 34 (minibatch)",
            "a policy that stands, then falls (5 a step alive: 500 is about 100 steps)",
            "benchmarks/results/learning-all-2026-12-16.txt, "
            "benchmarks/results/humanoid-advantage-2026-12-22.txt",
        ),
    ),
)
reacher = ReacherTask(
    "reacher",
    "Reacher",
    f"{_ENVS}.reacher_v5:ReacherEnv",
    Box((BODY_SIZE, BODY_LENGTH)),
    50,
    "two-link arm reaching a target; plain v5: link radius 0.01, links 0.1, fingertip at 0.11 "
    "(no contacts, so friction does not apply)",
    terminates_early=False,
    kernel="reacher",
    learning=(
        LearningNote(
            200_000,
            "−4.9 ± 0.5 (6 seeds; SB3 −5.2)",
            "reaches the target, near what PPO is published to reach at 10⁶ to 8 × 10⁶",
            "benchmarks/results/learning-all-2026-12-16.txt",
        ),
    ),
)

PAPER_TASKS = (hopper, half_cheetah, walker2d, ant, humanoid, reacher)
