"""Learning check: robench's PPO core beside Stable-Baselines3 PPO + VecNormalize, every robot.

The six plain v5 robots of the paper (no parameters), on both sides with the same settings:
about 2048 env steps per iteration (robench takes complete episodes: two 1000-step episodes on
Half Cheetah, 2000+ steps on Hopper), minibatch 64, 10 epochs, 64-64 tanh networks,
observation and reward normalisation, γ 0.99, λ 0.95, clip 0.2, lr 3e-4. Both sides are scored
the same way: the mean return of 10 deterministic episodes on the plain env, from the same 10
reset seeds; the learning curves are the same evaluation, 5 episodes at each tenth of the
budget. Budgets, seeds and the published result each robot should approach: :data:`CHECKS`
(and docs/learning.md).

Runs alternate robench, SB3 seed by seed, so that both sides meet the same machine load; with
``--workers 2`` the two sides of a seed run side by side. Each finished (robot, side, seed) is
written to the JSON at once, and a rerun with the same ``--out`` skips what is there. The report
(``.txt``), the figure (``.png``) and, with ``--docs``, the table of docs/learning.md are
rebuilt from the JSON; its last line reads ``learning robench/sb3: hopper X half-cheetah X
walker2d X ant X humanoid X reacher X``.

    python benchmarks/learning.py --out benchmarks/results/learning-all-DATE.json \\
        --docs docs/learning.md                                   # the full check, resumable
    python benchmarks/learning.py --robots reacher --budget 4096 --seeds 2 \\
        --out /tmp/smoke.json                                     # a smoke run
    python benchmarks/learning.py --report-only --out FILE.json --docs docs/learning.md
    python benchmarks/learning.py --sides robench --robots half-cheetah \\
        --set lr_schedule=linear --out /tmp/try.json              # try a robench option
    python benchmarks/learning.py --robots ant --env include_cfrc_ext_in_observation=false \\
        --out /tmp/ant.json                       # another plain env, on both sides alike
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import learning_report as report

import robench

# isort: split

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
GYM_IDS = {
    "hopper": "Hopper-v5",
    "half-cheetah": "HalfCheetah-v5",
    "walker2d": "Walker2d-v5",
    "ant": "Ant-v5",
    "humanoid": "Humanoid-v5",
    "reacher": "Reacher-v5",
}
STEPS_PER_ITERATION = 2048
SIDES = ("robench", "sb3")


@dataclass(frozen=True)
class Check(report.Plan):
    """One robot of the learning check: its plan, and what it should approach and why."""

    reference: str
    """The published plain-PPO result the runs should approach, and its source (the sources
    and what each one measures: docs/learning.md)."""
    why: str
    """Why this budget."""


CHECKS = {
    c.task: c
    for c in (
        Check(
            "hopper",
            200_000,
            (2, 4, 6, 8, 10, 12),
            "2382.86 ± 271.74 (CleanRL, Hopper-v4, 1M)",
            "today's budget: the committed runs (2026-12-13, 2026-12-15) are at 200k",
        ),
        Check(
            "half-cheetah",
            200_000,
            (2, 4, 6, 8, 10, 12),
            "1442.64 ± 46.03 (CleanRL, HalfCheetah-v4, 1M)",
            "today's budget: the committed runs are at 200k",
        ),
        Check(
            "walker2d",
            1_000_000,
            (2, 4, 6),
            "2287.95 ± 571.78 (CleanRL, Walker2d-v4, 1M)",
            "the published 1M figure, and the reduced study's Walker 2d budget (10⁶); at 200k "
            "the committed robench-only seeds spread from 553 to 2982",
        ),
        Check(
            "ant",
            1_000_000,
            (2, 4, 6),
            "1327.16 ± 451.58 (rl-zoo, Ant-v3, 1M); 3258.4 ± 1079.3 (Tianshou, Ant-v3, 1M)",
            "10⁶, the budget of the published results; Ant-v5 pays 1 a healthy step, so an Ant "
            "that only stands earns about 1000 before its costs",
        ),
        Check(
            "humanoid",
            1_000_000,
            (2, 4, 6),
            "716.11 ± 49.08 (CleanRL, Humanoid-v4, 1M); 787.1 ± 193.5 (Tianshou, Humanoid-v3, 1M)",
            "10⁶, the budget of the published results; Humanoid-v5 pays 5 a step alive, so "
            "most of a score near 700 is the steps before a fall",
        ),
        Check(
            "reacher",
            200_000,
            (2, 4, 6, 8, 10, 12),
            "−4.1 ± 0.3 (Tianshou, Reacher-v2, 1M); −4.66 ± 0.84 (CleanRL, Reacher-v4, 8M)",
            "the committed robench-only runs reach −4.9 ± 0.4 at 200k, near what PPO is "
            "published to reach at 1M–8M: Reacher's 50-step episodes give 4,000 of them",
        ),
    )
}


def plain_env(task: str, env: dict | None = None):
    """The plain v5 env of ``task``'s current version (its keywords: Ant v1 leaves out the
    contact forces) with the ``env`` keywords on top: what both sides train and are scored on."""
    import gymnasium as gym

    return gym.make(GYM_IDS[task], **{**robench.make_task(task).plain_gym_kwargs, **(env or {})})


def evaluate_returns(
    task: str, act, seed: int, episodes: int = 10, env: dict | None = None
) -> list[float]:
    """Returns of ``episodes`` deterministic episodes on the plain env (:func:`plain_env`),
    from reset seeds ``10_000 + 100 * seed + i``: the same states for both sides."""
    env = plain_env(task, env)
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=10_000 + 100 * seed + i)
        done, total = False, 0.0
        while not done:
            obs, r, term, trunc, _ = env.step(act(obs))
            total += float(r)
            done = term or trunc
        returns.append(total)
    env.close()
    return returns


def evaluate(task: str, act, seed: int, episodes: int = 10) -> float:
    """Mean return of ``episodes`` deterministic episodes on the plain env."""
    return float(np.mean(evaluate_returns(task, act, seed, episodes)))


@dataclass(frozen=True)
class Protocol:
    """How every run is scored."""

    episodes: int = 10
    """Deterministic episodes of the final score."""
    curve_points: int = 10
    """Evaluations along the budget, the final one included (0 or 1: the final one only)."""
    curve_episodes: int = 5
    """Deterministic episodes of each evaluation before the final one."""


class EvalCurve:
    """Deterministic evaluations at each ``1/points`` of the budget and the final score, and
    the wall and CPU time they took, so that training speed excludes them. Both sides call
    :meth:`maybe` after each update and :meth:`final` at the end."""

    def __init__(
        self, task: str, seed: int, budget: int, protocol: Protocol, env: dict | None = None
    ) -> None:
        self.task, self.seed, self.protocol, self.budget = task, seed, protocol, budget
        self.env = dict(env or {})
        points = protocol.curve_points
        self.thresholds = [budget * k // points for k in range(1, points)] if points > 1 else []
        self.env_steps: list[int] = []
        self.returns: list[float] = []
        self.final_returns: list[float] = []
        self.seconds = self.cpu_seconds = 0.0

    def _timed(self, act: Callable, episodes: int) -> list[float]:
        t0, c0 = time.perf_counter(), time.process_time()
        returns = evaluate_returns(self.task, act, self.seed, episodes, self.env)
        self.seconds += time.perf_counter() - t0
        self.cpu_seconds += time.process_time() - c0
        return returns

    def maybe(self, env_steps: int, act: Callable) -> None:
        """Evaluate if ``env_steps`` has passed the next share of the budget; not once the
        budget is spent (robench's observer also sees the last update): :meth:`final` then."""
        if not self.thresholds or env_steps < self.thresholds[0] or env_steps >= self.budget:
            return
        while self.thresholds and env_steps >= self.thresholds[0]:
            self.thresholds.pop(0)
        self.returns.append(float(np.mean(self._timed(act, self.protocol.curve_episodes))))
        self.env_steps.append(int(env_steps))

    def final(self, act: Callable) -> None:
        """The score: ``protocol.episodes`` deterministic episodes."""
        self.final_returns = self._timed(act, self.protocol.episodes)


class Clock:
    """Wall and CPU seconds of this process since it was made."""

    def __init__(self) -> None:
        self.wall, self.cpu = time.perf_counter(), time.process_time()

    def read(self) -> tuple[float, float]:
        return time.perf_counter() - self.wall, time.process_time() - self.cpu


def _result(side, task, seed, budget, env_steps, clock, curve: EvalCurve, **extra) -> dict:
    """One finished run as the JSON stores it."""
    seconds, cpu = clock.read()
    score = float(np.mean(curve.final_returns))
    n = len(curve.returns)
    return {
        "side": side,
        "task": task,
        "task_id": robench.make_task(task).id,  # the version both sides' envs were made at
        "seed": seed,
        "budget_env_steps": budget,
        "env_steps": int(env_steps),
        "return": score,
        "episode_returns": [float(r) for r in curve.final_returns],
        "seconds": seconds,
        "train_seconds": seconds - curve.seconds,
        "train_cpu_seconds": cpu - curve.cpu_seconds,
        "eval_seconds": curve.seconds,
        "eval_curve": {
            "env_steps": [*curve.env_steps, int(env_steps)],
            "return": [*curve.returns, score],
            "episodes": [curve.protocol.curve_episodes] * n + [curve.protocol.episodes],
        },
        "finished": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "load_average": list(os.getloadavg()),
        **extra,
    }


def with_env(task, env: dict):
    """``task`` whose envs are made with the ``env`` keywords as well (a copy; ``task`` itself
    is unchanged): the robench side of ``--env``. A robot's batched kernel declines an env
    whose observation it does not compute, and the stepper falls back to Gymnasium's step."""
    if not env:
        return task
    import copy

    variant = copy.copy(task)
    unwrapped, stepper = task.make_unwrapped, task.make_stepper
    variant.make_unwrapped = lambda params=None, **kw: unwrapped(params, **{**env, **kw})
    variant.make_stepper = lambda n, **kw: stepper(n, **{**env, **kw})
    return variant


def run_robench(
    task: str, seed: int, steps: int, overrides: dict, protocol: Protocol, env: dict | None = None
) -> dict:
    from robench.method import Method
    from robench.ppo.config import PPOConfig
    from robench.ppo.trainer import train
    from robench.trial import single_threaded

    class Plain(Method):
        """Two episodes per plan on the plain v5 env (no parameters): what SB3 trains on."""

        def plan(self, rng, iteration):
            return [{}, {}]

    settings = {
        "steps_per_iteration": 2000,  # complete episodes: 2 × 1000 on Half Cheetah
        "num_envs": 2,
        "minibatch_size": 64,
        "n_epochs": 10,
        **overrides,
    }
    curve = EvalCurve(task, seed, steps, protocol, env)
    clock = Clock()
    with single_threaded():
        res = train(
            with_env(robench.make_task(task), env or {}),
            Plain(),
            PPOConfig(**settings),
            steps,
            seed,
            observer=lambda policy, progress, env_steps, it: curve.maybe(env_steps, policy.act),
        )
        curve.final(res.policy.act)
    rows = res.curve[["env_steps", "mean_return"]].to_dict(orient="list")
    train_curve = {"env_steps": rows["env_steps"], "return": rows["mean_return"]}
    return _result(
        "robench", task, seed, steps, res.env_steps, clock, curve,
        settings=settings, train_curve=train_curve,
    )  # fmt: skip


def run_sb3(task: str, seed: int, steps: int, protocol: Protocol, env: dict | None = None) -> dict:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(1)
    curve = EvalCurve(task, seed, steps, protocol, env)
    clock = Clock()
    # Monitor only records the raw episode returns (the training curve); it changes nothing
    vec = VecNormalize(DummyVecEnv([lambda: Monitor(plain_env(task, env))]), gamma=0.99)
    model = PPO(
        "MlpPolicy",
        vec,
        n_steps=STEPS_PER_ITERATION,
        batch_size=64,
        n_epochs=10,
        seed=seed,
        device="cpu",
    )

    def act(obs):  # the current policy through the normaliser's current statistics
        return model.predict(vec.normalize_obs(obs[None]), deterministic=True)[0][0]

    class Curves(BaseCallback):
        def __init__(self):
            super().__init__()
            self.episodes: list[float] = []
            self.train: dict[str, list] = {"env_steps": [], "return": []}

        def _on_rollout_start(self) -> None:  # after each update, as robench's observer
            curve.maybe(self.num_timesteps, act)

        def _on_step(self) -> bool:
            self.episodes += [i["episode"]["r"] for i in self.locals["infos"] if "episode" in i]
            return True

        def _on_rollout_end(self) -> None:
            if self.episodes:
                self.train["env_steps"].append(int(self.num_timesteps))
                self.train["return"].append(float(np.mean(self.episodes)))
            self.episodes = []

    callback = Curves()
    model.learn(steps, callback=callback)
    vec.training = False
    curve.final(act)
    return _result(
        "sb3", task, seed, steps, model.num_timesteps, clock, curve, train_curve=callback.train
    )


def _job(args: tuple) -> dict:
    side, task, seed, steps, overrides, protocol, env = args
    if side == "robench":
        return run_robench(task, seed, steps, overrides, protocol, env)
    return run_sb3(task, seed, steps, protocol, env)


def _value(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def _key_values(parser: argparse.ArgumentParser, flag: str, items: list[str], example: str):
    """``KEY=VALUE`` items (JSON values) as a dict; a malformed item stops with an example."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            parser.error(f"{flag} {item!r}: write KEY=VALUE, e.g. {flag} {example}")
        out[key.strip()] = _value(value)
    return out


def parse_overrides(parser: argparse.ArgumentParser, items: list[str]) -> dict:
    """``--set KEY=VALUE`` items as robench PPO settings, checked before any run starts: an
    unknown key or a bad value stops with the setting's own message (and a did-you-mean)."""
    from robench.ppo.config import PPOConfig

    overrides = _key_values(parser, "--set", items, "lr_schedule=linear")
    try:
        PPOConfig.from_dict(overrides)
    except (TypeError, ValueError) as e:
        parser.error(f"--set: {e}")
    return overrides


def parse_env(parser: argparse.ArgumentParser, items: list[str], robots: list[str]) -> dict:
    """``--env KEY=VALUE`` items as keywords of every robot's plain v5 env (both sides, and the
    evaluation), checked before any run starts by making each robot's env with them: a keyword
    that an env does not take stops with its message."""
    import gymnasium as gym

    env = _key_values(parser, "--env", items, "include_cfrc_ext_in_observation=false")
    for task in robots if env else ():
        try:
            gym.make(GYM_IDS[task], **env).close()
        except (TypeError, ValueError) as e:
            parser.error(f"--env: {GYM_IDS[task]} does not take {env}: {e}")
    return env


def _versions() -> dict:
    from robench.environment import installed
    from robench.versions import CORE_VERSION

    packages = ("numpy", "torch", "stable-baselines3", "gymnasium", "mujoco", "scipy")
    return {
        "robench_core": CORE_VERSION,
        "python": platform.python_version(),
        **installed(packages),
    }


def load(path: Path) -> dict:
    """The stored check, or a new empty one."""
    if path.exists():
        return json.loads(path.read_text())
    return {"meta": {}, "runs": []}


def save(path: Path, data: dict) -> None:
    """Write ``data`` whole, through a temporary file, so that a kill leaves the old file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=1) + "\n")
    os.replace(tmp, path)


def merge_plan(stored: dict, wanted: dict) -> dict:
    """The stored plan with ``wanted`` added: new robots and seeds join; a robot stored at
    another budget is an error (its runs would mix)."""
    plan = {task: dict(entry) for task, entry in stored.items()}
    for task, entry in wanted.items():
        if task not in plan:
            plan[task] = dict(entry)
            continue
        if plan[task]["budget_env_steps"] != entry["budget_env_steps"]:
            raise SystemExit(
                f"this file holds {task} at {plan[task]['budget_env_steps']:,} env steps, not "
                f"{entry['budget_env_steps']:,}: pass another --out for another budget"
            )
        plan[task]["seeds"] = sorted(set(plan[task]["seeds"]) | set(entry["seeds"]))
    return plan


def jobs_to_run(plan: dict, runs: list, tasks: list, sides: list, seeds_of) -> list[tuple]:
    """(side, task, seed, budget) not yet in ``runs``, alternating the sides seed by seed."""
    done = {(r["task"], r["side"], r["seed"], r["budget_env_steps"]) for r in runs}
    return [
        (side, task, seed, plan[task]["budget_env_steps"])
        for task in tasks
        for seed in seeds_of(task)
        for side in sides
        if (task, side, seed, plan[task]["budget_env_steps"]) not in done
    ]


def write_reports(path: Path, data: dict, docs: Path | None, figure: bool = True) -> str:
    """The ``.txt`` (and the ``.png`` and the docs table) beside ``path``; returns the text."""
    meta, runs = data["meta"], data["runs"]
    robots = report.summarize(runs, meta["plan"])
    header = [
        f"# learning check: robench's PPO core beside SB3 PPO + VecNormalize, started "
        f"{meta.get('started', '?')}, {meta.get('host', '?')}",
        f"# commit {meta.get('commit')}, versions {meta.get('versions')}",
        f"# robench overrides {meta.get('overrides') or 'none'}; env keywords "
        f"{meta.get('env') or 'none'}; protocol {meta.get('protocol')}",
        f"# scores: mean ± sample std over seeds of the mean deterministic return of "
        f"{meta['protocol']['episodes']} episodes; Reacher's ratio is SB3/robench (its "
        "returns are costs below 0)",
    ]
    text = report.render_text(header, runs, robots)
    path.with_suffix(".txt").write_text(text)
    if figure:
        report.plot_curves(runs, robots, path.with_suffix(".png"))
    if docs is not None:
        write_docs(path, robots, docs, runs)
    return text


def write_docs(path: Path, robots: list, docs: Path, runs: list) -> None:
    """The plan, results and pace tables of ``docs`` (docs/learning.md), from ``path``'s runs."""
    notes = {t: (c.reference, c.why) for t, c in CHECKS.items()}
    table = report.docs_table(robots, notes, runs)
    shown = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
    ran = any(r.robench.n + r.sb3.n for r in robots)
    note = f"From `{shown}`." if ran else "No runs yet: the plan only."
    report.write_docs_table(docs, table, note)


def main(argv: list[str] | None = None) -> None:
    today = datetime.now(timezone.utc).strftime("%Y-%m-%d")
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=list(CHECKS), choices=list(CHECKS))
    parser.add_argument("--seeds", nargs="+", type=int, help="Seeds a side (default: per robot).")
    parser.add_argument("--budget", type=int, help="Env steps a run (default: per robot).")
    parser.add_argument("--sides", nargs="+", default=list(SIDES), choices=SIDES)
    parser.add_argument("--workers", type=int, default=1, help="Runs in parallel processes.")
    parser.add_argument("--episodes", type=int, default=Protocol.episodes)
    parser.add_argument("--curve-points", type=int, default=Protocol.curve_points)
    parser.add_argument("--curve-episodes", type=int, default=Protocol.curve_episodes)
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="A robench PPO setting (JSON value), e.g. lr_schedule=linear.",
    )
    parser.add_argument(
        "--env",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="A keyword of the plain v5 env (JSON value), on both sides and in the evaluation, "
        "e.g. include_cfrc_ext_in_observation=false.",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=ROOT / "benchmarks" / "results" / f"learning-all-{today}.json",
        help="The JSON of the runs (resumed if it exists); .txt and .png go beside it.",
    )
    parser.add_argument("--docs", type=Path, help="Rewrite this page's learning tables too.")
    parser.add_argument("--report-only", action="store_true", help="Run nothing; rebuild reports.")
    parser.add_argument("--no-figure", action="store_true", help="Skip the PNG.")
    args = parser.parse_args(argv)
    out = args.out.resolve()
    data = load(out)

    def seeds_of(task: str) -> list[int]:
        return list(args.seeds) if args.seeds else list(CHECKS[task].seeds)

    wanted = {
        t: {"budget_env_steps": args.budget or CHECKS[t].budget_env_steps, "seeds": seeds_of(t)}
        for t in args.robots
    }
    if args.report_only:
        if data["runs"]:
            print(write_reports(out, data, args.docs, not args.no_figure), end="")
        elif args.docs is not None:  # the plan, before any run
            write_docs(out, report.summarize([], wanted), args.docs)
        else:
            raise SystemExit(f"{out}: no runs to report")
        return

    overrides = parse_overrides(parser, args.set)
    env = parse_env(parser, args.env, args.robots)
    protocol = Protocol(args.episodes, args.curve_points, args.curve_episodes)
    meta = data["meta"]
    stored = dict(meta)
    if data["runs"]:  # a file from before --env existed ran on the plain envs
        stored.setdefault("env", {})
    settings = (("overrides", overrides), ("env", env), ("protocol", asdict(protocol)))
    for key, value in settings:
        if key in stored and stored[key] != value:
            raise SystemExit(
                f"{out} was run with {key} {stored[key]}, not {value}: pass another --out"
            )

    meta["plan"] = merge_plan(meta.get("plan", {}), wanted)
    meta.update(overrides=overrides, env=env, protocol=asdict(protocol))
    meta.setdefault("started", datetime.now(timezone.utc).isoformat(timespec="seconds"))
    meta.setdefault("host", f"{platform.node()} ({os.cpu_count()} cores, {platform.machine()})")
    from robench.trial import _git_commit  # the commit a trial's provenance records

    meta["commit"], meta["versions"] = _git_commit(), _versions()
    todo = jobs_to_run(meta["plan"], data["runs"], args.robots, args.sides, seeds_of)
    save(out, data)
    print(
        f"# {len(todo)} runs to go, {len(data['runs'])} already in {out} "
        f"({args.workers} worker{'s' * (args.workers > 1)}); rerun the same command to resume",
        flush=True,
    )
    jobs = [(side, task, seed, steps, overrides, protocol, env) for side, task, seed, steps in todo]
    t_start = time.perf_counter()

    def finished(i: int, result: dict) -> None:
        result["commit"] = meta["commit"]  # a resumed file may span commits: each run says
        data["runs"].append(result)
        save(out, data)
        write_reports(out, data, None, figure=False)
        elapsed = (time.perf_counter() - t_start) / 60
        print(f"[{i:3d}/{len(jobs)}, {elapsed:5.1f} min] {report.run_line(result)}", flush=True)

    if args.workers <= 1:
        for i, job in enumerate(jobs, 1):
            finished(i, _job(job))
    else:
        with ProcessPoolExecutor(args.workers) as pool:
            futures = [pool.submit(_job, job) for job in jobs]
            for i, future in enumerate(as_completed(futures), 1):
                finished(i, future.result())
    print(write_reports(out, data, args.docs, not args.no_figure), end="")


if __name__ == "__main__":
    main()
