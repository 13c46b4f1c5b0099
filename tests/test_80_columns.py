"""What a new user reads first fits 80 columns (issue 37, point 7): `robench list`, the report's
table titles, its `more:` line, and `robench train`'s progress in a terminal and in a pipe."""

from __future__ import annotations

import io

from rich.console import Console
from typer.testing import CliRunner

from robench.budget import Budget
from robench.cli import app
from robench.cli.progress import TrainProgress
from tests.test_report import make_store


def at_80(*args: str):
    return CliRunner().invoke(app, list(args), env={"COLUMNS": "80"})


def test_list_fits_80_columns_with_no_cell_wrapped_or_cut():
    result = at_80("list")
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert max(len(line) for line in lines) <= 80
    assert "…" not in result.output
    # each cell whole on its line, the out-of-range header whole
    assert any("N(1000, 83.3²) on [750, 1250]" in line for line in lines)
    assert any(line.split()[2:3] == ["out-of-range"] for line in lines if line.strip())
    assert any("U([0.004, 0.008] ∪ [0.05, 0.071])" in line for line in lines)


def test_report_titles_and_the_more_line_fit_80_columns(tmp_path):
    store = make_store(tmp_path / "results")
    result = at_80("report", "--results", str(store))
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    for title in ("E_0: average return", "E_1: expected worse of two", "Worst 10% of test"):
        (line,) = [ln for ln in lines if ln.startswith(title)]
        assert line.endswith(")"), line  # the whole title on one line, not "(UOR at k" / "= 21)"
    (more,) = [ln for ln in lines if ln.startswith("more:")]
    assert len(more) <= 80 and "--full" in more and "--out DIR" in more


ROWS = [
    {
        "iteration": i,
        "mean_return": -1234.5,
        "k": 21.0,
        "e_k": -1300.2,
        "budget_used": 2000 * (i + 1),
        "budget_amount": 20_000,
        "budget_unit": "env_steps",
    }
    for i in range(12)
]


def test_train_progress_fits_80_columns_in_a_terminal():
    out = io.StringIO()
    console = Console(file=out, force_terminal=True, width=80, color_system=None)
    with TrainProgress(console, Budget("env_steps", 20_000), "db-uor on hopper, seed 2") as p:
        for row in ROWS:
            p.update(row)
        p.progress.refresh()
        p.evaluating()
        p.progress.refresh()
    import re

    text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", out.getvalue())
    lines = [ln for ln in re.split(r"[\r\n]", text) if ln.strip()]
    assert lines[0] == "training db-uor on hopper, seed 2: 20,000 env steps"
    assert all(len(ln) <= 80 for ln in lines), lines
    assert "…" not in text
    assert any("20k/20k env steps" in ln and "E21 -1300.2" in ln for ln in lines), lines


def test_train_progress_in_a_pipe_is_plain_lines():
    out = io.StringIO()
    console = Console(file=out, force_terminal=False, width=80)
    with TrainProgress(console, Budget("env_steps", 20_000), "db-uor on hopper, seed 2") as p:
        for row in ROWS:
            p.update(row)
        p.evaluating()
    lines = out.getvalue().splitlines()
    assert lines[0] == "training db-uor on hopper, seed 2: 20,000 env steps"
    # a line per tenth of the budget (the iterations past it say how far it went)
    assert lines[1] == "  2k/20k env steps  it 0  return -1234.5  E21 -1300.2"
    assert len(lines) == 1 + 10 + 1 and lines[-1] == "  evaluating on the test sets and the grid"
    assert "━" not in out.getvalue()


def test_extra_ks_read_as_the_paper_ks_and_the_references_never_break_a_name():
    """`report --k 2,5` at 80 columns: the references table splits into a continuation
    instead of breaking "HalfCheetah" into "HalfCheeta / h", and E_2 and E_5 are headed as
    E_0 and E_1 are (not "E2:")."""
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent / "results" / "reference"
    result = at_80("report", "--results", str(root), "--suite", "mini", "--k", "2,5")
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    refs = [i for i, ln in enumerate(lines) if ln.startswith("References per task")]
    assert len(refs) == 2 and lines[refs[1]].endswith("(continued)")
    assert any(ln.startswith("HalfCheetah ") for ln in lines[refs[0] :])
    assert not any(ln.strip() in ("h", "ndulum") for ln in lines)
    assert any(ln.startswith("E_2: expected worst of 3 environments") for ln in lines)
    assert any(ln.startswith("Across tasks: E_5 (UOR") for ln in lines)
    assert not any(
        ln.startswith(("E2:", "E5:", "Across tasks: E2", "Across tasks: E5")) for ln in lines
    )


def test_check_fits_its_iterations_in_one_table_at_80_columns():
    from pathlib import Path

    suites = Path(__file__).resolve().parent.parent / "suites"
    for name in ("smoke", "reduced", "budget-8x"):
        result = CliRunner().invoke(
            app, ["check", str(suites / f"{name}.yaml")], env={"COLUMNS": "80"}
        )
        assert result.exit_code == 0, result.output
        assert "(continued)" not in result.stdout, name
        assert max(len(line) for line in result.stdout.splitlines()) <= 80, name
    # the budget and what a trial takes, in one cell where they differ
    smoke = CliRunner().invoke(app, ["check", str(suites / "smoke.yaml")], env={"COLUMNS": "80"})
    assert any(ln.rstrip().endswith("12k (16k)") for ln in smoke.output.splitlines())
