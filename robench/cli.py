"""The ``robench`` command line. Each command parses its options, calls one library function
and renders the result with the one rich Console; no logic lives here."""

from __future__ import annotations

import sys
from enum import Enum

import typer
from rich.console import Console
from rich.table import Table

app = typer.Typer(
    name="robench",
    help="A declarative benchmark harness for robust RL (UOR-RL and its baselines).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console()
err_console = Console(stderr=True)


class ListWhat(str, Enum):
    all = "all"
    tasks = "tasks"
    methods = "methods"


def _version(value: bool) -> None:
    if value:
        from robench import __version__

        console.print(f"robench {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """robench: train robust-RL methods on parametric MuJoCo tasks and report the UOR-RL
    paper's tables. Start with `robench list`."""


def _fail(message: str, code: int = 2) -> None:
    err_console.print(f"[bold red]error:[/] {message}", highlight=False)
    raise typer.Exit(code)


@app.command("list")
def list_command(
    what: ListWhat = typer.Argument(ListWhat.all, help="What to list: all, tasks or methods."),
) -> None:
    """List the registered tasks (with their parameters, ranges and distributions) and methods."""
    from robench.api import list_tasks
    from robench.registry import methods

    if what in (ListWhat.all, ListWhat.tasks):
        table = Table(title="Tasks", show_lines=True)
        for col in (
            "task",
            "gym id",
            "steps",
            "parameter",
            "range",
            "uniform (DR-U, EPOpt, MRPO)",
            "D (test set; DR-G, UOR)",
            "description",
        ):
            table.add_column(col, overflow="fold")
        for task in list_tasks():
            rows = list(task.space.params)
            for i, p in enumerate(rows):
                first = i == 0
                table.add_row(
                    task.id if first else "",
                    getattr(task, "gym_id", "") if first else "",
                    str(task.max_episode_steps) if first else "",
                    p.label,
                    f"[{p.low:g}, {p.high:g}]",
                    task.uniform.describe(p.name),
                    task.dist.describe(p.name),
                    task.description if first else "",
                )
        console.print(table)
    if what in (ListWhat.all, ListWhat.methods):
        names = methods.names()
        if not names:
            console.print("Methods: none registered.")
        else:
            table = Table(title="Methods")
            table.add_column("method")
            table.add_column("summary", overflow="fold")
            for name in names:
                obj = methods.get(name)
                doc = (obj.__doc__ or "").strip().splitlines()
                table.add_row(name, doc[0] if doc else "")
            console.print(table)


def main() -> None:
    """Console-script entry point: known user errors become one red line and exit code 2."""
    from robench.registry import UnknownNameError

    try:
        app()
    except UnknownNameError as exc:
        err_console.print(f"[bold red]error:[/] {exc}", highlight=False)
        sys.exit(2)


if __name__ == "__main__":  # pragma: no cover
    main()
