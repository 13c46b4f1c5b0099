"""Batched stepping of the MuJoCo robots: Gymnasium v5's ``step`` rewritten for a whole batch.

A Gymnasium v5 ``env.step`` spends more time in Python (``is_healthy``, ``state_vector``,
``_get_obs``, the reward terms, the info dict) than in MuJoCo's ``mj_step``. A
:class:`MujocoStepper` keeps the Gymnasium envs (their models, data, parametric physics and
``reset``, noise rules included, are used as they are) and replaces ``step``: the slots'
physics runs in one ``mujoco.batch.Batch`` call or in a loop of ``mj_step`` calls
(:attr:`Kernel.physics`), the few arrays the robot needs (``qpos``, ``qvel``, ``cfrc_ext``, …)
are read into batch arrays, and a :class:`Kernel` computes observations, rewards and
terminations for the batch with numpy, by the same formulas and on the same values as the v5
source (cited per kernel). Where a kernel reproduces its robot's ``reset_model``
(:attr:`Kernel.reset_module`), resets are written straight into the batch too.
``tests/test_stepping.py`` checks every robot against Gymnasium bit for bit, over whole
episodes and with resets mid-batch.

A kernel reads the env's own reward weights and ranges (``env._ctrl_cost_weight``, …), so an
env built with other v5 keyword arguments keeps them; options that change the observation's
layout (``exclude_current_positions_from_observation=False``, …) are not kernelled, and
:func:`make_stepper` falls back to Gymnasium's own ``step`` for them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["KERNELS", "Kernel", "MujocoStepper", "make_stepper", "physics_of"]


class Kernel:
    """One robot's ``step`` for a batch.

    Attributes:
        fields: ``mjData`` arrays copied after each step (each ``(k, *shape)`` in ``g``).
        post_constraint: Whether the robot reads ``cfrc_ext`` (or another quantity that only
            ``mj_rnePostConstraint`` computes), which Gymnasium calls after every ``mj_step``.
    """

    fields: tuple[str, ...] = ("qpos", "qvel")
    post_constraint: bool = False
    physics: str = "batch"
    """How the slots' physics is stepped: ``"batch"``, all slots in one ``mujoco.batch.Batch``
    call (C loops over them; bit-identical to ``mj_step`` per slot, tested per robot), or
    ``"loop"``, one ``mj_step`` call per slot. A robot that reads what ``Batch`` does not
    compute (``cfrc_ext`` needs ``mj_rnePostConstraint``, which ``Batch`` never calls) stays
    on ``"loop"``. This attribute is the one place the choice is made (see
    :func:`physics_of`)."""

    def __init__(self, env: Any) -> None:
        self.dt = float(env.dt)

    @staticmethod
    def supports(env: Any) -> bool:
        """Whether ``env``'s options are the ones this kernel implements."""
        return getattr(env, "_exclude_current_positions_from_observation", True) is True

    reset_module: str | None = None
    """The Gymnasium module whose ``reset_model`` :meth:`reset_state` reproduces (None: the
    robot is reset by Gymnasium's own ``reset``). An env whose ``reset_model`` comes from
    anywhere else (a subclass that overrides it) is reset by Gymnasium."""

    def reset_state(self, env: Any, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``(qpos, qvel)`` of a new episode: ``reset_model``'s draws from ``rng``, the
        generator Gymnasium's ``reset(seed=...)`` would have made (only with
        :attr:`reset_module`)."""
        raise NotImplementedError

    def position(self, g: Mapping[str, np.ndarray], mass: np.ndarray) -> np.ndarray | None:
        """``(k, m)`` coordinates whose change over a step is the reward's velocity (None: the
        reward has no velocity term). ``mass``: ``(k, nbody)`` body masses of each slot."""
        return None

    def compute(
        self,
        g: Mapping[str, np.ndarray],
        actions: np.ndarray,
        before: np.ndarray | None,
        after: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        """``(obs, rewards, terminated)`` of the batch from the copied arrays ``g``."""
        raise NotImplementedError


# ``np.clip`` ends in this ufunc (``numpy/_core/_methods.py``); calling it directly gives the
# same values without the Python wrapper's dispatch
_clip = getattr(getattr(np, "_core", None), "umath", np).clip


def _ctrl_cost(weight: float, actions: np.ndarray) -> np.ndarray:
    # v5: ctrl_cost_weight * np.sum(np.square(action))
    return weight * np.square(actions).sum(axis=1)


class _Planar(Kernel):
    """Hopper, Walker 2d and Half Cheetah (``hopper_v5.py``, ``walker2d_v5.py``,
    ``half_cheetah_v5.py``): ``x_velocity = (qpos[0]_after − qpos[0]_before) / dt`` and
    ``obs = [qpos[1:], qvel]`` (qvel clipped to ±10 for Hopper and Walker 2d)."""

    clip_velocity = True

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.forward_weight = float(env._forward_reward_weight)
        self.ctrl_weight = float(env._ctrl_cost_weight)

    def position(self, g, mass):
        return g["qpos"][:, :1]

    def reset_state(self, env, rng):
        # v5 (hopper, walker2d): init + uniform(-scale, scale) for qpos, then for qvel
        scale = env._reset_noise_scale
        qpos = env.init_qpos + rng.uniform(low=-scale, high=scale, size=env.model.nq)
        qvel = env.init_qvel + rng.uniform(low=-scale, high=scale, size=env.model.nv)
        return qpos, qvel

    def state(self, g: Mapping[str, np.ndarray]) -> np.ndarray:
        """``[qpos[1:], qvel]`` per slot, unclipped: the observation before its clip, and
        what the health checks read."""
        return np.concatenate((g["qpos"][:, 1:], g["qvel"]), axis=1)

    def observe(self, g: Mapping[str, np.ndarray], state: np.ndarray | None = None) -> np.ndarray:
        obs = self.state(g) if state is None else state.copy()
        if self.clip_velocity:  # v5: np.clip(qvel, -10, 10), on the qvel columns only
            velocity = obs[:, g["qpos"].shape[1] - 1 :]
            _clip(velocity, -10.0, 10.0, out=velocity)
        return obs

    def forward(self, actions, before, after) -> np.ndarray:
        x_velocity = (after[:, 0] - before[:, 0]) / self.dt
        return self.forward_weight * x_velocity


class _HealthyPlanar(_Planar):
    """Healthy when every checked column of :meth:`state` lies strictly inside its bounds.

    v5 checks z and the angle (and, for Hopper, every entry of ``state_vector()[2:]``) one by
    one, each against ``min < value < max``. Here each column gets one pair of bounds, the
    tightest of the ranges that check it (``a < x and b < x`` is ``max(a, b) < x``, for NaN
    too: both sides are false), so the test is two comparisons over the whole batch. Columns
    no range checks get infinite bounds only when no range checks them; an unchecked column is
    left out, so a NaN there is ignored as v5 ignores it."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.healthy_reward = float(env._healthy_reward)
        self.terminate = bool(env._terminate_when_unhealthy)
        self.z_range = env._healthy_z_range
        self.angle_range = env._healthy_angle_range
        nq, nv = env.model.nq, env.model.nv
        lo, hi = np.full(nq - 1 + nv, -np.inf), np.full(nq - 1 + nv, np.inf)
        checked = np.zeros(nq - 1 + nv, dtype=bool)
        for columns, (low, high) in self.ranges(nq, nv):
            lo[columns] = np.maximum(lo[columns], low)
            hi[columns] = np.minimum(hi[columns], high)
            checked[columns] = True
        self._columns = np.flatnonzero(checked)
        # the checked columns as one slice when they are contiguous (always, for v5's robots)
        first, last = int(self._columns[0]), int(self._columns[-1]) + 1
        if np.array_equal(self._columns, np.arange(first, last)):
            self._columns = slice(first, last)
        self._lo, self._hi = lo[self._columns], hi[self._columns]

    def ranges(self, nq: int, nv: int) -> list[tuple[slice, tuple[float, float]]]:
        """The v5 health ranges, as columns of :meth:`state` (qpos[1] is column 0)."""
        return [(slice(0, 1), self.z_range), (slice(1, 2), self.angle_range)]

    def healthy(self, state: np.ndarray) -> np.ndarray:
        checked = state[:, self._columns]
        return ((self._lo < checked) & (checked < self._hi)).all(axis=1)

    def compute(self, g, actions, before, after):
        state = self.state(g)
        healthy = self.healthy(state)
        # v5: rewards = forward + healthy_reward * is_healthy; reward = rewards - ctrl_cost
        rewards = self.forward(actions, before, after) + healthy * self.healthy_reward
        reward = rewards - _ctrl_cost(self.ctrl_weight, actions)
        terminated = ~healthy & self.terminate
        return self.observe(g, state), reward, terminated


