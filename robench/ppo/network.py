"""The actor-critic MLP in numpy, with analytic gradients and Adam.

Why numpy and not torch: for the 64-64 networks of MuJoCo PPO a gradient step is ~30 tiny
tensor operations, and torch spends ~15 µs of dispatch on each, far more than the arithmetic.
Written out in numpy (float64), one minibatch step of the PPO loss costs a fraction of that, and
rollouts need no separate inference copy. The gradients are checked against torch autograd in
``tests/test_ppo_core.py``; torch is used only to export a policy to Stable-Baselines3.

All parameters live in one flat float64 vector (``ActorCritic.flat``) and every weight matrix
is a view into it, so Adam and gradient clipping are a handful of vectorised operations.

**Compute precision.** With ``dtype="float32"`` the forward and backward passes run in float32
on a float32 copy of ``flat`` taken at the start of every pass (a few µs; it can never be
stale), and gradients are handed back in float64. The master weights, the Adam moments and
the gradient clip stay float64, so only the arithmetic of the passes is rounded. Why: on this
kind of CPU ``np.tanh`` on float64 costs ~5× its float32 cost (AVX2 vectorises only float32),
and the activations are most of a pass's work.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["LOG_2PI", "ActorCritic", "Adam", "LossTerms"]

LOG_2PI = math.log(2.0 * math.pi)


def _orthogonal(rng: np.random.Generator, rows: int, cols: int, gain: float) -> np.ndarray:
    """Orthogonal initialisation (Saxe et al.), as ``torch.nn.init.orthogonal_``."""
    a = rng.standard_normal((max(rows, cols), min(rows, cols)))
    q, r = np.linalg.qr(a)
    q = q * np.sign(np.diag(r))
    q = q if rows >= cols else q.T
    return gain * q[:rows, :cols]


@dataclass
class LossTerms:
    """The parts of the PPO loss of one minibatch (for logging)."""

    loss: float
    policy_loss: float
    value_loss: float
    entropy: float
    approx_kl: float
    clip_fraction: float


class ActorCritic:
    """A Gaussian policy with a state-independent log-std, and a separate value network.

    Layout (as SB3's ``MlpPolicy`` with ``net_arch=dict(pi=h, vf=h)``): ``pi`` hidden layers →
    ``action`` linear head → mean; ``vf`` hidden layers → ``value`` linear head; ``log_std``.
    Weights are stored ``(in, out)`` so a layer is ``x @ W + b``.

    Args:
        obs_dim: Observation size.
        act_dim: Action size.
        hidden_sizes: Hidden widths, shared by actor and critic.
        activation: ``"tanh"`` or ``"relu"``.
        log_std_init: Initial log-std.
        rng: Source of the orthogonal initialisation (gains √2 hidden, 0.01 policy head, 1 value
            head, zero biases, as SB3).
        dtype: Precision of the forward and backward passes, ``"float64"`` or ``"float32"``
            (see the module docstring); the parameters themselves are always float64.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        hidden_sizes: tuple[int, ...] = (64, 64),
        activation: str = "tanh",
        log_std_init: float = 0.0,
        rng: np.random.Generator | None = None,
        dtype: str = "float64",
    ) -> None:
        if activation not in ("tanh", "relu"):
            raise ValueError(f"activation must be 'tanh' or 'relu', got {activation!r}")
        if dtype not in ("float64", "float32"):
            raise ValueError(f"dtype must be 'float64' or 'float32', got {dtype!r}")
        self.dtype = np.dtype(dtype)
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.hidden_sizes = tuple(int(h) for h in hidden_sizes)
        self.activation = activation
        sizes = [self.obs_dim, *self.hidden_sizes]
        shapes: list[tuple[str, tuple[int, ...]]] = []
        for net in ("pi", "vf"):
            for i, (a, b) in enumerate(itertools.pairwise(sizes)):
                shapes += [(f"{net}.{i}.weight", (a, b)), (f"{net}.{i}.bias", (b,))]
        shapes += [("action.weight", (sizes[-1], act_dim)), ("action.bias", (act_dim,))]
        shapes += [("value.weight", (sizes[-1], 1)), ("value.bias", (1,))]
        shapes += [("log_std", (act_dim,))]
        total = sum(math.prod(s) for _, s in shapes)
        self.flat = np.zeros(total)
        self.params: dict[str, np.ndarray] = {}
        self.slices: dict[str, slice] = {}
        offset = 0
        for name, shape in shapes:
            n = math.prod(shape)
            self.slices[name] = slice(offset, offset + n)
            self.params[name] = self.flat[offset : offset + n].reshape(shape)
            offset += n
        self.n_hidden = len(self.hidden_sizes)
        rng = rng if rng is not None else np.random.default_rng(0)
        for net in ("pi", "vf"):
            for i in range(self.n_hidden):
                w = self.params[f"{net}.{i}.weight"]
                w[...] = _orthogonal(rng, w.shape[1], w.shape[0], math.sqrt(2)).T
        for name, gain in (("action.weight", 0.01), ("value.weight", 1.0)):
            w = self.params[name]
            w[...] = _orthogonal(rng, w.shape[1], w.shape[0], gain).T
        self.params["log_std"][...] = log_std_init
        if self.dtype == np.float64:
            self._flat_c, self._params_c = self.flat, self.params
        else:  # the compute copy and its named views, built once
            self._flat_c = np.empty(total, dtype=self.dtype)
            self._params_c = {
                n: self._flat_c[sl].reshape(self.params[n].shape) for n, sl in self.slices.items()
            }

    def _compute_params(self) -> dict[str, np.ndarray]:
        """The weights in the compute dtype (a fresh copy of :attr:`flat` for float32)."""
        if self._flat_c is not self.flat:
            np.copyto(self._flat_c, self.flat, casting="same_kind")
        return self._params_c

    # --- parameter groups ----------------------------------------------------------------
    def is_actor(self) -> np.ndarray:
        """``(P,)`` bool mask of the actor's entries in :attr:`flat` (pi, action, log_std)."""
        mask = np.zeros(self.flat.shape[0], dtype=bool)
        for name, sl in self.slices.items():
            if not (name.startswith("vf.") or name.startswith("value.")):
                mask[sl] = True
        return mask

    # --- forward ---------------------------------------------------------------------------
    def _act(self, x: np.ndarray) -> np.ndarray:
        return np.tanh(x, out=x) if self.activation == "tanh" else np.maximum(x, 0.0, out=x)

    def _trunk(
        self, net: str, x: np.ndarray, p: dict[str, np.ndarray], keep: list | None = None
    ) -> np.ndarray:
        for i in range(self.n_hidden):
            x = self._act(x @ p[f"{net}.{i}.weight"] + p[f"{net}.{i}.bias"])
            if keep is not None:
                keep.append(x)
        return x

    def mean(self, obs: np.ndarray) -> np.ndarray:
        """Mean action, ``(n, obs_dim)`` → ``(n, act_dim)`` float64."""
        p = self._compute_params()
        x = np.asarray(obs, dtype=self.dtype)
        out = self._trunk("pi", x, p) @ p["action.weight"] + p["action.bias"]
        return out.astype(np.float64, copy=False)

    def frozen_mean(self) -> Callable[[np.ndarray], np.ndarray]:
        """:meth:`mean` on the weights as they are now, for a rollout that calls it once per
        step on frozen weights: the compute copy of the weights is taken once, here, instead
        of at every call, and the layers are looked up once. Each call computes what
        :meth:`mean` computes, the same operations in the same order (bit-identical; tested).
        """
        p = self._compute_params()
        copy = {name: a.copy() for name, a in p.items()}  # a later update does not leak in
        layers = [(copy[f"pi.{i}.weight"], copy[f"pi.{i}.bias"]) for i in range(self.n_hidden)]
        w_out, b_out = copy["action.weight"], copy["action.bias"]
        dtype, act = self.dtype, self._act

        def mean(obs: np.ndarray) -> np.ndarray:
            x = np.asarray(obs, dtype=dtype)
            for w, b in layers:
                x = act(x @ w + b)
            return (x @ w_out + b_out).astype(np.float64, copy=False)

        return mean

    def value(self, obs: np.ndarray) -> np.ndarray:
        """State value, ``(n, obs_dim)`` → ``(n,)`` float64."""
        p = self._compute_params()
        h = self._trunk("vf", np.asarray(obs, dtype=self.dtype), p)
        return (h @ p["value.weight"] + p["value.bias"])[:, 0].astype(np.float64, copy=False)

    def log_prob(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Log-density of ``actions`` ``(n, act_dim)`` given ``obs`` → ``(n,)`` (float64
        arithmetic on the compute-dtype mean)."""
        s = self.params["log_std"]
        z = (actions - self.mean(obs)) * np.exp(-s)
        return -0.5 * (z**2).sum(-1) - s.sum() - 0.5 * self.act_dim * LOG_2PI

    # --- loss and gradient -----------------------------------------------------------------
    def _backward_trunk(
        self,
        net: str,
        x: np.ndarray,
        hs: list[np.ndarray],
        g: np.ndarray,
        grad: dict,
        p: dict[str, np.ndarray],
    ) -> None:
        """Backpropagate ``g`` (gradient w.r.t. the last hidden output) through the trunk."""
        for i in reversed(range(self.n_hidden)):
            h = hs[i]
            g = g * (1.0 - h * h) if self.activation == "tanh" else g * (h > 0)
            inp = hs[i - 1] if i > 0 else x
            grad[f"{net}.{i}.weight"][...] = inp.T @ g
            grad[f"{net}.{i}.bias"][...] = g.sum(0)
            if i > 0:
                g = g @ p[f"{net}.{i}.weight"].T

    def _grad_views(self, grad_out: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The buffer the passes write gradients into (``grad_out`` itself, or a compute-dtype
        buffer copied into it afterwards) and its named views, built once per buffer (a hot
        path)."""
        cached = getattr(self, "_grad_cache", None)
        if cached is None or cached[0] is not grad_out:
            buf = grad_out if grad_out.dtype == self.dtype else np.empty_like(grad_out, self.dtype)
            views = {n: buf[sl].reshape(self.params[n].shape) for n, sl in self.slices.items()}
            self._grad_cache = (grad_out, buf, views)
        return self._grad_cache[1], self._grad_cache[2]

    def ppo_loss_and_grad(
        self,
        obs: np.ndarray,
        actions: np.ndarray,
        old_logp: np.ndarray,
        old_values: np.ndarray,
        advantages: np.ndarray,
        returns: np.ndarray,
        clip_range: float,
        clip_range_vf: float | None,
        ent_coef: float,
        vf_coef: float,
        grad_out: np.ndarray,
    ) -> LossTerms:
        """The clipped-surrogate PPO loss of a minibatch and its gradient.

        ``loss = −mean(min(ρÂ, clip(ρ, 1±ε)Â)) − c_ent·H + c_vf·mean((R − V)²)`` with
        ρ = π(a|s)/π_old(a|s) and Â the (already weighted) advantages. The gradient w.r.t.
        :attr:`flat` is written into ``grad_out`` ``(P,)`` (float64 whatever the compute
        dtype); the array arguments are cast to the compute dtype (free when they already are).
        """
        p = self._compute_params()
        dt = self.dtype
        obs, actions = np.asarray(obs, dtype=dt), np.asarray(actions, dtype=dt)
        old_logp, old_values = np.asarray(old_logp, dtype=dt), np.asarray(old_values, dtype=dt)
        advantages, returns = np.asarray(advantages, dtype=dt), np.asarray(returns, dtype=dt)
        m = obs.shape[0]
        buf, grad = self._grad_views(grad_out)

        # actor
        hs_pi: list[np.ndarray] = []
        h = self._trunk("pi", obs, p, hs_pi)
        mean = h @ p["action.weight"] + p["action.bias"]
        s = p["log_std"]
        inv_std = np.exp(-s)
        z = (actions - mean) * inv_std
        logp = -0.5 * (z**2).sum(-1) - s.sum() - 0.5 * self.act_dim * LOG_2PI
        log_ratio = logp - old_logp
        ratio = np.exp(log_ratio)
        surr1 = ratio * advantages
        surr2 = np.clip(ratio, 1.0 - clip_range, 1.0 + clip_range) * advantages
        # sum / m: what .mean() computes, without its Python wrapper (a hot path)
        policy_loss = -np.minimum(surr1, surr2).sum() / m
        entropy = float((s + 0.5 * (1.0 + LOG_2PI)).sum())
        # d(−mean min)/dρ: −Â/m where the unclipped term is the minimum (inside the clip range
        # both terms are equal and the gradient is the same), 0 where the clipped one is.
        g_logp = np.where(surr1 <= surr2, -advantages / m, 0.0) * ratio
        g_mean = (g_logp[:, None] * z) * inv_std  # dlogp/dmean = z / σ
        grad["log_std"][...] = (g_logp[:, None] * (z * z - 1.0)).sum(0) - ent_coef
        grad["action.weight"][...] = h.T @ g_mean
        grad["action.bias"][...] = g_mean.sum(0)
        self._backward_trunk("pi", obs, hs_pi, g_mean @ p["action.weight"].T, grad, p)

        # critic
        hs_vf: list[np.ndarray] = []
        hv = self._trunk("vf", obs, p, hs_vf)
        v = (hv @ p["value.weight"] + p["value.bias"])[:, 0]
        if clip_range_vf is not None:
            dv = v - old_values
            v_used = old_values + np.clip(dv, -clip_range_vf, clip_range_vf)
            pass_through = np.abs(dv) <= clip_range_vf
        else:
            v_used, pass_through = v, True
        err = v_used - returns
        value_loss = float((err**2).sum() / m)
        g_v = (vf_coef * 2.0 / m) * err * pass_through
        grad["value.weight"][...] = hv.T @ g_v[:, None]
        grad["value.bias"][...] = g_v.sum()
        self._backward_trunk("vf", obs, hs_vf, g_v[:, None] @ p["value.weight"].T, grad, p)
        if buf is not grad_out:
            np.copyto(grad_out, buf)

        loss = policy_loss - ent_coef * entropy + vf_coef * value_loss
        return LossTerms(
            float(loss),
            float(policy_loss),
            value_loss,
            entropy,
            float(((ratio - 1.0) - log_ratio).sum() / m),
            np.count_nonzero(np.abs(ratio - 1.0) > clip_range) / m,
        )

    # --- persistence -------------------------------------------------------------------------
    def arch(self) -> dict:
        arch = {
            "obs_dim": self.obs_dim,
            "act_dim": self.act_dim,
            "hidden_sizes": list(self.hidden_sizes),
            "activation": self.activation,
        }
        if self.dtype != np.float64:  # older files have no key and mean float64
            arch["dtype"] = self.dtype.name
        return arch

    @staticmethod
    def size_of(
        obs_dim: int,
        act_dim: int,
        hidden_sizes: tuple[int, ...] | list[int],
        activation: str,
        dtype: str = "float64",
    ) -> int:
        """Entries of :attr:`flat` for this architecture (computed, nothing allocated)."""
        sizes = [obs_dim, *hidden_sizes]
        trunk = sum(a * b + b for a, b in zip(sizes[:-1], sizes[1:]))
        last = sizes[-1]
        return 2 * trunk + (last * act_dim + act_dim) + (last + 1) + act_dim

    @classmethod
    def from_arch(cls, arch: dict, flat: np.ndarray) -> ActorCritic:
        net = cls(
            arch["obs_dim"],
            arch["act_dim"],
            tuple(arch["hidden_sizes"]),
            arch["activation"],
            dtype=arch.get("dtype", "float64"),
        )
        if flat.shape != net.flat.shape:
            raise ValueError(f"parameter vector has {flat.shape[0]} entries, need {net.flat.size}")
        net.flat[...] = flat
        return net


class Adam:
    """Adam (Kingma & Ba) over a flat parameter vector, with one learning rate per entry —
    the same update rule as ``torch.optim.Adam``.

    Args:
        params: The flat parameter vector, updated in place.
        lr: Scalar or ``(P,)`` learning rates (the actor's and the critic's).
        betas: Moment decay rates.
        eps: Denominator constant.
    """

    def __init__(
        self,
        params: np.ndarray,
        lr: float | np.ndarray,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-5,
    ) -> None:
        self.params = params
        self.lr = np.broadcast_to(np.asarray(lr, dtype=np.float64), params.shape).copy()
        self.b1, self.b2 = betas
        self.eps = eps
        self.m = np.zeros_like(params)
        self.v = np.zeros_like(params)
        self.t = 0
        self.lr_factor = 1.0
        """Multiplies every learning rate (a schedule sets it before an update)."""

    def step(self, grad: np.ndarray) -> None:
        """One step in place: the compiled loop of :mod:`robench.ppo.kernels` when Numba is
        there (the same bits), else :meth:`step_numpy`."""
        from robench.ppo.kernels import adam_kernel, adam_numba

        kernel = adam_kernel()
        if kernel is None or grad.dtype != np.float64 or not grad.flags.c_contiguous:
            self.step_numpy(grad)
            return
        self.t += 1
        adam_numba(
            kernel,
            self.params,
            grad,
            self.m,
            self.v,
            self.lr,
            self.b1,
            self.b2,
            self.eps,
            self.t,
            self.lr_factor,
        )

    def step_numpy(self, grad: np.ndarray) -> None:
        """One step in numpy (the reference of the compiled loop)."""
        # In place through two scratch buffers, in the same order of operations as the plain
        # expressions (so the same bits), without a temporary per operation: on ~10⁴
        # parameters each temporary costs as much as the arithmetic.
        if getattr(self, "_tmp", None) is None or self._tmp.shape != self.params.shape:
            self._tmp, self._tmp2 = np.empty_like(self.params), np.empty_like(self.params)
        tmp, tmp2 = self._tmp, self._tmp2
        self.t += 1
        self.m *= self.b1
        np.multiply(grad, 1.0 - self.b1, out=tmp)  # (1 − β1)·g
        self.m += tmp
        self.v *= self.b2
        np.multiply(grad, 1.0 - self.b2, out=tmp)  # (1 − β2)·g·g
        tmp *= grad
        self.v += tmp
        bc1 = 1.0 - self.b1**self.t
        bc2_sqrt = math.sqrt(1.0 - self.b2**self.t)
        np.sqrt(self.v, out=tmp)  # denom = √v / √bc2 + eps
        tmp /= bc2_sqrt
        tmp += self.eps
        if self.lr_factor == 1.0 and bc1 == 1.0:  # β1^t has underflowed: lr / 1 is lr
            np.copyto(tmp2, self.lr)
        elif self.lr_factor == 1.0:
            np.divide(self.lr, bc1, out=tmp2)
        else:
            np.multiply(self.lr, self.lr_factor / bc1, out=tmp2)
        tmp2 *= self.m  # step · m / denom
        tmp2 /= tmp
        self.params -= tmp2

    def state(self) -> tuple[dict[str, np.ndarray], dict]:
        """``(arrays, scalars)`` of a checkpoint (:class:`robench.ppo.optim.Optimizer`)."""
        return {"adam_m": self.m.copy(), "adam_v": self.v.copy()}, {"adam_t": self.t}

    def load_state(self, arrays, meta) -> None:
        """Continue from :meth:`state`'s."""
        self.m[...], self.v[...] = arrays["adam_m"], arrays["adam_v"]
        self.t = int(meta["adam_t"])
