"""``robench tune``: an Optuna study of a method's and PPO's hyperparameters on a validation
set, and the overlay YAML it writes."""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import typer
from rich.table import Table

from robench.cli.app import app, console, fail, load_suite_at
from robench.words import plural


class SamplerName(str, Enum):
    tpe = "tpe"
    random = "random"


class PrunerName(str, Enum):
    median = "median"
    none = "none"


class ObjectiveName(str, Enum):
    final = "final"
    area = "area"


@app.command("tune")
def tune_command(
    suite: Path = typer.Argument(..., help="The suite whose settings the study starts from."),
    method: str = typer.Option(..., "--method", "-m", help="Method to tune."),
    task: str = typer.Option(..., "--task", "-t", help="Task to tune it on."),
    trials: int = typer.Option(20, help="Optuna trials to run (added to a resumed study)."),
    storage: str | None = typer.Option(
        None,
        help="Optuna storage URL (sqlite:///f.db, postgresql://…, journal:///f.log); "
        "default: sqlite under RESULTS/tuning/.",
    ),
    study: str | None = typer.Option(None, help="Study name (default: SUITE-METHOD-TASK)."),
    seeds: int = typer.Option(2, help="Training seeds averaged per Optuna trial."),
    budget: int | None = typer.Option(None, help="Env steps per seed (default: the suite's)."),
    k: float | None = typer.Option(None, help="k of the objective E_k (default: the method's)."),
    workers: int = typer.Option(1, help="Parallel processes sharing the study."),
    sampler: SamplerName = typer.Option(SamplerName.tpe, help="tpe or random (seeded)."),
    pruner: PrunerName = typer.Option(PrunerName.median, help="median or none."),
    results: Path = typer.Option(Path("results"), help="Results folder (default storage)."),
    overlay: Path | None = typer.Option(
        None,
        help="Where to write the tuned overlay (default RESULTS/tuning/METHOD-TASK.yaml, which "
        "git ignores; point a suite's include: at it, or copy it next to the suite).",
    ),
    space: str | None = typer.Option(
        None,
        help="Tune only these PPO knobs, comma-separated (actor_lr, critic_lr, clip_range, "
        "n_epochs, minibatch_size, ent_coef), and none of the method's own: the same search "
        "space for every method. Default: all of them and the method's own.",
    ),
    seed: int = typer.Option(0, help="Seed of the sampler."),
    objective: ObjectiveName = typer.Option(
        ObjectiveName.final,
        help="What of the held-out validation curve to maximise: its last point (final) or "
        "its mean over the budget (area).",
    ),
) -> None:
    """Tune a method's and PPO's hyperparameters with Optuna on a validation set (never the
    test set). A rerun resumes the study with new trials; a study records what it measures
    (budget, seeds, objective, the suite's settings, the search space) and refuses a resume
    that differs. Prints a line per finished trial (a live table on a terminal) and writes an
    overlay YAML a suite can include."""
    import time

    from rich.markup import escape

    from robench.cli.app import check_folder
    from robench.study.suite import SuiteError
    from robench.study.tune import (
        TuneSpec,
        default_overlay,
        estimate_seconds,
        run_study,
        storage_problem,
        write_overlay,
    )

    s = load_suite_at(suite)
    if seeds < 1:
        fail(f"--seeds must be >= 1, got {seeds}")
    if budget is not None and budget < 1:
        fail(f"--budget must be >= 1, got {budget}")
    if trials < 1 or workers < 1:
        fail(f"--trials and --workers must be >= 1, got {trials} and {workers}")
    try:
        spec = TuneSpec(
            s,
            method,
            task,
            k=k,
            seeds=seeds,
            budget_env_steps=budget,
            objective=objective.value,
            space=tuple(x.strip() for x in space.split(",") if x.strip()) if space else (),
        )
        spec.base()
    except (SuiteError, ValueError) as exc:
        fail(str(exc))
    name = study or f"{s.name}-{method}-{task}"
    # every path and the storage checked before the first trial, each mistake one line
    if storage is None:
        check_folder("--results", results, results / "tuning")
    path = overlay if overlay is not None else default_overlay(spec, results)
    if path.is_dir():
        fail(f"--overlay {path}: a folder, not a file; name the YAML, e.g. {path / 'tuned.yaml'}")
    check_folder("--overlay" if overlay is not None else "--results", path, path.parent)
    problem = storage_problem(storage, results, name)
    if problem:
        where = storage or f"sqlite under {results / 'tuning'}"
        fail(
            f"--storage {where}: {problem}; give sqlite:///path/to/file.db (a file you can "
            "write), postgresql://…, mysql://… or journal:///path/to/file.log"
        )
    seconds, _ = estimate_seconds(spec, trials, workers)
    # --budget is in env steps whatever the suite's own unit (iterations, episodes)
    base = spec.base().budget
    amount, unit = (budget, "env_steps") if budget else (base.amount, base.unit)
    from robench.study.estimate import format_duration

    console.print(
        f"tuning {method} on {task}: {plural(trials, 'trial')} × {plural(seeds, 'seed')} of "
        f"{amount:,} {unit.replace('_', ' ')}"
        f"; at most ≈ {format_duration(seconds)} on {plural(workers, 'worker')} here "
        "(pruned trials end sooner; the calibration robench check uses)",
        highlight=False,
    )
    t0 = time.perf_counter()
    progress = TuneProgress(console, trials)
    try:
        with progress:
            result = run_study(
                spec,
                trials=trials,
                results=results,
                storage=storage,
                study_name=study,
                workers=workers,
                sampler=sampler.value,
                pruner=pruner.value,
                seed=seed,
                on_trial=progress.finished,
            )
    except (SuiteError, ValueError, RuntimeError) as exc:
        fail(str(exc))
    import optuna

    done = [t for t in result.trials if t.state == optuna.trial.TrialState.COMPLETE]
    pruned = [t for t in result.trials if t.state == optuna.trial.TrialState.PRUNED]
    table = Table(
        title=f"study {result.study_name}: best trials "
        f"({result.user_attrs.get('target', 'objective')})"
    )
    for col in ("trial", "value", "settings"):
        table.add_column(col, overflow="fold")
    for t in sorted(done, key=lambda t: t.value, reverse=True)[:5]:
        table.add_row(str(t.number), f"{t.value:.4g}", _settings(t.params))
    console.print(table)
    console.print(
        f"{len(result.trials)} trials in the study ({len(done)} complete, "
        f"{len(pruned)} pruned); this run took {time.perf_counter() - t0:.0f} s"
    )
    if done:
        path = write_overlay(result, spec, path)
        import os

        rel = os.path.relpath(path, suite.parent)
        # escaped: rich would take "[results/tuning/x.yaml]" for markup and print nothing
        console.print(
            escape(f"wrote {path}: add `include: [{rel}]` to {suite} to train with it"),
            highlight=False,
        )


