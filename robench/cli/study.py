"""A suite: ``robench check`` (what it will do, its budgets and fairness warnings; writes
nothing) and ``robench run`` (train every trial not done yet into the store), with their
tables."""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import typer

from robench.cli.app import (
    _StopOnTerm,
    _Terminated,
    app,
    check_folder,
    console,
    err_console,
    fail,
    load_suite_at,
)
from robench.words import compact, plural


class ExecutorName(str, Enum):
    local = "local"
    ray = "ray"


def _joined(only: list[str] | None) -> str | None:
    """Repeated ``--only`` options as one filter: their fields add up (a value list per field),
    so none is silently dropped."""
    return ",".join(only) if only else None


def _budget_text(budget) -> str:
    """``12k env steps``, ``500 iterations``: a budget in a table cell that stays short."""
    unit = "steps" if budget.unit == "env_steps" else budget.unit
    return f"{compact(budget.amount)} {unit}"


LIST_TRIALS_UP_TO = 50
"""``robench check`` lists the trials of a suite this small unless told otherwise; a larger one
(the paper's 360) would push what the reader asked for, the summary and the estimate, off the
screen."""


def _print_trials(suite, results: Path | None = None) -> None:
    """The suite's trials, one row each, fitted to the console's width."""
    from robench.report.formats import print_fitted
    from robench.study.store import TrialStore

    done = TrialStore(results, suite.name).done_ids() if results is not None else set()
    header = ["trial id", "method", "k", "task", "seed", "budget", "status"]
    body = [
        [
            t.id,
            t.spec.method,
            "" if t.k is None else f"{t.k:g}",
            t.spec.task,
            str(t.seed),
            _budget_text(t.budget),
            "done" if t.id in done else "to run",
        ]
        for t in suite.trials
    ]
    from rich import box

    title = f"suite {suite.name}: {len(suite.trials)} trials"
    print_fitted(console, header, body, title, box=box.SIMPLE_HEAD)
    if results is not None:
        ids = [t.id for t in suite.trials if t.id in done]
        console.print(_made_by(TrialStore(results, suite.name), ids, len(suite.trials)),
                      highlight=False)  # fmt: skip


def _made_by(store, ids: list[str], planned: int) -> str:
    """``40 of 72 done, 32 to run; the done ones made by core v0 under mujoco …, numeric
    platform …``: what made the finished trials, from their records, so that a study's dry
    run shows whether they all share one core version and one numeric platform."""
    import pandas as pd

    from robench import environment
    from robench.record import TrialRecord
    from robench.study.provenance import trial_provenance

    text = f"{len(ids)} of {planned} done, {planned - len(ids)} to run"
    if not ids:
        return text + "."
    rows = pd.DataFrame({"status": "done", "path": [store.path(t) for t in ids]})
    prov = trial_provenance(rows)

    def counted(one: str, many: str, counts: dict[str, int]) -> str:
        if len(counts) == 1:
            return f"{one}{next(iter(counts))}"
        each = "; ".join(f"{name}: {n}" for name, n in counts.items())
        return f"{len(counts)} {many} ({each})"

    made = (
        f"{text}; the done ones made by "
        f"{counted('core ', 'core versions', prov['core_versions'])}, under "
        f"{counted('', 'sets of versions and platforms', prov['environments'])}"
    )
    records = [r for r in map(TrialRecord.read_or_none, rows["path"]) if r is not None]
    unplatformed = sum(environment.PLATFORM not in environment.coordinates(r.provenance)
                       for r in records)  # fmt: skip
    if unplatformed:
        made += f" ({unplatformed} of {len(ids)} recorded no numeric platform)"
    return made + "."


