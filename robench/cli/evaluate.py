"""``robench evaluate``: score stored trials, a whole store, or a policy from another library
on any test set, and search the box for its worst case (:mod:`robench.study.scoring`,
:mod:`robench.study.worst_case`)."""

from __future__ import annotations

import os
from pathlib import Path

import typer

from robench.cli.app import app, console, err_console, fail

FORMATS = ("table", "csv", "json")


def _floats(flag: str, text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        fail(f"{flag} {text}: numbers separated by commas, e.g. 0,1,21")
    if not values or any(v < 0 for v in values):
        fail(f"{flag} {text}: numbers >= 0 separated by commas, e.g. 0,1,21")
    return values


@app.command("evaluate")
def evaluate_command(
    policies: list[str] = typer.Argument(
        ...,
        metavar="policy",
        help="What to score: a trial folder, a store or suite folder (every finished trial "
        "in it), a policy.npz, an SB3 .zip, or module:function (or file.py:function) from "
        "observations to actions.",
    ),
    task: str | None = typer.Option(
        None, "--task", "-t", help="The task of a policy that is not a trial's (a trial knows)."
    ),
    test_sets: str | None = typer.Option(
        None,
        "--test-sets",
        help="Test sets, separated by commas (a trial's own by default, else in-range): any "
        "the task declares, also one declared after training.",
    ),
    size: int | None = typer.Option(None, "--size", help="Environments per test set."),
    seed: int | None = typer.Option(None, "--seed", help="Evaluation seed (initial states)."),
    episodes: int | None = typer.Option(None, "--episodes", help="Episodes per environment."),
    stochastic: bool | None = typer.Option(
        None,
        "--stochastic/--deterministic",
        help="Sampled actions, or the mean action (default: the trial's rule, else the mean).",
    ),
    ks: str = typer.Option("0,1,21", "--k", help="The E_k to show, separated by commas."),
    cvar: float | None = typer.Option(
        None, "--cvar", help="Also the CVaR at this level: the mean of the worst share."
    ),
    mesh: int = typer.Option(
        0, "--mesh", help="Worst case over a mesh of N points per parameter (0: none)."
    ),
    search: int = typer.Option(
        0,
        "--search",
        help="Worst case by an adversarial search of N episodes over the box (0: none).",
    ),
    sampler: str = typer.Option("cmaes", "--sampler", help="The search's sampler: cmaes, tpe."),
    worst_episodes: int = typer.Option(
        1, "--worst-episodes", help="Episodes per worst-case candidate (common random numbers)."
    ),
    fresh: int = typer.Option(
        10, "--fresh", help="Fresh episodes that re-evaluate the worst parameters found."
    ),
    worst_seed: int = typer.Option(0, "--worst-seed", help="Seed of the worst-case search."),
    algo: str | None = typer.Option(
        None, "--algo", help="An SB3 zip's algorithm (PPO, SAC, ... or module:Class)."
    ),
    vecnormalize: Path | None = typer.Option(
        None, "--vecnormalize", help="The VecNormalize .pkl an SB3 policy was trained with."
    ),
    figure: Path | None = typer.Option(
        None,
        "--figure",
        help="A PNG of the return over the box with the worst point found (one policy, a "
        "two-parameter task, --mesh).",
    ),
    video: Path | None = typer.Option(
        None,
        "--video",
        help="A GIF of one episode (one policy, the mean action), rendered offscreen by "
        "MuJoCo: EGL (Debian: libegl1) or OSMesa (libosmesa6).",
    ),
    video_at: str = typer.Option(
        "worst",
        "--video-at",
        help="The video's parameters: worst (the worst found by --search, else --mesh) or "
        "name=value pairs separated by commas.",
    ),
    workers: int = typer.Option(
        0, "--workers", "-w", help="Processes for many trials (0: every core)."
    ),
    fmt: str = typer.Option("table", "--format", help="table, csv or json."),
) -> None:
    """Score policies on test sets and find their worst case, with no retraining. A trial's
    results are stored beside it (evaluations/KEY/, keyed by what was run), never over its
    own files, so a rerun reads them back and `robench report` shows a test set added after
    training. A re-evaluation of a trial's own set equals its eval.csv to the bit.

    The worst case over the parameter box: --mesh N takes the minimum over N points per
    parameter; --search N runs CMA-ES (or TPE) for N episodes, starting from the in-range
    test set's worst. Candidates share their episodes' random numbers, and the worst found is
    re-run on --fresh new episodes: that mean is the number to quote."""
    from robench.study.scoring import EvaluateOptions

    if fmt not in FORMATS:
        fail(f"--format {fmt}: one of {', '.join(FORMATS)}")
    for flag, value, low in (("--size", size, 1), ("--episodes", episodes, 1),
                             ("--mesh", mesh, 0), ("--search", search, 0),
                             ("--worst-episodes", worst_episodes, 1), ("--fresh", fresh, 1),
                             ("--workers", workers, 0)):  # fmt: skip
        if value is not None and value < low:
            fail(f"{flag}: must be >= {low}, got {value}")
    if mesh == 1:
        fail("--mesh: at least 2 points per parameter (its two ends), or 0 for none")
    if cvar is not None and not 0 < cvar <= 1:
        fail(f"--cvar: a share in (0, 1], got {cvar}")
    if sampler not in ("cmaes", "tpe"):
        fail(f"--sampler {sampler}: cmaes or tpe")
    if figure is not None and not mesh:
        fail("--figure: the figure is the mesh's; add --mesh N")
    options = EvaluateOptions(
        test_sets=None if test_sets is None else tuple(s.strip() for s in test_sets.split(",")),
        size=size, seed=seed, episodes=episodes,
        deterministic=None if stochastic is None else not stochastic,
        ks=_floats("--k", ks), cvar=cvar, mesh=mesh, search=search, sampler=sampler,
        worst_episodes=worst_episodes, fresh=fresh, worst_seed=worst_seed,
    )  # fmt: skip
    if video is not None:
        if video.suffix.lower() != ".gif":
            fail(f"--video {video}: name a .gif file")
        if video_at == "worst" and not (mesh or search):
            fail("--video: the worst parameters need --mesh or --search, or give --video-at "
                 "name=value,...")  # fmt: skip
        from robench.study.video import VideoError, offscreen_backend

        try:
            offscreen_backend()  # before anything imports MuJoCo, which reads its choice once
        except VideoError as exc:
            fail(f"--video: {exc}")
    trials, others = _sources(policies)
    if others and task is None:
        fail(f"{others[0]}: not a trial, so name its task with --task (`robench list tasks`)")
    for flag, given in (("--figure", figure), ("--video", video)):
        if given is not None and len(trials) + len(others) != 1:
            fail(f"{flag}: one policy at a time")
    results = _score(trials, others, task, options, workers or os.cpu_count() or 1,
                     algo, vecnormalize)  # fmt: skip
    if figure is not None:
        _figure(results[0], figure)
    if video is not None and "error" not in results[0]:
        _video(results[0], trials, others, video, video_at, algo, vecnormalize)
    _print(results, fmt)
    if any("error" in r for r in results):
        raise typer.Exit(1)


def _sources(policies: list[str]) -> tuple[list[Path], list[str]]:
    """Trial folders (a store expanded), and the policies that are not a trial's."""
    from robench.study.scoring import finished_trials

    trials: list[Path] = []
    others: list[str] = []
    for given in policies:
        path = Path(given)
        if path.is_dir() and not (path / "policy.npz").is_file():
            found = finished_trials(path)
            if not found:
                fail(f"{given}: no finished trial with a policy.npz in it")
            trials.extend(found)
        elif path.is_dir():
            if not (path / "trial.json").is_file():
                others.append(given)  # a folder with a policy.npz but no trial: a policy
            else:
                trials.append(path)
        else:
            others.append(given)
    return trials, others


def _score(trials, others, task_name, options, workers, algo, vecnormalize) -> list[dict]:
    from robench.registry import UnknownNameError
    from robench.study.agents import AgentError, load_agent
    from robench.study.scoring import evaluate_policy

    results: list[dict] = []
    if others:
        from robench.api import make_task

        try:
            task = make_task(task_name)
        except UnknownNameError as exc:
            fail(str(exc))
        for source in others:
            try:
                agent = load_agent(
                    source,
                    algo=algo,
                    vecnormalize=vecnormalize,
                    deterministic=options.deterministic is not False,
                ).bind(task)
                results.append(evaluate_policy(agent, task, options))  # fmt: skip
            except (AgentError, UnknownNameError) as exc:
                fail(str(exc))
            except ValueError as exc:
                fail(f"{source}: {exc}")
    if trials:
        results.extend(_score_trials(trials, options, workers))
    return results


def _score_trials(trials: list[Path], options, workers: int) -> list[dict]:
    """Many trials on ``workers`` processes: a progress bar on a terminal, a line per trial
    on stderr in a pipe (stdout keeps the table, CSV or JSON)."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    from robench.study.scoring import evaluate_folders

    if len(trials) == 1:
        try:
            return evaluate_folders(trials, options, 1)
        except KeyboardInterrupt:
            fail("stopped: what was stored stays; rerun to resume", 130)
    live = err_console.is_terminal
    progress = Progress("{task.description}", BarColumn(), MofNCompleteColumn(),
                        TimeRemainingColumn(), console=err_console, disable=not live)  # fmt: skip
    bar = progress.add_task("evaluating", total=len(trials))
    count = [0]

    def done(result: dict) -> None:
        count[0] += 1
        progress.advance(bar)
        if not live:
            what = result.get("error") or "done"
            err_console.print(f"{count[0]}/{len(trials)} {result['source']}: {what}",
                              highlight=False, markup=False)  # fmt: skip

    try:
        with progress:
            return evaluate_folders(trials, options, min(workers, len(trials)), done)
    except KeyboardInterrupt:
        fail("stopped: the trials evaluated so far are stored; rerun to resume", 130)


def _label(result: dict) -> str:
    if "trial_id" in result:
        k = "" if result.get("k") is None else f" k={result['k']:g}"
        return f"{result['method']}{k} s{result['seed']}"
    return Path(result["source"]).name or result["source"]


def rows(results: list[dict]) -> tuple[list[dict], list[dict]]:
    """The score rows (a policy and set each) and the worst-case rows (a policy and
    estimate each) of the results, flat, for a table, CSV or JSON."""
    scores, worst = [], []
    for r in results:
        if "error" in r:
            continue
        base = {"policy": _label(r), "task": r["task"], "trial_id": r.get("trial_id", "")}
        for name, summary in r["sets"].items():
            scores.append({**base, "test_set": name,
                           **{m: v for m, v in summary.items() if m != "key"}})  # fmt: skip
        for how, w in r["worst"].items():
            worst.append({**base, "how": how, **{f"param_{n}": v for n, v in w["params"].items()},
                          "worst": w["value"], "fresh_mean": w["fresh_mean"],
                          "fresh_sd": w["fresh_sd"], "found_by": w["found_by"],
                          "episodes": w["episodes"], "in_range_worst10": r["in_range_worst10"],
                          "in_range_min": r["in_range_min"]})  # fmt: skip
    return scores, worst


def _print(results: list[dict], fmt: str) -> None:
    import json

    import pandas as pd
    from rich.table import Table

    for r in results:
        if "error" in r:
            err_console.print(f"{r['source']}: {r['error']}", style="red", highlight=False,
                              markup=False)  # fmt: skip
    scores, worst = rows(results)
    if fmt == "json":
        print(json.dumps([r for r in results if "error" not in r], indent=1, default=float))
        return
    if fmt == "csv":
        frame = pd.DataFrame(scores)
        if worst:
            frame = pd.concat([frame.assign(kind="score"), pd.DataFrame(worst).assign(
                kind="worst case")], ignore_index=True)  # fmt: skip
        print(frame.to_csv(index=False), end="")
        return
    if scores:
        metrics = [c for c in scores[0] if c not in ("policy", "task", "trial_id", "test_set")]
        table = Table("policy", "set", *metrics, box=None, pad_edge=False)
        for row in scores:
            table.add_row(row["policy"], row["test_set"], *(f"{row[m]:.0f}" for m in metrics))
        console.print(table)
    if worst:
        console.print()
        table = Table("policy", "how", "worst", "fresh", "at", "worst10", box=None,
                      pad_edge=False, title="worst case over the box (fresh: mean ± sd "
                      "re-run on new episodes)", title_justify="left")  # fmt: skip
        for row in worst:
            at = ", ".join(f"{k.removeprefix('param_')} {v:.4g}" for k, v in row.items()
                           if k.startswith("param_"))  # fmt: skip
            how = row["how"] + ("*" if row["found_by"] == "test set" else "")
            table.add_row(row["policy"], how, f"{row['worst']:.0f}",
                          f"{row['fresh_mean']:.0f} ± {row['fresh_sd']:.0f}", at,
                          f"{row['in_range_worst10']:.0f}")  # fmt: skip
        console.print(table)
        if any(row["found_by"] == "test set" for row in worst):
            console.print("* the in-range test set's worst environment: the search found "
                          "none worse", highlight=False)  # fmt: skip


def _figure(result: dict, path: Path) -> None:
    from robench.report.worst_figure import worst_case_figure

    if "error" in result or "mesh" not in result["worst"]:
        return
    try:
        written = worst_case_figure(result, path)
    except ValueError as exc:
        fail(f"--figure: {exc}")
    except OSError as exc:
        fail(f"--figure {path}: cannot write it ({exc.strerror or exc})")
    err_console.print(f"wrote {written}", highlight=False)


def _video(result: dict, trials, others, path: Path, at: str, algo, vecnormalize):
    from robench.api import make_task
    from robench.study.agents import AgentError, load_agent
    from robench.study.video import VideoError, record_episode

    task = make_task(result["task"])
    if at == "worst":
        worst = result["worst"].get("search") or result["worst"]["mesh"]
        params = worst["params"]
    else:
        try:
            params = {k.strip(): float(v) for k, v in (x.split("=") for x in at.split(","))}
        except ValueError:
            fail(f"--video-at {at}: worst, or name=value pairs like density=1200,friction=0.5")
        unknown = sorted(set(params) - set(task.space.names))
        if unknown or set(params) != set(task.space.names):
            fail(f"--video-at {at}: give every parameter of {task.name}: "
                 f"{', '.join(task.space.names)}")  # fmt: skip
    source = trials[0] if trials else others[0]
    try:
        agent = load_agent(source, algo=algo, vecnormalize=vecnormalize).bind(task)
        shot = record_episode(agent, task, params, path)
    except (AgentError, VideoError) as exc:
        fail(str(exc))
    where = ", ".join(f"{k} {v:.4g}" for k, v in params.items())
    said = f"one episode at {where}, return {shot['return']:.0f} in {shot['length']} steps"
    err_console.print(f"wrote {shot['path']}: {said}", highlight=False)