class HopperKernel(_HealthyPlanar):
    """Hopper v5: healthy when every entry of ``state_vector()[2:]`` lies in
    ``healthy_state_range``, z in ``healthy_z_range`` and the angle in
    ``healthy_angle_range`` (all bounds strict)."""

    reset_module = "gymnasium.envs.mujoco.hopper_v5"

    def __init__(self, env: Any) -> None:
        self.state_range = env._healthy_state_range
        super().__init__(env)

    def ranges(self, nq, nv):
        # state_vector()[2:] is qpos[2:] then qvel: columns 1 onwards of [qpos[1:], qvel]
        return [*super().ranges(nq, nv), (slice(1, nq - 1 + nv), self.state_range)]


class Walker2dKernel(_HealthyPlanar):
    """Walker 2d v5: healthy when z and the angle lie in their ranges (strict bounds)."""

    reset_module = "gymnasium.envs.mujoco.walker2d_v5"


class HalfCheetahKernel(_Planar):
    """Half Cheetah v5: ``reward = forward − ctrl_cost``, never terminates, qvel unclipped."""

    clip_velocity = False
    reset_module = "gymnasium.envs.mujoco.half_cheetah_v5"

    def reset_state(self, env, rng):
        # v5: qpos init + uniform(-scale, scale); qvel init + scale * standard_normal
        scale = env._reset_noise_scale
        qpos = env.init_qpos + rng.uniform(low=-scale, high=scale, size=env.model.nq)
        qvel = env.init_qvel + scale * rng.standard_normal(env.model.nv)
        return qpos, qvel

    def compute(self, g, actions, before, after):
        reward = self.forward(actions, before, after) - _ctrl_cost(self.ctrl_weight, actions)
        return self.observe(g), reward, np.zeros(len(actions), dtype=bool)


