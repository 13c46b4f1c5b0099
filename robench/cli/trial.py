"""One trial: ``robench train`` (train, evaluate and write its files) and ``robench export``
(its policy as a Stable-Baselines3 zip)."""

from __future__ import annotations

from pathlib import Path

import typer

from robench.cli.app import app, check_folder, console, fail


@app.command("train")
def train_command(
    method: str = typer.Option(..., "--method", "-m", help="Method name (`robench list methods`)."),
    task: str = typer.Option(..., "--task", "-t", help="Task name (`robench list tasks`)."),
    # a default, as every other seed option of robench has one; 2: the paper's first
    seed: int = typer.Option(2, "--seed", "-s", help="Seed of the trial (paper: 2, 4, ..., 12)."),
    steps: int = typer.Option(
        ...,
        "--steps",
        "-n",
        help="Training budget in env steps sampled (the last iteration "
        "runs whole, so a trial may take a little more).",
    ),
    out: Path = typer.Option(..., "--out", "-o", help="Folder for the trial's files."),
    k: float | None = typer.Option(
        None, "--k", help="Preference degree k of a UOR method (E_k: worst of k+1 envs)."
    ),
    test_size: int = typer.Option(100, help="Test environments per test set."),
    test_sets: str = typer.Option(
        "in-range",
        "--test-sets",
        help="Test sets to evaluate on, separated by commas: in-range (drawn from D, the "
        "paper's), out-of-range (bands just outside the ranges).",
    ),
    grid_cells: int = typer.Option(10, help="Heat-map cells per parameter (0: no grid)."),
    grid_per_cell: int = typer.Option(2, help="Test environments per heat-map cell."),
    settings: list[str] = typer.Option(
        [],
        "--set",
        help="Set one typed knob, SCOPE.KEY=VALUE: ppo.ent_coef=0.01, "
        "ppo.hidden_sizes=[128,128], method.episodes_per_round=16 (repeat for more). It is "
        "checked, and recorded in the trial's spec.",
    ),
) -> None:
    """Train one trial end to end and write its files into OUT. It trains, evaluates on the
    test sets and the heat-map grid, and writes policy.npz, curve.csv, eval.csv, grid.csv and
    trial.json."""
    from robench.cli.progress import TrainProgress
    from robench.method import make_method
    from robench.trial import EvalConfig, TrialSpec, resolve, run_trial, write_trial

    if steps <= 0:  # before the spec, whose message would name the suite's key, not the flag
        fail(f"--steps: must be a whole number > 0, got {steps}")
    from robench._typing import FieldError
    from robench.spec import settings_from_pairs

    try:
        ppo, method_config = settings_from_pairs(settings)
    except ValueError as exc:
        fail(str(exc))
    if k is not None and "k" in method_config:
        fail("--k and --set method.k: give k once")
    if k is not None:
        if make_method(method).k is None:
            fail(f"--k: method {method!r} has no preference degree (UOR methods take k)")
        method_config["k"] = k
    try:
        evaluation = EvalConfig(
            test_size=test_size,
            grid_cells=grid_cells,
            grid_per_cell=grid_per_cell,
            test_sets=tuple(n.strip() for n in test_sets.split(",")),
        )
        spec = TrialSpec(
            method, task, seed, steps, method_config=method_config, ppo=ppo, evaluation=evaluation
        )
        trial = resolve(spec)
    except FieldError as exc:  # a value of a knob: name the --set that gave it
        name = exc.field.split(".")[0]
        if name == "k" and k is not None:  # from --k, not --set
            fail(f"--k: {exc.problem}")
        scope = "ppo" if name in ppo else "method" if name in method_config else None
        fail(f"--set {scope}.{exc.field}: {exc.problem}" if scope else str(exc))
    except ValueError as exc:
        fail(str(exc))
    check_folder("--out", out)
    with TrainProgress(console, trial.budget, f"{method} on {task}, seed {seed}") as progress:
        result = run_trial(trial, callback=progress.update)
        progress.evaluating()
    write_trial(result, out)
    # a line each, so that no number is cut from its name at 80 columns
    console.print(
        f"[bold]{result.trial_id}[/]: {result.info['env_steps']:,} env steps in "
        f"{result.info['train_seconds']:.0f} s",
        highlight=False,
    )
    for name, summary in result.info["test_sets"].items():
        console.print(
            ("test: " if name == "in-range" else f"test {name}: ")
            + "  ".join(f"{metric} {value:.1f}" for metric, value in summary.items()),
            highlight=False,
        )
    console.print(f"wrote {out}/ (trial.json, curve.csv, eval.csv, grid.csv, policy.npz)")


@app.command("export")
def export_command(
    policy: Path = typer.Argument(..., help="A policy.npz written by `robench train`."),
    sb3: Path = typer.Option(..., "--sb3", help="Write a Stable-Baselines3 PPO zip here."),
) -> None:
    """Export a policy to Stable-Baselines3. Then `PPO.load(OUT).predict(obs,
    deterministic=True)` equals robench's action (observation normalisation included).

    The zip needs stable_baselines3 and torch to load, not robench: the normaliser's code
    travels in it. Like any SB3 zip with pickled code, it loads under the Python minor
    version that wrote it (another one needs SB3's custom_objects)."""
    from robench.export import to_sb3
    from robench.ppo.policy import Policy

    if not policy.exists():
        fail(f"{policy}: no such file")
    if sb3.is_dir():
        fail(f"--sb3 {sb3}: a folder, not a file; name the zip, e.g. {sb3 / 'policy.zip'}")
    check_folder("--sb3", sb3, sb3.parent)
    try:
        loaded = Policy.load(policy)
    except (ValueError, OSError, KeyError) as exc:
        fail(f"{policy}: cannot read a robench policy ({exc})")
    try:
        written = to_sb3(loaded, sb3)
    except OSError as exc:  # the folder was checked; a full disk, say, can still refuse
        fail(f"--sb3 {sb3}: cannot write it ({exc.strerror or exc})")
    console.print(f"wrote {written}")