@app.command("check")
def check_command(
    suite: Path = typer.Argument(..., help="A suite YAML file."),
    only: list[str] | None = typer.Option(
        None, help="Filter: method=…,task=…,seed=…,k=… (repeat a field, or the option)."
    ),
    trials: bool | None = typer.Option(
        None,
        "--trials/--no-trials",
        help=f"List every trial (default: when the suite has at most {LIST_TRIALS_UP_TO}).",
        show_default=False,
    ),
    workers: list[int] | None = typer.Option(
        None,
        "--workers",
        "-w",
        min=1,
        help="Estimate the suite's wall time on this many workers (repeat for several, e.g. "
        "-w 2 -w 64), from training and evaluation rates of each task measured here once "
        "(a few seconds per task) and cached.",
    ),
    recalibrate: bool = typer.Option(
        False, help="With --workers: measure the rates again instead of using the cache."
    ),
    plugins: bool = typer.Option(
        True,
        "--plugins/--no-plugins",
        help="--no-plugins: run none of the suite's plugins (its Python code); check that "
        "their files exist under the suite's folder and match their pins, and mark the names "
        "they would provide as not checked.",
    ),
) -> None:
    """Validate a suite and say what it will do, before anything runs. It lists the trials,
    the episodes and env steps of one iteration and the PPO updates each method gets within
    its budget, what each method does with them (warm-up, κ schedule, blocks, clusters), and
    warnings where methods are not compared on equal terms. With --workers, how long it will
    take. Writes nothing in the project (the calibration cache lives in ~/.cache/robench);
    exit code 0 even with warnings."""
    from rich.markup import escape

    from robench.study.check import fairness_warnings, iteration_rows, learning_lines

    s = load_suite_at(suite, _joined(only), run_plugins=plugins)
    for info in s.plugins if not plugins else []:
        err_console.print(
            f"plugin {info.name} (sha256 {info.sha256[:12]}): not run (--no-plugins)",
            highlight=False,
        )
    for kind, names in s.unchecked.items():
        for name in names:
            console.print(f"{kind[:-1]} {name}: provided by a plugin, not checked", highlight=False)
    if trials is None:
        trials = len(s.trials) <= LIST_TRIALS_UP_TO
    if trials:
        _print_trials(s)
    rows = iteration_rows(s)
    # the summary and the estimate first, then the detail behind them
    totals = s.budget_totals()
    steps = sum(r.total_env_steps * _seeds_times_ks(s, r) for r in rows)
    episodes = sum(r.total_episodes * _seeds_times_ks(s, r) for r in rows)
    line = f"{len(s.trials)} trials; budget in all: " + ", ".join(
        f"{v:,} {k.replace('_', ' ')}" for k, v in totals.items()
    )
    if set(totals) == {"env_steps"}:
        line += f" (≈ {episodes:,} episodes at full length)"
    else:
        line += f" (≈ {steps:,} env steps and {episodes:,} episodes at full length)"
    if not trials:
        line += "; `--trials` lists them"
    console.print(line)
    if workers:
        for text in _estimate_lines(s, workers, recalibrate):
            console.print(text, highlight=False)
    _print_iterations(rows)
    console.print(
        "ep/it, steps/it: one iteration with every episode at the step limit; updates: PPO "
        "updates in the budget (≥: more while a robot that can fall has short episodes); "
        "grad/it: gradient steps per update; budget: env steps (it: iterations, ep: episodes), "
        "and in brackets, where it differs, what a trial takes: its env steps with every episode "
        "at the step limit, in whole iterations (the last runs whole: a budget is passed by up "
        "to one iteration)"
    )
    tasks_of: dict[tuple[str, str], list[str]] = {}
    for r in rows:
        for note in r.notes:
            tasks_of.setdefault((r.method, note), []).append(r.task)
    all_tasks = {r.task for r in rows}
    for (method, note), tasks in tasks_of.items():
        where = "" if set(tasks) == all_tasks else f" ({', '.join(tasks)})"
        console.print(f"  {method}{where}: {note}", highlight=False)
    for text in _test_sets_lines(s):
        console.print(escape(text), highlight=False)
    for text in learning_lines(s):
        console.print(escape(text), highlight=False)
    if not workers:
        console.print(
            "how long it takes: `robench check SUITE -w 2 -w 64` (2 and 64 workers; measures "
            "each task's rates once, a few seconds each, then cached)",
            highlight=False,
        )
    for w in fairness_warnings(rows):
        err_console.print(f"[yellow]warning:[/] {w}", highlight=False)