class AntKernel(Kernel):
    """Ant v5 (``ant_v5.py``): velocity of the main body's ``xpos``; contact forces
    ``clip(cfrc_ext, contact_force_range)`` in the observation (``[1:]``) and in
    ``contact_cost = weight · Σ clip(cfrc_ext)²``; healthy when the state is finite and
    ``min_z <= qpos[2] <= max_z`` (inclusive bounds, unlike Hopper's)."""

    fields = ("qpos", "qvel", "xpos", "cfrc_ext")
    post_constraint = True
    physics = "loop"

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        body = env._main_body
        self.main_body = body if isinstance(body, int) else int(env.model.body(body).id)
        self.forward_weight = float(env._forward_reward_weight)
        self.ctrl_weight = float(env._ctrl_cost_weight)
        self.contact_weight = float(env._contact_cost_weight)
        self.healthy_reward = float(env._healthy_reward)
        self.terminate = bool(env._terminate_when_unhealthy)
        self.z_range = env._healthy_z_range
        self.force_range = env._contact_force_range

    @staticmethod
    def supports(env: Any) -> bool:
        return Kernel.supports(env) and env._include_cfrc_ext_in_observation is True

    def position(self, g, mass):
        return g["xpos"][:, self.main_body, :2]

    def compute(self, g, actions, before, after):
        k = len(actions)
        qpos, qvel = g["qpos"], g["qvel"]
        forces = np.clip(g["cfrc_ext"], *self.force_range)
        x_velocity = (after[:, 0] - before[:, 0]) / self.dt
        state = np.concatenate((qpos, qvel), axis=1)
        min_z, max_z = self.z_range
        healthy = np.isfinite(state).all(axis=1) & (min_z <= qpos[:, 2]) & (qpos[:, 2] <= max_z)
        contact_cost = self.contact_weight * np.square(forces).reshape(k, -1).sum(axis=1)
        rewards = x_velocity * self.forward_weight + healthy * self.healthy_reward
        costs = _ctrl_cost(self.ctrl_weight, actions) + contact_cost
        obs = np.concatenate((qpos[:, 2:], qvel, forces[:, 1:].reshape(k, -1)), axis=1)
        return obs, rewards - costs, ~healthy & self.terminate


