"""The paper's tables say what they hold (issue 37, point 3): every tied best is bold, the
Kendall τ row never has a blank cell (and is dropped where the paper has no table), and a
suite without UOR methods is not told on which k they were trained."""

from __future__ import annotations

import json

from robench.report import build_report
from robench.report.render import render_markdown
from tests.test_report import make_store

# no UOR method; DR-G and EPOpt tie at 5 on every metric
BASELINES = {
    ("dr-g", None, 2): [5.0, 5.0, 5.0, 5.0],
    ("epopt", None, 2): [5.0, 5.0, 5.0, 5.0],
    ("dr-u", None, 2): [1.0, 2.0, 3.0, 4.0],
}


def two_task_store(tmp_path, trials):
    root = tmp_path / "results"
    make_store(root, trials, task="hopper")
    first = json.loads((root / "syn" / "suite.json").read_text())
    make_store(root, trials, task="inverted-pendulum")
    second = json.loads((root / "syn" / "suite.json").read_text())
    first["trials"].update(second["trials"])
    (root / "syn" / "suite.json").write_text(json.dumps(first))
    return root


def section(md: str, heading: str) -> str:
    return md.split(heading)[1].split("\n## ")[0]


def test_every_tied_best_is_bold(tmp_path):
    md = render_markdown(build_report(two_task_store(tmp_path, BASELINES)))
    e0 = section(md, "## E_0")
    assert "| DR-G | **5.00** | **5.00** |" in e0
    assert "| EPOpt | **5.00** | **5.00** |" in e0
    assert "| DR-U | 2.50 | 2.50 |" in e0


def test_the_kendall_row_says_why_a_cell_has_no_tau(tmp_path):
    md = render_markdown(build_report(two_task_store(tmp_path, BASELINES)), with_paper=True)
    (row,) = [ln for ln in section(md, "## E_0").splitlines() if ln.startswith("| Kendall")]
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[0] == "Kendall τ vs paper"
    assert cells[1].startswith(("+", "-")) and cells[2] == "– (not in the paper)"
    # the paper has no E_21 table: no row at all, rather than a row of blanks
    assert "Kendall" not in section(md, "## E_21")


def test_titles_name_no_uor_k_in_a_suite_without_uor(tmp_path):
    md = render_markdown(build_report(two_task_store(tmp_path, BASELINES)))
    assert "## E_0: average return (paper Table 3)" in md
    assert "## E_1: expected worse of two environments (paper Table 2)\n" in md
    assert "## E_21: expected worst of 22 environments\n" in md
    assert "## Worst 10% of test returns (paper Table 4)" in md
    assert "UOR at" not in md and "UOR methods trained" not in md
    with_uor = {**BASELINES, ("db-uor", 0.0, 2): [1.0] * 4}
    md = render_markdown(build_report(two_task_store(tmp_path / "u", with_uor)))
    assert "## E_0: average return (UOR methods trained at k = 0; paper Table 3)" in md
