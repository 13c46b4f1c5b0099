"""What a suite will do, iteration by iteration, before it runs: the fairness check.

At an equal env-step budget, a method whose iterations are smaller gets more PPO updates, and
at small budgets that alone orders methods (measured on the first mini run: DR at 8 episodes
per iteration learned fastest, DB-UOR at 25 slowest). :func:`iteration_rows` works out, for
every method and task of a suite, the episodes and env steps of one iteration and the number
of PPO updates within the budget; :func:`fairness_warnings` says where methods differ or get
too few updates. ``robench check`` prints both.

Episode lengths are not known in advance: the figures assume every episode runs to the task's
step limit. That is exact for robots that never end early (Half Cheetah, Reacher) and, for the
others, what a trained policy does; early in training episodes are shorter, so an env-step
budget then buys *more* iterations than shown (the table marks those counts with "≥").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from robench.words import compact

__all__ = [
    "MIN_UPDATES",
    "IterationRow",
    "TestSetRow",
    "fairness_warnings",
    "iteration_row",
    "iteration_rows",
    "learning_lines",
    "test_set_rows",
]

MIN_UPDATES = 50
"""Fewer PPO updates than this in a run is warned about."""


@dataclass
class IterationRow:
    """One method on one task (every seed and k of it plans alike)."""

    task: str
    method: str
    ks: list[float]
    episodes_per_plan: int
    episodes_per_iteration: int
    env_steps_per_iteration: int
    iterations: int
    """PPO updates within the budget, with full-length episodes."""
    at_least: bool
    """True when shorter episodes would give more iterations (env-step budget, a robot that
    can fall)."""
    gradient_steps_per_iteration: int
    budget: str
    total_env_steps: int
    total_episodes: int
    notes: list[str]
    trial_env_steps: int = 0
    """Env steps one trial takes with every episode at the step limit: whole iterations, so
    an env-step or episode budget is passed by up to one iteration (the last one runs whole;
    with shorter episodes the trial ends nearer its budget, or up to an iteration past it)."""


def _minibatches(ppo, samples: int) -> int:
    if ppo.n_minibatches > 0:
        return min(ppo.n_minibatches, samples)
    if ppo.minibatch_size == 0:
        return 1
    return math.ceil(samples / min(ppo.minibatch_size, samples))


def iteration_row(trial, ks: list[float] | None = None) -> IterationRow:
    """The iteration arithmetic of one trial (:class:`robench.spec.Trial`, or a spec to
    resolve; see the module docstring)."""
    from robench.spec import resolve

    trial = resolve(trial)
    task, method, ppo = trial.task, trial.method, trial.ppo
    length = task.max_episode_steps
    per_plan = method.episodes_per_plan
    # the core pulls whole plans until steps_per_iteration steps are sampled
    rounds = max(1, math.ceil(ppo.steps_per_iteration / (per_plan * length)))
    episodes = rounds * per_plan
    steps = episodes * length
    b = trial.budget
    if b.unit == "env_steps":
        iterations = math.ceil(b.amount / steps)
    elif b.unit == "episodes":
        iterations = math.ceil(b.amount / episodes)
    else:
        iterations = b.amount
    return IterationRow(
        task=trial.spec.task,
        method=trial.spec.method,
        ks=ks if ks is not None else ([] if trial.k is None else [trial.k]),
        episodes_per_plan=per_plan,
        episodes_per_iteration=episodes,
        env_steps_per_iteration=steps,
        iterations=iterations,
        at_least=b.unit == "env_steps" and task.terminates_early,
        gradient_steps_per_iteration=ppo.n_epochs * _minibatches(ppo, steps),
        budget=str(b),
        total_env_steps=b.amount if b.unit == "env_steps" else iterations * steps,
        total_episodes=iterations * episodes,
        notes=method.explain(iterations),
        trial_env_steps=iterations * steps,
    )


def iteration_rows(suite) -> list[IterationRow]:
    """One row per (task, method) of a suite, in the suite's order; the k values of a UOR
    method share the row (k changes the weights, not the plan)."""
    firsts: dict[tuple[str, str], object] = {}
    ks: dict[tuple[str, str], list[float]] = {}
    for t in suite.trials:
        key = (t.spec.task, t.spec.method)
        firsts.setdefault(key, t)
        if t.k is not None and t.k not in ks.setdefault(key, []):
            ks[key].append(t.k)
    return [iteration_row(spec, ks.get(key, [])) for key, spec in firsts.items()]


def fairness_warnings(rows: list[IterationRow]) -> list[str]:
    """Where the methods of one task plan different numbers of episodes per iteration, and
    where a method gets fewer than :data:`MIN_UPDATES` PPO updates."""
    out = []
    by_task: dict[str, list[IterationRow]] = {}
    for r in rows:
        by_task.setdefault(r.task, []).append(r)
    for task, group in by_task.items():
        sizes = {r.method: r.episodes_per_iteration for r in group}
        if len(set(sizes.values())) > 1:
            listed = ", ".join(f"{m} {n}" for m, n in sizes.items())
            out.append(
                f"{task}: methods plan different episodes per iteration ({listed}); smaller "
                "iterations mean more PPO updates at the same budget, which alone can order "
                "methods. Give every method the same (e.g. episodes_per_round = blocks = n1·n2)."
            )
    for task, group in by_task.items():
        few = [r for r in group if r.iterations < MIN_UPDATES]
        if few:
            listed = ", ".join(f"{r.method} {r.iterations}" for r in few)
            out.append(
                f"{task}: fewer than {MIN_UPDATES} PPO updates when episodes run to the step "
                f"limit ({listed}); raise the budget or plan fewer episodes per iteration."
            )
    return out


@dataclass
class TestSetRow:
    """One test set of a suite: what every trial is evaluated on after training."""

    __test__ = False  # not a pytest class, despite the name

    name: str
    environments: int
    """Test environments drawn (the suite's ``evaluation.test_size``)."""
    episodes: int
    """Episodes per environment."""
    distributions: dict[str, str]
    """Per task of the suite, the set's distribution of each parameter, in words."""


def test_set_rows(suite) -> list[TestSetRow]:
    """The test sets of a suite (its ``evaluation.test_sets``, the same for every trial)."""
    if not suite.trials:
        return []
    ev = suite.trials[0].evaluation
    tasks = list({t.spec.task: t.task for t in suite.trials}.values())
    rows = []
    for name in ev.test_sets:
        described = {}
        for task in tasks:
            dist = task.test_set(name)
            described[task.name] = ", ".join(f"{n} {dist.describe(n)}" for n in dist.box.names)
        rows.append(TestSetRow(name, ev.test_size, ev.episodes, described))
    return rows


test_set_rows.__test__ = False  # type: ignore[attr-defined]


def learning_lines(suite) -> list[str]:
    """What each task of ``suite`` is known to learn at its budget: the task's
    :meth:`~robench.task.Task.learning_notes` nearest the suite's largest budget on it (the
    largest at or below it, else the smallest above), with how the two budgets compare; a task
    with no notes says so. Empty for a suite without trials."""
    budgets: dict[str, int] = {}
    tasks: dict[str, object] = {}
    for t in suite.trials:
        steps = iteration_row(t).total_env_steps
        budgets[t.spec.task] = max(budgets.get(t.spec.task, 0), steps)
        tasks.setdefault(t.spec.task, t.task)
    if not tasks:
        return []
    lines = [
        "what each task is known to learn, from committed runs (docs/learning.md; the "
        "learning checks train on the plain env with an update every 2,000 env steps or so, "
        "and fewer updates learn less per env step):"
    ]
    for name, task in tasks.items():
        budget = budgets[name]
        notes = sorted(task.learning_notes(), key=lambda n: n.env_steps)
        if not notes:
            lines.append(f"  {name} at {compact(budget)}: no learning check committed")
            continue
        below = [n for n in notes if n.env_steps <= budget]
        note = below[-1] if below else notes[0]
        at = "at this budget" if note.env_steps == budget else f"at {compact(note.env_steps)}"
        if note.env_steps > budget:
            at = f"only measured {at}"
        line = f"  {name} at {compact(budget)}: {at}, {note.score}; {note.means}"
        lines.append(f"{line} ({note.source})")
    return lines