class AntNoContactKernel(AntKernel):
    """Ant v5 built with ``include_cfrc_ext_in_observation=False`` and
    ``contact_cost_weight=0`` (robench's Ant v1, Gymnasium v4's default Ant): ``obs = [qpos[2:],
    qvel]`` and ``reward = forward + healthy − ctrl_cost``. v5 still adds its contact cost,
    ``0 · Σ clip(cfrc_ext)²``, which is 0.0 exactly for the finite forces of a finite state
    (and ``x + 0.0 == x``), so nothing here reads ``cfrc_ext`` and the robot steps on the
    batched physics. v5's ``mj_rnePostConstraint`` writes only force quantities that no state
    reads, so skipping it changes no step."""

    fields = ("qpos", "qvel", "xpos")
    post_constraint = False
    physics = "batch"

    @staticmethod
    def supports(env: Any) -> bool:
        return (
            Kernel.supports(env)
            and env._include_cfrc_ext_in_observation is False
            and float(env._contact_cost_weight) == 0.0
        )

    def compute(self, g, actions, before, after):
        qpos, qvel = g["qpos"], g["qvel"]
        x_velocity = (after[:, 0] - before[:, 0]) / self.dt
        state = np.concatenate((qpos, qvel), axis=1)
        min_z, max_z = self.z_range
        healthy = np.isfinite(state).all(axis=1) & (min_z <= qpos[:, 2]) & (qpos[:, 2] <= max_z)
        rewards = x_velocity * self.forward_weight + healthy * self.healthy_reward
        obs = np.concatenate((qpos[:, 2:], qvel), axis=1)
        return obs, rewards - _ctrl_cost(self.ctrl_weight, actions), ~healthy & self.terminate