def _estimate_lines(suite, workers: list[int], recalibrate: bool) -> list[str]:
    """The wall-time estimate of ``robench check --workers``."""
    from robench.study.estimate import cache_path, estimate_suite, format_duration

    def calibrating(task: str, detail: str) -> None:
        # a task calibrated at two PPO settings says which, not the same line twice
        at = f" at {detail}" if detail else ""
        err_console.print(f"calibrating {task}{at} (a short trial, cached afterwards) …")

    est = estimate_suite(suite.trials, refresh=recalibrate, on_calibrate=calibrating)
    parts, said_here = [], set()
    for n in workers:
        here = format_duration(est.wall_seconds(n, here=True))
        if n <= est.cores:
            parts.append(f"≈ {here} on {n} worker{'s' * (n > 1)} here")
            said_here.add(here)
        else:
            cluster = format_duration(est.wall_seconds(n, here=False))
            parts.append(f"≈ {cluster} on {n} workers of a cluster")
    if any(n > est.cores for n in workers):
        # what this machine can do, said once (it read "4.8 days on 2 workers here, ≈ 3.6 h
        # on 64 workers (4.8 days here, 2 cores)")
        here = format_duration(est.wall_seconds(est.cores, here=True))
        cores = plural(est.cores, "core")
        parts[-1] += (
            f" (this machine has {cores})" if here in said_here else f" (≈ {here} here, on {cores})"
        )
    lines = [f"estimated wall time: {', '.join(parts)}"]
    by_task: dict[str, list] = {}
    for c in est.calibrations:
        by_task.setdefault(c.task, []).append(c)

    def span(values: list[float]) -> str:
        lo, hi = min(values), max(values)
        return f"{lo:,.0f}" if round(lo) == round(hi) else f"{lo:,.0f}–{hi:,.0f}"

    rates = ", ".join(
        f"{task} {span([c.train_steps_per_s for c in cs])}/{span([c.eval_steps_per_s for c in cs])}"
        for task, cs in by_task.items()
    )
    lines.append(
        f"  {len(suite.trials)} trials, {format_duration(est.total_seconds)} of worker time; "
        f"env steps/s training/evaluation: {rates} (one worker; calibration "
        f"{'measured now' if est.measured_now else 'from ' + str(cache_path())}; episodes "
        "at the step limit; a cluster worker as fast as a core here)"
    )
    busy = sorted({c.task for c in est.calibrations if c.busy(est.cores)})
    if busy:
        lines.append(
            f"  note: the machine was busy while calibrating {', '.join(busy)}, so these "
            "figures lean long; run with --recalibrate when it is quiet"
        )
    return lines


def _test_sets_lines(suite) -> list[str]:
    """What every trial of the suite is evaluated on, tasks with the same bands together."""
    from robench.study.check import test_set_rows

    rows = test_set_rows(suite)
    if not rows:
        return []
    r0 = rows[0]
    lines = [
        f"test sets: {len(rows)}, each {plural(r0.environments, 'environment')} × "
        f"{plural(r0.episodes, 'episode')} "
        f"({plural(len(rows) * r0.environments * r0.episodes, 'test episode')} per trial; "
        "the same environments for every trial)"
    ]
    for r in rows:
        by_text: dict[str, list[str]] = {}
        for task, text in r.distributions.items():
            by_text.setdefault(text, []).append(task)
        where = "; ".join(f"{', '.join(tasks)}: {text}" for text, tasks in by_text.items())
        lines.append(f"  {r.name}: {where}")
    return lines + _curve_lines(suite)


def _curve_lines(suite) -> list[str]:
    """What the held-out curves cost, at most (every validation episode to the step limit),
    beside the training steps of the trials whose budget is in env steps."""
    curved = [t for t in suite.trials if t.evaluation.curve is not None]
    if not curved:
        return []
    c, ev = curved[0].evaluation.curve, curved[0].evaluation
    cost, measured, trained = 0, 0, 0  # measured: the cost of env-step-budget trials
    for t in curved:
        curve = t.evaluation.curve
        limit = t.task.max_episode_steps
        steps = len(curve.shares) * curve.size * t.evaluation.episodes * limit
        cost += steps
        if t.budget.unit == "env_steps":
            measured, trained = measured + steps, trained + t.budget.amount
    share = f" ({measured / trained:.0%} of their training steps)" if trained else ""
    if trained and measured != cost:
        share = f"; {share.strip(' ()')} where the budget is in env steps"
    return [
        f"held-out curve: {len(c.shares)} points × {c.size} validation environments × "
        f"{plural(ev.episodes, 'episode')} per trial, at most {cost:,} env steps in all{share}"
    ]


def _budget_cell(budget: str, takes: str) -> str:
    """``8M`` when a trial takes its budget, else ``12k (16k)`` or ``1k it (5M)``."""
    return budget if budget == takes else f"{budget} ({takes})"


