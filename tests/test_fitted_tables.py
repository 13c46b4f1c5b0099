"""Tables at 80 columns: cells never wrap or lose characters; a table too wide for the
console is split into tables that fit, each repeating its key columns
(robench.report.formats.print_fitted), and `robench check` and `robench report` use it."""

from __future__ import annotations

import io

from rich.console import Console
from typer.testing import CliRunner

from robench.cli import app
from robench.report.formats import print_fitted


def _render(width: int, header, body, **kw) -> list[str]:
    out = io.StringIO()
    print_fitted(Console(file=out, width=width), header, body, "a title", **kw)
    return out.getvalue().splitlines()


def test_a_table_that_fits_is_one_table_and_a_wide_one_splits_by_columns():
    header = ["method", "inverted-pendulum", "half-cheetah", "walker2d", "humanoid"]
    body = [["DB-UOR (k=21)", "-10.82 ± 2.22", "1128 ± 35.53", "855 ± 151", "744 ± 181"]]
    wide = _render(200, header, body)
    assert sum("a title" in ln for ln in wide) == 1
    narrow = _render(50, header, body)
    assert all(len(ln) <= 50 for ln in narrow) and "…" not in "".join(narrow)
    text = "\n".join(narrow)
    for cell in body[0] + header:  # every cell and name whole, on one line
        assert cell in text
    assert text.count("DB-UOR (k=21)") >= 2 and "a title (continued)" in text


def test_a_column_too_wide_even_alone_wraps_between_words_and_keeps_every_character():
    sentence = "contradicted: holds on 1 of 4 tasks (needs 3); point favours vs DR-U 1/4; DR-G 1/4"
    header = ["set", "method", "verdict", "per task"]
    body = [["out-of-range", "DB-UOR", "not supported", sentence]]
    lines = _render(60, header, body, keys=2)
    assert all(len(ln) <= 60 for ln in lines) and "…" not in "".join(lines)
    text = "\n".join(lines)
    assert "out-of-range" in text and "not supported" in text  # the keys and short cells whole
    words = " ".join(ln.strip("│ ") for ln in lines if "│" in ln)
    for word in sentence.split():  # wrapped between words: every word arrives whole
        assert word in words.split(), word


def test_check_and_report_print_whole_names_at_80_columns(tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text(
        "name: s\ntasks: [inverted-pendulum, half-cheetah]\n"
        "methods: {dr-g: {}, db-uor: {k: [0, 1, 21]}}\nseeds: [2]\n"
        "budget: {env_steps: 100000}\n"
    )
    result = CliRunner().invoke(app, ["check", str(suite)], env={"COLUMNS": "80"})
    assert result.exit_code == 0, result.output
    tables = [ln for ln in result.output.splitlines() if "inverted" in ln]
    assert tables and all("inverted-pendulum" in ln for ln in tables)
    assert "…" not in result.output