class HumanoidKernel(Kernel):
    """Humanoid v5 (``humanoid_v5.py``): velocity of the mass centre
    ``Σ_b m_b xipos_b / Σ_b m_b`` (x, y); ``obs = [qpos[2:], qvel, cinert[1:], cvel[1:],
    qfrc_actuator[6:], cfrc_ext[1:]]``; ``ctrl_cost = weight · Σ ctrl²``; ``contact_cost =
    clip(weight · Σ cfrc_ext², contact_cost_range)``; healthy when ``min_z < qpos[2] < max_z``."""

    fields = ("qpos", "qvel", "xipos", "cinert", "cvel", "qfrc_actuator", "cfrc_ext")
    post_constraint = True
    physics = "loop"

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.forward_weight = float(env._forward_reward_weight)
        self.ctrl_weight = float(env._ctrl_cost_weight)
        self.contact_weight = float(env._contact_cost_weight)
        self.contact_range = env._contact_cost_range
        self.healthy_reward = float(env._healthy_reward)
        self.terminate = bool(env._terminate_when_unhealthy)
        self.z_range = env._healthy_z_range

    @staticmethod
    def supports(env: Any) -> bool:
        flags = (
            "_include_cinert_in_observation",
            "_include_cvel_in_observation",
            "_include_qfrc_actuator_in_observation",
            "_include_cfrc_ext_in_observation",
        )
        return Kernel.supports(env) and all(getattr(env, f) is True for f in flags)

    def position(self, g, mass):
        # v5 mass_center: einsum("b,bj->j", body_mass, xipos) / body_mass.sum()
        num = np.einsum("kb,kbj->kj", mass, g["xipos"])
        return (num / mass.sum(axis=1)[:, None])[:, 0:2]

    def compute(self, g, actions, before, after):
        k = len(actions)
        qpos = g["qpos"]
        x_velocity = (after[:, 0] - before[:, 0]) / self.dt
        min_z, max_z = self.z_range
        healthy = (min_z < qpos[:, 2]) & (qpos[:, 2] < max_z)
        forces = g["cfrc_ext"].reshape(k, -1)
        contact_cost = np.clip(
            self.contact_weight * np.square(forces).sum(axis=1), *self.contact_range
        )
        rewards = self.forward_weight * x_velocity + healthy * self.healthy_reward
        # v5 squares data.ctrl, which holds the action exactly (MuJoCo clamps internally)
        costs = _ctrl_cost(self.ctrl_weight, actions) + contact_cost
        obs = np.concatenate(
            (
                qpos[:, 2:],
                g["qvel"],
                g["cinert"][:, 1:].reshape(k, -1),
                g["cvel"][:, 1:].reshape(k, -1),
                g["qfrc_actuator"][:, 6:],
                forces[:, 6:],
            ),
            axis=1,
        )
        return obs, rewards - costs, ~healthy & self.terminate


class ReacherKernel(Kernel):
    """Reacher v5 (``reacher_v5.py``): ``vec = xpos[fingertip] − xpos[target]``;
    ``reward = −‖vec‖·w_dist − Σa²·w_ctrl``; ``obs = [cos θ, sin θ, qpos[2:], qvel[:2],
    vec[:2]]`` with θ = qpos[:2]; never terminates."""

    fields = ("qpos", "qvel", "xpos")

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.dist_weight = float(env._reward_dist_weight)
        self.ctrl_weight = float(env._reward_control_weight)
        self.fingertip = int(env.model.body("fingertip").id)
        self.target = int(env.model.body("target").id)

    @staticmethod
    def supports(env: Any) -> bool:
        return True

    def compute(self, g, actions, before, after):
        qpos, xpos = g["qpos"], g["xpos"]
        vec = xpos[:, self.fingertip] - xpos[:, self.target]
        # v5: np.linalg.norm(vec), i.e. sqrt(dot(vec, vec)); a stacked matmul is the same dot
        reward_dist = -np.sqrt((vec[:, None, :] @ vec[:, :, None])[:, 0, 0]) * self.dist_weight
        reward_ctrl = -np.square(actions).sum(axis=1) * self.ctrl_weight
        theta = qpos[:, :2]
        obs = np.concatenate(
            (np.cos(theta), np.sin(theta), qpos[:, 2:], g["qvel"][:, :2], vec[:, :2]), axis=1
        )
        return obs, reward_dist + reward_ctrl, np.zeros(len(actions), dtype=bool)