def _print_iterations(rows) -> None:
    """What one iteration of each method and task is, fitted to the console's width."""
    from rich import box

    from robench.report.formats import print_fitted

    # the budget and what a trial takes share a column (apart, "takes" alone made a
    # continuation table at 80 columns): "8M" when they agree, "12k (16k)" when not
    # and the ks stand beside their method: as columns of their own, the table was wider than
    # 80 columns with the longest task names
    header = ["task", "method (k)", "ep/it", "steps/it", "updates", "grad/it", "budget"]
    units = {"env_steps": "", "iterations": " it", "episodes": " ep"}
    body = []
    for r in rows:
        amount, unit = r.budget.split(" ", 1)
        unit = units.get(unit.replace(" ", "_"), unit)
        body.append(
            [
                r.task,
                " ".join([r.method, ",".join(f"{k:g}" for k in r.ks)]).strip(),
                f"{r.episodes_per_iteration:,}",
                compact(r.env_steps_per_iteration),
                ("≥" if r.at_least else "") + f"{r.iterations:,}",
                f"{r.gradient_steps_per_iteration:,}",
                _budget_cell(f"{compact(int(amount.replace(',', '')))}{unit}",
                             compact(r.trial_env_steps)),
            ]
        )  # fmt: skip
    print_fitted(
        console,
        header,
        body,
        "one iteration and the updates in the budget",
        keys=2,
        justify=["left"] * 2 + ["right"] * 5,
        box=box.SIMPLE_HEAD,
        pad_edge=False,
        padding=(0, 1),
        collapse_padding=True,
        show_edge=False,
    )


def _seeds_times_ks(suite, row) -> int:
    return sum(1 for t in suite.trials if (t.spec.task, t.spec.method) == (row.task, row.method))


def _with_tensorboard(progress, suite, results: Path, logdir: Path):
    """The progress display, and a TensorBoard sink fed the same rows (the driver's)."""
    from robench.study.runner import RunEvents
    from robench.study.tracking import TensorBoardSink

    try:
        sink = TensorBoardSink(logdir, {t.id: t.to_dict() for t in suite.trials})
    except ImportError as exc:
        fail(str(exc))
    store = results / suite.name

    class Both(RunEvents):
        def start(self, todo, skipped: int) -> None:
            progress.start(todo, skipped)

        def trial_progress(self, trial_id: str, row) -> None:
            progress.trial_progress(trial_id, row)
            sink.trial_progress(trial_id, row)

        def finished(self, trial_id: str, status: str) -> None:
            progress.finished(trial_id, status)
            sink.finished(trial_id, store / trial_id if status == "done" else None)

    return Both()