def _settings(params: dict) -> str:
    return ", ".join(
        f"{k.removeprefix('ppo.')}={v:.3g}"
        if isinstance(v, float)
        else f"{k.removeprefix('ppo.')}={v}"
        for k, v in params.items()
    )


class TuneProgress:
    """A line per finished trial (number, value, pruned or not, best so far, time), or on a
    terminal a live table of the trials so far with the best marked."""

    def __init__(self, console, trials: int) -> None:
        import time

        self.console, self.trials = console, trials
        self.rows: list[tuple[int, str, str, str]] = []
        self.best: tuple[float, int] | None = None
        self.t0 = time.perf_counter()
        self.live = None

    def __enter__(self) -> TuneProgress:
        if self.console.is_terminal:
            from rich.live import Live

            self.live = Live(self._table(), console=self.console, refresh_per_second=2)
            self.live.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self.live is not None:
            self.live.__exit__(*exc)

    def _table(self) -> Table:
        done = len(self.rows)
        table = Table(
            title=f"tuning: {done} of {self.trials} trials finished", title_justify="left"
        )
        for col in ("trial", "value", "state", "best so far", "time"):
            table.add_column(col, no_wrap=True, justify="right" if col != "state" else "left")
        for row in self.rows[-12:]:
            table.add_row(*row)
        return table

    def finished(self, trial) -> None:
        import time

        import optuna

        state = trial.state
        value = trial.value if state == optuna.trial.TrialState.COMPLETE else None
        if value is not None and (self.best is None or value > self.best[0]):
            self.best = (value, trial.number)
        shown = f"{value:.4g}" if value is not None else "–"
        if state == optuna.trial.TrialState.PRUNED:
            last = trial.intermediate_values
            step = max(last) if last else None
            word = "pruned" + (f" at step {step}" if step is not None else "")
        else:
            word = "complete" if value is not None else state.name.lower()
        best = "–" if self.best is None else f"{self.best[0]:.4g} (trial {self.best[1]})"
        from robench.cli.progress import format_clock

        clock = format_clock(time.perf_counter() - self.t0)
        self.rows.append((str(trial.number), shown, word, best, clock))
        if self.live is not None:
            self.live.update(self._table())
        else:  # a pipe or a log: one plain line each
            print(f"trial {trial.number}  value {shown}  {word}  best {best}  {clock}", flush=True)