class InvertedPendulumKernel(Kernel):
    """Inverted Pendulum v5: ``obs = [qpos, qvel]``; terminated when the obs is not finite or
    ``|qpos[1]| > 0.2``; reward 1 while not terminated, else 0."""

    @staticmethod
    def supports(env: Any) -> bool:
        return True

    def compute(self, g, actions, before, after):
        obs = np.concatenate((g["qpos"], g["qvel"]), axis=1)
        terminated = ~np.isfinite(obs).all(axis=1) | (np.abs(obs[:, 1]) > 0.2)
        return obs, (~terminated).astype(np.float64), terminated


KERNELS: dict[str, type[Kernel]] = {
    "hopper": HopperKernel,
    "walker2d": Walker2dKernel,
    "half-cheetah": HalfCheetahKernel,
    "ant": AntKernel,
    "ant-no-contact": AntNoContactKernel,
    "humanoid": HumanoidKernel,
    "reacher": ReacherKernel,
    "inverted-pendulum": InvertedPendulumKernel,
}
"""Kernel of each built-in robot, by the task's ``kernel`` name."""


def physics_of(kernel: type[Kernel]) -> str:
    """``"batch"`` or ``"loop"``: how a robot's slots are stepped (:attr:`Kernel.physics`),
    ``"loop"`` too when this MuJoCo has no ``mujoco.batch`` or the robot needs
    ``mj_rnePostConstraint``."""
    if kernel.physics != "batch" or kernel.post_constraint:
        return "loop"
    try:
        import mujoco.batch  # noqa: F401  (MuJoCo >= 4)
    except ImportError:
        return "loop"
    return "batch"