@app.command("run")
def run_command(
    suite: Path = typer.Argument(..., help="A suite YAML file (see docs/suites.md)."),
    results: Path = typer.Option(Path("results"), help="Results folder (the store)."),
    workers: int | None = typer.Option(
        None, help="Parallel trials (default: the number of cores)."
    ),
    executor: ExecutorName = typer.Option(ExecutorName.local, help="local or ray."),
    address: str | None = typer.Option(None, help="Ray cluster address (with --executor ray)."),
    only: list[str] | None = typer.Option(
        None,
        help="Run only matching trials: method=…,task=…,seed=…,k=… (repeat a field, or the "
        "option: --only task=hopper --only task=reacher is task=hopper,task=reacher).",
    ),
    dry_run: bool = typer.Option(
        False,
        "--dry-run",
        help="Show what would run, and which core version and numeric platform made the "
        "trials already done; write nothing.",
    ),
    replace: bool = typer.Option(
        False, "--replace", help="Make this plan the suite's when the store holds another one."
    ),
    rerun_stale: bool = typer.Option(
        False,
        "--rerun-stale",
        help="Also retrain done trials of other or unknown declared versions.",
    ),
    checkpoint_every: float = typer.Option(
        300.0,
        "--checkpoint-every",
        help="Seconds between mid-trial checkpoints (0: none); a rerun resumes from them.",
    ),
    retries: int = typer.Option(
        1,
        "--retries",
        help="Run a trial again, from its last checkpoint, when its worker is lost (killed, "
        "out of memory, node gone); a trial whose own code raises is not retried.",
    ),
    tensorboard: Path | None = typer.Option(
        None,
        "--tensorboard",
        help="Write TensorBoard event files here as trials run, one run per trial (default: "
        "the suite's tensorboard: setting, relative to --results; none).",
    ),
    quiet: bool = typer.Option(
        False, "--quiet", "-q", help="No progress display: failures and the summary only."
    ),
    log_every: float = typer.Option(
        60.0,
        "--log-every",
        help="In a pipe or a file (not a terminal): seconds between the progress lines of the "
        "running trials (0: only a line per finished trial).",
    ),
) -> None:
    """Run every trial of a suite that is not done yet, storing each as it finishes. A rerun
    skips finished trials and retrains incomplete ones, resuming from their checkpoints.
    Ctrl-C or `kill PID` (SIGTERM) stops cleanly and keeps what is done; a run started in
    the background by a script ignores Ctrl-C's SIGINT, so stop it with `kill`. One run per
    suite store at a time."""
    from robench.cli.progress import suite_progress
    from robench.study.executors import make_executor
    from robench.study.runner import StoreError, run_suite
    from robench.study.suite import SuiteError, parse_only

    s = load_suite_at(suite)
    try:
        filters = parse_only(_joined(only)) if only else None
        selected = s.only(filters) if filters else s
    except SuiteError as exc:
        fail(str(exc))
    from robench.study.runner import environment_note

    note = environment_note(s, results)
    if note:
        err_console.print(f"[yellow]warning:[/] {note}", highlight=False, soft_wrap=True)
    if dry_run:  # what the real run would refuse, it refuses here too, with its exit code
        from robench.study.runner import check_manifest
        from robench.study.store import TrialStore

        try:
            check_manifest(s, TrialStore(results, s.name), replace)
        except StoreError as exc:
            fail(str(exc))
        _print_trials(selected, results)
        return
    if workers is not None and workers < 1:
        fail(f"--workers must be >= 1, got {workers}")
    if retries < 0:
        fail(f"--retries must be >= 0, got {retries}")
    if not checkpoint_every >= 0:
        fail(f"--checkpoint-every must be >= 0 seconds, got {checkpoint_every}")
    if not log_every >= 0:
        fail(f"--log-every must be >= 0 seconds, got {log_every}")
    logdir = tensorboard
    if logdir is None and s.model.tensorboard:
        logdir = results / s.model.tensorboard
    check_folder("--results", results, results / s.name)
    if logdir is not None:
        check_folder("--tensorboard", logdir)
    try:
        ex = make_executor(executor.value, workers, address)
        notes = ex.connect()  # a refused token or an unreachable cluster fails here, on one line
    except (ValueError, RuntimeError) as exc:
        fail(str(exc))
    from rich.markup import escape

    for text in notes:  # escaped: an IPv6 address in brackets is markup to rich
        err_console.print(f"[yellow]warning:[/] {escape(text)}", highlight=False)
    try:
        with _StopOnTerm(), suite_progress(console, quiet, log_every) as progress:
            events = progress
            if logdir is not None:
                events = _with_tensorboard(progress, s, results, logdir)
            summary = run_suite(
                s,
                results,
                ex,
                events=events,
                only=filters,
                replace=replace,
                rerun_stale=rerun_stale,
                checkpoint_every_s=checkpoint_every,
                retries=retries,
            )
    except StoreError as exc:
        fail(str(exc))
    except KeyboardInterrupt as exc:
        ex.shutdown()
        what = "terminated" if isinstance(exc, _Terminated) else "interrupted"
        err_console.print(
            f"[yellow]{what}:[/] finished trials and checkpoints are kept; rerun to resume.",
            highlight=False,
        )
        raise typer.Exit(143 if isinstance(exc, _Terminated) else 130) from None
    extra = ""
    if summary.resumed:
        extra += f", {summary.resumed} resumed from a checkpoint"
    if summary.retrained_incomplete:
        extra += f", {summary.retrained_incomplete} of them incomplete before"
    if summary.retried:
        extra += (
            f", {summary.retried} retried after losing their worker "
            f"({summary.retries_resumed} from a checkpoint)"
        )
    console.print(
        f"suite {s.name}: {summary.done} trained{extra}, {summary.skipped} already done, "
        f"{summary.failed} failed, of {summary.total} ({summary.seconds:.0f} s) → "
        f"{results / s.name}",
        soft_wrap=True,  # one line, never a path broken in two
    )
    for note in summary.discarded_checkpoints:
        err_console.print(f"[yellow]note:[/] {note}; the trial started over", highlight=False)
    if summary.stale and not rerun_stale:
        err_console.print(
            f"[yellow]warning:[/] {plural(summary.stale, 'done trial')} ran under other or unknown "
            "declared versions than this checkout's; `robench run --rerun-stale` retrains them",
            highlight=False,
        )
    if summary.failed:
        raise typer.Exit(1)
