"""``robench list``: the registered tasks and methods, as tables or as JSON."""

from __future__ import annotations

import sys
from enum import Enum
from pathlib import Path

import typer
from rich.table import Table

from robench.cli.app import app, console, load_suite_at


class ListWhat(str, Enum):
    all = "all"
    tasks = "tasks"
    methods = "methods"


class ListFormat(str, Enum):
    text = "text"
    json = "json"


@app.command("list")
def list_command(
    what: ListWhat = typer.Argument(ListWhat.all, help="What to list: all, tasks or methods."),
    fmt: ListFormat = typer.Option(ListFormat.text, "--format", help="text, or json for scripts."),
    suite: Path | None = typer.Option(
        None, "--suite", help="Also load this suite's plugins (its `plugins:` files and modules)."
    ),
) -> None:
    """List the registered tasks and methods. Each task with its parameters, their ranges,
    the uniform training distribution and D; each method with what it trains on and its
    settings. Names never wrap, so the output greps well in a pipe; --format json gives it
    all as data."""
    import json

    from rich import box
    from rich.markup import escape

    from robench.api import catalogue
    from robench.report.formats import print_fitted

    if suite is not None:
        load_suite_at(suite)  # loads the suite's plugins, so that their names are listed
    cat = catalogue()
    if what is ListWhat.tasks:
        cat.pop("methods")
    elif what is ListWhat.methods:
        cat.pop("tasks")
    if fmt is ListFormat.json:
        sys.stdout.write(json.dumps(cat, indent=1, default=str) + "\n")
        return
    if "tasks" in cat:
        # D is the in-range test set; every other test set a task names gets a column
        others = list(
            dict.fromkeys(n for t in cat["tasks"] for n in t["test_sets"] if n != "in-range")
        )
        body = [
            [
                task["id"] if i == 0 else "",
                escape(p["label"]),
                escape(f"[{p['low']:g}, {p['high']:g}]"),
                escape(p["dist"]),
                *(escape(task["test_sets"].get(n, {}).get(p["name"], "")) for n in others),
            ]
            for task in cat["tasks"]
            for i, p in enumerate(task["parameters"])
        ]
        # the report's layout: no cell wraps, and columns that do not fit go on in a table
        # of their own beside the same keys (at 80 columns every cell wrapped over four
        # lines and a header was cut to "out-of-ra…")
        print_fitted(
            console,
            ["task", "parameter", "range", "D", *others],
            body,
            "Tasks",
            keys=2,
            caption="range: U\\[range] is what DR-U, EPOpt and MRPO train on; D: the in-range "
            "test set's distribution, what DR-G and UOR train on; then the task's other test "
            "sets",
            box=box.SIMPLE_HEAD,
            pad_edge=False,
        )
        for task in cat["tasks"]:
            console.print(
                escape(
                    f"{task['id']}: {task['gym_id']}, {task['max_episode_steps']} steps; "
                    f"{task['description']}"
                ),
                highlight=False,
            )
    if "methods" in cat:
        if not cat["methods"]:
            console.print("Methods: none registered.")
            return
        console.print()
        table = Table(title="Methods", box=box.SIMPLE_HEAD, pad_edge=False)
        for col in ("method", "trains on", "k", "summary"):
            table.add_column(col, no_wrap=col != "summary")
        for m in cat["methods"]:
            table.add_row(
                m["name"], m["trains_on"], "yes" if m["uses_k"] else "", escape(m["summary"])
            )
        console.print(table)
        for m in cat["methods"]:
            settings = ", ".join(f"{k}={v}" for k, v in m["settings"].items())
            console.print(escape(f"{m['name']}: {settings}"), highlight=False)