class _BatchPhysics:
    """Every slot's physics in one ``mujoco.batch.Batch``.

    Each slot's state (``mjSTATE_INTEGRATION``: time, ``qpos``, ``qvel``, warm start, controls,
    …) lives in a row of the batch, which runs slot ``i`` on the env's own model
    (``set_models``), so the parameters an env's ``reset`` sets are the ones stepped. After a
    reset the env's data, which Gymnasium's ``reset`` wrote, is copied into the row; from then
    on the row is the slot's state and the env's data is only the next reset's scratch.
    ``Batch.step`` runs ``mj_step`` ``nstep`` times per simulation in C, the same calls a loop
    would make: ``tests/test_stepping.py`` checks whole episodes bit for bit against the loop.
    """

    def __init__(self, models: Sequence[Any], frame_skip: int, fields: Sequence[str]) -> None:
        import mujoco
        from mujoco.batch import Batch

        self.n = len(models)
        # one thread: a trial runs on one core, and the study parallelises across trials
        self.batch = Batch(models[0], self.n, nthread=1)
        self.models = list(models)
        self.batch.set_models(self.models)
        self._get_state = mujoco.mj_getState
        self._spec = int(mujoco.mjtState.mjSTATE_INTEGRATION)
        self.state = self.batch.state
        self._reset_data = mujoco.mj_resetData
        self.ctrl = self.batch.bind("ctrl")
        self.qpos, self.qvel = self.batch.bind("qpos"), self.batch.bind("qvel")
        self.arrays = [self.batch.bind(f) for f in fields]
        self.frame_skip = frame_skip

    def load(self, slot: int, model: Any, data: Any) -> None:
        """Slot ``slot`` continues from ``data``'s state on ``model`` (just reset)."""
        # the env's reset edits its model in place (masses, friction, mj_setConst) or swaps
        # it (Reacher's geometry): the batch reads models, so it is told again
        self.models[slot] = model
        self.batch.set_models(self.models)
        self._get_state(model, data, self.state[slot], self._spec)

    def start(self, slot: int, model: Any, data: Any, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Slot ``slot`` starts an episode at ``qpos``, ``qvel`` on ``model``: the state that
        ``mj_resetData`` gives (time 0, no warm start, zero controls and forces), with these
        coordinates; what Gymnasium's ``reset`` leaves (its ``mj_forward`` computes derived
        fields only, never the state). ``data`` is scratch for ``mj_resetData``."""
        self.models[slot] = model
        self.batch.set_models(self.models)
        self._reset_data(model, data)
        row = self.state[slot]
        self._get_state(model, data, row, self._spec)
        self.qpos[slot] = qpos
        self.qvel[slot] = qvel

    def step(self, slots: np.ndarray, actions: np.ndarray) -> list[np.ndarray]:
        """Set ``slots``' controls, step them ``frame_skip`` times, return the kernel's fields
        ``(k, ...)`` for those slots (copies)."""
        if len(slots) == self.n:  # every slot (``slots`` is always sorted and unique)
            self.ctrl[...] = actions
            self.batch.step(None, nstep=self.frame_skip)
            return [a.copy() for a in self.arrays]
        self.ctrl[slots] = actions
        self.batch.step(slots, nstep=self.frame_skip)
        return [a[slots] for a in self.arrays]


class MujocoStepper:
    """``n`` Gymnasium MuJoCo envs stepped as one batch (see the module docstring).

    Args:
        envs: Parametric unwrapped envs of one task (``task.make_unwrapped()``).
        kernel: The robot's :class:`Kernel` class.
        physics: ``"batch"`` or ``"loop"`` (see :attr:`Kernel.physics`); None: the robot's
            own choice, :func:`physics_of`. The tests step both and compare them.
    """

    def __init__(
        self, envs: Sequence[Any], kernel: type[Kernel], physics: str | None = None
    ) -> None:
        import mujoco

        self._mj_step = mujoco.mj_step
        self._post_constraint = mujoco.mj_rnePostConstraint
        self.envs = list(envs)
        self.n = len(self.envs)
        env = self.envs[0]
        self.observation_space = env.observation_space
        self.action_space = env.action_space
        self.kernel = kernel(env)
        self.frame_skip = int(env.frame_skip)
        self.models = [e.model for e in self.envs]
        self.datas = [e.data for e in self.envs]
        # per slot: its data's ctrl and the kernel's arrays, as views taken once per reset
        # (mjData's attributes build a new numpy view on every access)
        self._views = [self._take_views(d) for d in self.datas]
        self._shapes = {f: np.shape(getattr(env.data, f)) for f in self.kernel.fields}
        self._nbody = int(env.model.nbody)
        self._mass = np.zeros((self.n, self._nbody))
        self._position: np.ndarray | None = None  # (n, m) coordinates after each slot's last step
        self.physics = physics or physics_of(kernel)
        if self.physics not in ("batch", "loop"):
            raise ValueError(f"physics must be 'batch' or 'loop', got {physics!r}")
        self._batch = (
            _BatchPhysics(self.models, self.frame_skip, self.kernel.fields)
            if self.physics == "batch"
            else None
        )
        # the batch's own reset where the kernel reproduces this env's reset_model exactly
        reset_model = getattr(type(env), "reset_model", None)
        self._fast_reset = (
            self._batch is not None
            and self.kernel.reset_module is not None
            and getattr(reset_model, "__module__", None) == self.kernel.reset_module
            and hasattr(env, "set_params")
            and set(self.kernel.fields) <= {"qpos", "qvel"}
        )

    def _take_views(self, d: Any) -> tuple[np.ndarray, list[np.ndarray]]:
        return d.ctrl, [getattr(d, f) for f in self.kernel.fields]

    def _gather(self, slots: Sequence[int]) -> dict[str, np.ndarray]:
        g = {f: np.empty((len(slots), *shape)) for f, shape in self._shapes.items()}
        for j, s in enumerate(slots):
            d = self.datas[s]
            for f in self.kernel.fields:
                g[f][j] = getattr(d, f)
        return g

    def reset(self, slot: int, seed: int, params: Mapping[str, float]) -> np.ndarray:
        if self._fast_reset:
            return self._reset_in_batch(slot, seed, params)
        env = self.envs[slot]
        # the env's own reset: its parameters, mj_resetData, reset noise and mj_forward
        obs, _ = env.reset(seed=int(seed), options={"params": dict(params)})
        self.models[slot], self.datas[slot] = env.model, env.data  # Reacher rebuilds its model
        self._views[slot] = self._take_views(env.data)
        self._mass[slot] = env.model.body_mass
        if self._batch is not None:
            self._batch.load(slot, env.model, env.data)
        self._start_position(slot, self._gather([slot]))
        return np.asarray(obs, dtype=np.float64)

    def _start_position(self, slot: int, g: Mapping[str, np.ndarray]) -> None:
        """Record the reward's coordinates at the start of ``slot``'s episode (from ``g``, the
        kernel's fields of that one slot)."""
        position = self.kernel.position(g, self._mass[slot : slot + 1])
        if position is not None:
            if self._position is None:
                self._position = np.zeros((self.n, position.shape[1]))
            self._position[slot] = position[0]

    def step(
        self, slots: Sequence[int] | np.ndarray, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        slots = np.asarray(slots, dtype=np.intp)
        actions = np.asarray(actions, dtype=np.float64)
        if self._batch is not None:
            outs = self._batch.step(slots, actions)
        else:
            outs = self._loop(slots, actions)
        g = dict(zip(self._shapes, outs))
        before = after = None
        if self._position is not None:
            before = self._position[slots]
            after = self.kernel.position(g, self._mass[slots])
            self._position[slots] = after
        return self.kernel.compute(g, actions, before, after)

    def _reset_in_batch(self, slot: int, seed: int, params: Mapping[str, float]) -> np.ndarray:
        """Gymnasium's ``reset(seed=seed, options={"params": params})`` written straight into
        the batch: the same parameters on the model, the same generator
        (``gymnasium.utils.seeding.np_random``: PCG64 over ``SeedSequence(seed)``), the same
        reset-noise draws (:meth:`Kernel.reset_state`), the same first observation, without
        Gymnasium's Python around them. ``tests/test_stepping.py`` checks it bit for bit."""
        env = self.envs[slot]
        env.set_params(params)
        seed_seq = np.random.SeedSequence(int(seed))
        rng = np.random.Generator(np.random.PCG64(seed_seq))
        env._np_random, env._np_random_seed = rng, seed_seq.entropy  # as Gymnasium's reset
        qpos, qvel = self.kernel.reset_state(env, rng)
        self._batch.start(slot, env.model, env.data, qpos, qvel)
        g = {"qpos": qpos[None], "qvel": qvel[None]}
        self._mass[slot] = env.model.body_mass
        self._start_position(slot, g)
        return self.kernel.observe(g)[0]

    def _loop(self, slots: np.ndarray, actions: np.ndarray) -> list[np.ndarray]:
        """One ``mj_step`` call per slot (and ``mj_rnePostConstraint`` where the robot needs
        it), then the kernel's fields copied from each slot's data."""
        mj_step, post, fs = self._mj_step, self._post_constraint, self.frame_skip
        need_post = self.kernel.post_constraint
        outs = [np.empty((len(slots), *shape)) for shape in self._shapes.values()]
        models, datas, views = self.models, self.datas, self._views
        for j, s in enumerate(slots.tolist()):
            ctrl, arrays = views[s]
            ctrl[:] = actions[j]
            mj_step(models[s], datas[s], nstep=fs)
            if need_post:
                post(models[s], datas[s])
            for out, a in zip(outs, arrays):
                out[j] = a
        return outs

    def close(self) -> None:
        for env in self.envs:
            env.close()


def make_stepper(envs: Sequence[Any], kernel_name: str | None) -> MujocoStepper | None:
    """A :class:`MujocoStepper` over ``envs``, or None when the robot has no kernel or the
    envs were built with options the kernel does not implement."""
    kernel = KERNELS.get(kernel_name) if kernel_name else None
    if kernel is None or not kernel.supports(envs[0]):
        return None
    return MujocoStepper(envs, kernel)
